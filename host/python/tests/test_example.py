"""The documented example (examples/velocity_study.py, docs/python.md)
runs: small settings via SHATTER_EXAMPLE_SMALL."""

import os
import runpy
from pathlib import Path

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "velocity_study.py"


def test_velocity_study_example_runs(tmp_path, monkeypatch):
    monkeypatch.setenv("SHATTER_EXAMPLE_SMALL", "1")
    monkeypatch.chdir(tmp_path)
    ns = runpy.run_path(str(EXAMPLE), run_name="__main__")
    out = tmp_path / "velocity-study"
    assert (out / "analysis.json").is_file()
    velocities, largest = ns["velocities"], ns["largest"]
    assert len(velocities) == len(largest) >= 2
    assert all(0.0 < x <= 1.0 for x in largest)
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        return
    assert (out / "largest_fragment.png").is_file() and (out / "mass_distribution.png").is_file()
