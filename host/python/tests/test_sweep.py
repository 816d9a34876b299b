"""A sweep from Python: the CLI's folder layout, resumable, and analysed."""

import json

import pytest

import shatter

ARGS = dict(realizations=1, seed=3, diameter=3e-3, stop_rule="max-time", max_time=20e-6, progress=False)


def _layout(root):
    return sorted(str(p.relative_to(root)) for p in root.rglob("*") if "analysis" not in p.name and p.suffix not in (".png", ".svg"))


def test_sweep_has_the_cli_layout_and_resumes(cli, tmp_path):
    py = tmp_path / "py"
    r = shatter.sweep([150.0, 200.0], out=py, threads=2, **ARGS)
    assert r["total"] == 2 and len(r["finished"]) == 2 and r["failed"] == [] and r["skipped"] == 0
    assert r["analysis"]["realizations"] == 2
    assert [x["velocity_m_s"] for x in r["analysis"]["largest_masses"]] == [150.0, 200.0]
    assert json.loads((py / "analysis.json").read_text()) == r["analysis"]

    out = tmp_path / "cli"
    cli("sweep", "--velocities", "150,200", "--realizations", "1", "--seed", "3", "--diameter", "3mm",
        "--stop-rule", "max-time", "--max-time", "20us", "--quiet", "--no-analyze", "--out", out)
    assert _layout(py) == _layout(out)
    for run in r["finished"]:
        for f in ("fragments.csv", "broken_beams.csv", "energy.csv"):
            assert (py / run / f).read_text() == (out / run / f).read_text()

    # Again, with one more velocity: the two finished runs are not redone.
    again = shatter.sweep("150:250:50", out=py, analyze=False, **ARGS)
    assert again["skipped"] == 2 and again["finished"] == ["v0250.000-r0000"] and again["analysis"] is None
    # The CLI resumes the Python folder too.
    done = cli("sweep", "--velocities", "150:250:50", "--realizations", "1", "--seed", "3", "--diameter", "3mm",
               "--stop-rule", "max-time", "--max-time", "20us", "--quiet", "--no-analyze", "--out", py)
    assert "3 already done" in done.stdout


def test_analyze_a_saved_impact(small, tmp_path):
    imp = shatter.Impact(small, 200.0, stop_rule="max-time", max_time=40e-6, pictures=False, threads=1)
    imp.run()
    imp.save(tmp_path)
    a = shatter.analyze(tmp_path, plots=False)
    assert a["realizations"] == 1
    expected = imp.result().largest_fragment_mass_fraction
    assert a["largest_masses"][0]["largest_mass_fraction"]["mean"] == pytest.approx(expected, rel=1e-12)
