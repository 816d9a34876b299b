"""numpy shapes and dtypes, and the structured arrays' columns (those of
the CSV files)."""

import numpy as np
import pytest

import shatter


def test_specimen_arrays(small):
    n, m = small.n_particles, small.n_beams
    assert n == len(small) > 20 and m > n
    assert small.positions.shape == (n, 3) and small.positions.dtype == np.float64
    assert small.radii.shape == (n,) and small.radii.dtype == np.float64
    assert small.masses.shape == (n,) and abs(small.masses.sum() - small.mass) < 1e-12 * small.mass
    assert small.beams.shape == (m, 2) and small.beams.dtype == np.uint32
    assert (small.beams[:, 0] < small.beams[:, 1]).all() and small.beams.max() < n
    assert small.strain_thresholds.shape == (m,) and (small.strain_thresholds > 0).all()
    assert small.angle_thresholds.shape == (m,)
    # The particles lie inside the 3 mm sphere.
    r = np.linalg.norm(small.positions - small.positions.mean(axis=0), axis=1) + small.radii
    assert r.max() < 1.6e-3
    assert small.seed == 1 and small.preset is None
    assert small.params["shape"]


def test_impact_state_arrays(small):
    imp = shatter.Impact(small, 150.0, stop_rule="max-time", max_time=5e-6, threads=1)
    n, m = small.n_particles, small.n_beams
    assert imp.positions.shape == (n, 3) and imp.velocities.dtype == np.float64
    assert np.allclose(imp.velocities[:, 2], -150.0) and np.allclose(imp.velocities[:, :2], 0.0)
    # Placed above the plate at z = 0 with the 5 um gap.
    assert abs((imp.positions[:, 2] - imp.radii).min() - 5e-6) < 1e-12
    assert imp.broken.shape == (m,) and imp.broken.dtype == np.bool_ and not imp.broken.any()
    assert imp.beam_ends.shape == (m, 2) and (imp.beam_ends == small.beams).all()
    e0 = imp.energy
    assert abs(e0["kinetic_translational_j"] - 0.5 * small.mass * 150.0**2) < 1e-9 * e0["kinetic_translational_j"]
    assert "total_j" in e0
    assert imp.step(200) == 200 and imp.steps == 200
    assert abs(imp.time - 200 * imp.dt) < 1e-15
    imp.run()
    assert imp.finished and imp.stop_reason == "max-time"
    assert imp.step(10) == 0


def test_result_tables_match_the_csv_headers(small, tmp_path):
    imp = shatter.Impact(small, 200.0, stop_rule="max-time", max_time=40e-6, pictures=False, threads=1)
    imp.run()
    r = imp.result()
    imp.save(tmp_path)
    for table, csv in [(r.fragments, "fragments.csv"), (r.broken_beams, "broken_beams.csv"), (r.energy, "energy.csv")]:
        header = (tmp_path / csv).read_text().splitlines()[0].split(",")
        assert list(table.dtype.names) == header, csv
        rows = len((tmp_path / csv).read_text().splitlines()) - 1
        assert len(table) == rows, csv
    assert r.fragments.dtype["mass_kg"] == np.float64 and r.fragments.dtype["particles"] == np.uint64
    assert r.broken_beams.dtype["mode"].kind == "U"
    assert abs(r.fragments["mass_kg"].sum() - small.mass) < 1e-9 * small.mass
    assert r.particle_fragment.shape == (small.n_particles,) and r.particle_fragment.dtype == np.uint32
    assert r.summary["fragments"] == len(r.fragments)
    assert r.largest_fragment_mass_fraction == r.summary["largest_fragment_mass_fraction"]
    # A broken beam in the table is a broken flag in the state.
    assert imp.broken[r.broken_beams["beam"]].all()
    assert imp.broken.sum() == len(r.broken_beams)


def test_to_pandas(small):
    pd = pytest.importorskip("pandas")
    imp = shatter.Impact(small, 150.0, stop_rule="max-time", max_time=5e-6, threads=1)
    imp.run()
    frames = imp.result().to_pandas()
    assert set(frames) == {"fragments", "broken_beams", "energy"}
    assert isinstance(frames["energy"], pd.DataFrame) and "total_j" in frames["energy"].columns
    with pytest.raises(ValueError, match="no table"):
        imp.result().to_pandas("nothing")


def test_specimen_files_round_trip(small, tmp_path):
    path = tmp_path / "s.shs"
    small.save(path)
    back = shatter.Specimen.load(path)
    assert (back.positions == small.positions).all() and (back.beams == small.beams).all()
    assert (back.strain_thresholds == small.strain_thresholds).all() and back.seed == small.seed
    small.to_vtk(tmp_path / "s.vtp")
    assert (tmp_path / "s.vtp").stat().st_size > 1000
    with pytest.raises(ValueError, match="needs the extension .vtp"):
        small.to_vtk(tmp_path / "s.txt")


def test_material_round_trip(tmp_path):
    m = shatter.Material(beam_modulus_pa=7.1e9)
    assert m.beam_modulus_pa == 7.1e9 and m.beam_poisson == shatter.Material.default().beam_poisson
    assert m != shatter.Material.default()
    m.save(tmp_path / "m.json")
    assert shatter.Material.load(tmp_path / "m.json") == m
    assert m.to_dict()["beam_modulus_pa"] == 7.1e9


def test_every_material_key_is_an_attribute():
    """The attributes are the material file's keys, read from its own
    serialisation: a key the file gains needs no getter of its own."""
    m = shatter.Material(bond_friction=2.5)
    keys = m.to_dict()
    assert set(keys) >= {"beam_modulus_pa", "eps_0", "compression_rule", "bond_friction"}
    for key, value in keys.items():
        assert getattr(m, key) == value, key
    assert m.bond_friction == 2.5
    with pytest.raises(AttributeError, match="no attribute 'no_such_key'"):
        m.no_such_key
    assert repr(m).startswith("Material(") and "bond_friction=2.5" in repr(m) and "format" not in repr(m)
