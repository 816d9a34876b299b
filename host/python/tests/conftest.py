"""Shared fixtures: a small specimen (a 3 mm sphere, ~100 particles), the
CLI binary to compare with, and a specimen cache of this test session."""

import os
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[3]

# One cache for the session, shared with the CLI runs (their env).
_CACHE = Path(os.environ.get("SHATTER_TEST_CACHE", "")) if os.environ.get("SHATTER_TEST_CACHE") else None


def pytest_configure(config):
    global _CACHE
    if _CACHE is None:
        import tempfile

        _CACHE = Path(tempfile.mkdtemp(prefix="shatter-pytest-cache-"))
    os.environ["SHATTER_CACHE_DIR"] = str(_CACHE)
    # No progress bars in the test logs.
    os.environ.setdefault("CI", "1")


def _find_cli():
    explicit = os.environ.get("SHATTER_BIN")
    if explicit:
        return Path(explicit)
    for target in [os.environ.get("CARGO_TARGET_DIR"), str(ROOT / "target")]:
        if target:
            for profile in ("release", "debug"):
                p = Path(target) / profile / "shatter"
                if p.is_file():
                    return p
    found = shutil.which("shatter")
    return Path(found) if found else None


@pytest.fixture(scope="session")
def cli():
    """A function running the `shatter` CLI: cli(*args) -> CompletedProcess."""
    path = _find_cli()
    if path is None or not path.is_file():
        if os.environ.get("SHATTER_REQUIRE_CLI"):
            pytest.fail("no shatter binary (set SHATTER_BIN)")
        pytest.skip("no shatter binary found (set SHATTER_BIN to compare with the CLI)")

    def run(*args, check=True):
        r = subprocess.run([str(path), *map(str, args)], capture_output=True, text=True, env=os.environ.copy())
        if check and r.returncode != 0:
            raise AssertionError(f"shatter {' '.join(map(str, args))} failed: {r.stderr}")
        return r

    return run


@pytest.fixture(scope="session")
def small():
    """A 3 mm sphere by the paper's recipe (seed 1): the CLI's `--diameter 3mm`."""
    import shatter

    return shatter.Specimen.generate(diameter=3e-3, seed=1)


@pytest.fixture(scope="session")
def small_file(small, tmp_path_factory):
    """The small specimen as a `.shs` file."""
    path = tmp_path_factory.mktemp("specimen") / "small.shs"
    small.save(path)
    return path
