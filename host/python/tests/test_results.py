"""Results as objects: a finished run loads back equal to the result in
memory, a sweep folder loads as the sweep() result, the host's analyses
run on results in memory, and the tables and plots come out."""

import json

import numpy as np
import pytest

import shatter

RUN = dict(stop_rule="max-time", max_time=40e-6, progress=False, pictures=False, threads=1)


@pytest.fixture(scope="module")
def finished(small, tmp_path_factory):
    # Fast enough that the small sphere breaks into several fragments within
    # 40 us under the default Mohr-Coulomb bond (at 220 m/s it stays whole).
    imp = shatter.Impact(small, 400.0, **RUN)
    imp.run()
    out = tmp_path_factory.mktemp("run")
    imp.save(out)
    return imp, out


def test_load_run_equals_the_result_in_memory(finished):
    imp, out = finished
    mem, disk = imp.result(), shatter.load_run(out)
    assert isinstance(disk, shatter.ImpactResult)
    assert len(mem.broken_beams) > 0 and len(mem.fragments) > 1
    for table in ("fragments", "broken_beams", "energy"):
        a, b = getattr(mem, table), getattr(disk, table)
        assert a.dtype == b.dtype, table
        for col in a.dtype.names:
            assert np.array_equal(a[col], b[col]), (table, col)
    assert mem.summary == disk.summary and mem.realization == disk.realization
    assert mem == disk
    assert disk.particle_fragment is None and disk.dir == str(out)
    # The comparison can fail.
    other = shatter.Impact(shatter.Specimen.generate(diameter=3e-3, seed=1), 221.0, **RUN)
    other.run()
    assert other.result() != mem


def test_load_run_of_a_folder_that_is_no_run(tmp_path):
    with pytest.raises(FileNotFoundError, match="not a finished run"):
        shatter.load_run(tmp_path)
    with pytest.raises(FileNotFoundError, match="no such folder"):
        shatter.load_run(tmp_path / "nowhere")


def test_the_analysis_in_memory_is_the_cli_analysis(finished):
    imp, out = finished
    in_memory = shatter.analysis(imp.result())
    written = shatter.analyze(out, plots=False)
    assert in_memory.data == written
    f = in_memory.mass_distribution()
    assert f["m"].shape == f["density"].shape and (f["density"] >= 0).all()
    q = in_memory.q3()
    assert q["q3"][-1] == pytest.approx(1.0) and (np.diff(q["q3"]) >= 0).all()
    g = in_memory.g_theta()
    assert len(g["theta_deg"]) == len(g["g"]) > 0
    m = in_memory.largest_masses()
    assert m["largest_mass_fraction"][0] == pytest.approx(imp.result().largest_fragment_mass_fraction, rel=1e-12)
    with pytest.raises(ValueError, match=r"velocity \[m/s\]: 100 is not analysed"):
        in_memory.mass_distribution(100.0)


def test_a_sweep_loads_as_its_result(tmp_path):
    out = tmp_path / "s"
    r = shatter.sweep([150.0, 250.0], realizations=2, diameter=3e-3, stop_rule="max-time", max_time=20e-6,
                      out=out, progress=False, plots=False)  # fmt: skip
    assert isinstance(r, shatter.SweepResult) and len(r) == 4
    loaded = shatter.load_sweep(out)
    assert isinstance(loaded, shatter.SweepResult) and loaded.report is None
    assert [x.summary for x in loaded.runs] == [x.summary for x in r.runs]
    assert all(a == b for a, b in zip(loaded.runs, r.runs))
    assert loaded.analysis.data == r.analysis.data == json.loads((out / "analysis.json").read_text())
    runs = r.run_table()
    assert len(runs) == 4 and {"velocity_m_s", "seed", "largest_fragment_mass_fraction", "steps"} <= set(runs.columns)
    assert sorted(runs["velocity_m_s"]) == [150.0, 150.0, 250.0, 250.0]
    per_v = r.velocity_table()
    assert list(per_v["velocity_m_s"]) == [150.0, 250.0] and list(per_v["realizations"]) == [2, 2]
    assert per_v["largest_mass_fraction_mean"][0] == pytest.approx(runs[runs.velocity_m_s == 150.0]["largest_fragment_mass_fraction"].mean())
    assert r.largest_masses()["velocity_m_s"].tolist() == [150.0, 250.0]


def test_plots_draw_the_cli_figures(finished):
    pytest.importorskip("matplotlib")
    import matplotlib

    matplotlib.use("Agg")
    imp, _ = finished
    a = shatter.analysis(imp.result())
    for plot in (shatter.plot_largest_masses, shatter.plot_fragment_classes, shatter.plot_mass_distribution,
                 shatter.plot_size_distribution, shatter.plot_angular):  # fmt: skip
        ax = plot(a)
        assert ax.has_data(), plot.__name__


def test_to_vtk_writes_the_impact_state(finished, tmp_path):
    imp, _ = finished
    path = tmp_path / "state.vtu"
    imp.to_vtk(path)
    text = path.read_text()
    assert "UnstructuredGrid" in text and f'NumberOfPoints="{len(imp.radii)}"' in text
    with pytest.raises(ValueError, match=r"\.vtu"):
        imp.to_vtk(tmp_path / "state.vtp")
