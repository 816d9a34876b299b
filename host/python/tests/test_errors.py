"""Bad arguments raise Python exceptions with the CLI's one-line messages."""

import json

import pytest

import shatter


def _cli_error(cli, *args):
    r = cli(*args, check=False)
    assert r.returncode != 0
    line = r.stderr.strip().splitlines()[-1]
    assert line.startswith("error: "), r.stderr
    return line[len("error: "):]


def test_bad_velocity_has_the_cli_message(cli, small, small_file, tmp_path):
    with pytest.raises(ValueError) as e:
        shatter.Impact(small, -5.0)
    assert str(e.value) == _cli_error(cli, "impact", "--specimen", small_file, "--velocity", "-5m/s", "--out", tmp_path)
    assert "velocity must be positive" in str(e.value) and "\n" not in str(e.value)


def test_bad_stop_settings(cli, small, small_file, tmp_path):
    with pytest.raises(ValueError) as e:
        shatter.Impact(small, 100.0, quiet_time=-1e-6)
    assert str(e.value) == _cli_error(cli, "impact", "--specimen", small_file, "--quiet-time", "-1us", "--out", tmp_path)
    with pytest.raises(ValueError, match=r"invalid value 'sometimes' for stop_rule \[possible values: settled, quiet, max-time\]"):
        shatter.Impact(small, 100.0, stop_rule="sometimes")
    with pytest.raises(ValueError, match="resolution must be at least 1"):
        shatter.Impact(small, 100.0, resolution=0)
    with pytest.raises(ValueError, match="energy series interval"):
        shatter.Impact(small, 100.0, energy_every=0)
    with pytest.raises(ValueError, match="for angle_rule"):
        shatter.Impact(small, 100.0, angle_rule="sideways")
    # The CLI's names and spellings both work.
    shatter.Impact(small, 100.0, stop_rule="max_time", angle_rule="curvature", breaking_rule="tension-only")
    with pytest.raises(ValueError, match="for damping"):
        shatter.Impact(small, 100.0, damping="sticky")
    with pytest.raises(ValueError, match="for hertz_prefactor"):
        shatter.Impact(small, 100.0, hertz_prefactor="doubled")


def test_missing_and_malformed_files(cli, tmp_path):
    missing = tmp_path / "missing.shs"
    with pytest.raises(FileNotFoundError, match="missing.shs"):
        shatter.Specimen.load(missing)
    bad = tmp_path / "bad.shs"
    bad.write_bytes(b"not a specimen")
    with pytest.raises(ValueError, match="bad.shs"):
        shatter.Specimen.load(bad)
    with pytest.raises(FileNotFoundError, match="cannot read material"):
        shatter.Material.load(tmp_path / "none.json")
    m = tmp_path / "m.json"
    d = shatter.Material.default().to_dict()
    d["beam_poisson"] = 0.7
    m.write_text(json.dumps(d))
    with pytest.raises(ValueError) as e:
        shatter.Material.load(m)
    assert str(e.value) == _cli_error(cli, "impact", "--material", m, "--out", tmp_path / "o")
    d["beam_poisson"] = 0.2
    d["beam_modulus"] = 1
    m.write_text(json.dumps(d))
    with pytest.raises(ValueError, match="not a material file"):
        shatter.Material.load(m)
    with pytest.raises(FileNotFoundError):
        shatter.Impact.resume(tmp_path / "no-run")


def test_bad_specimen_and_material_arguments():
    with pytest.raises(ValueError, match=r"invalid value 'huge' for preset \[possible values: default, paper\]"):
        shatter.Specimen.generate(preset="huge")
    with pytest.raises(ValueError, match="diameter must be a positive length"):
        shatter.Specimen.generate(diameter=-3e-3)
    with pytest.raises(ValueError, match=r"beam_poisson must be in \(-1, 0.5\), got 0.7"):
        shatter.Material(beam_poisson=0.7)
    with pytest.raises(ValueError, match="for beam_law"):
        shatter.Material(beam_law="rubber")
    with pytest.raises(ValueError, match="--target-poisson-ratio must be in"):
        shatter.Material.default().fit(poisson_ratio=0.7)
    with pytest.raises(TypeError):
        shatter.Impact("not a specimen", 100.0)


def test_bad_sweep_and_analysis_arguments(tmp_path):
    with pytest.raises(ValueError, match="a velocity must be positive"):
        shatter.sweep("-5", out=tmp_path / "s", diameter=3e-3)
    with pytest.raises(ValueError, match="a range is START:STOP:STEP"):
        shatter.sweep("100:140", out=tmp_path / "s", diameter=3e-3)
    with pytest.raises(ValueError, match="--realizations must be at least 1"):
        shatter.sweep([100.0], realizations=0, out=tmp_path / "s", diameter=3e-3)
    with pytest.raises(FileNotFoundError):
        shatter.analyze(tmp_path / "nowhere")
    with pytest.raises(ValueError, match="no run found"):
        shatter.analyze(tmp_path)
