"""Every argument checked before it reaches the host: a ValueError naming
the argument and its unit (no OverflowError, no RuntimeError from deep
inside), thread counts capped with a warning, the documented spellings
returned as given, and help() and the stubs listing every argument."""

import inspect
import os
import re
import warnings
from pathlib import Path

import pytest

import shatter

STUB = Path(shatter.__file__).with_name("_shatter.pyi")


@pytest.mark.parametrize(
    "kwargs, pattern",
    [
        (dict(threads=-1), r"threads \[threads\] must be a whole number"),
        (dict(seed=-1), r"seed must be a whole number"),
        (dict(seed=2**80), r"seed must be a whole number"),
        (dict(resolution=-3), r"resolution \[particles\] must be a whole number"),
        (dict(energy_every=1.5), r"energy_every \[steps\] must be a whole number"),
        (dict(checkpoint_every=-1), r"checkpoint_every \[steps\]"),
        (dict(settle_tolerance=5.0), r"settle_tolerance \[-\] is a fraction in \[0, 1\)"),
        (dict(settle_tolerance=-0.1), r"settle_tolerance \[-\] is a fraction"),
        (dict(gap=1e300), r"gap \[m\] = 1e\+300 m: .* would not reach the plate"),
        (dict(max_time="long"), r"max_time \[s\] must be a number"),
    ],
)
def test_bad_impact_arguments_name_themselves(small, kwargs, pattern):
    with pytest.raises(ValueError, match=pattern):
        shatter.Impact(small, 150.0, **kwargs)


def test_bad_step_and_run_arguments(small):
    imp = shatter.Impact(small, 150.0, progress=False, threads=1)
    with pytest.raises(ValueError, match=r"n \[steps\] must be a whole number"):
        imp.step(-1)
    with pytest.raises(ValueError, match=r"every \[steps\] must be a whole number from 1"):
        imp.run(every=0, callback=print)
    with pytest.raises(ValueError, match="callback must be callable"):
        imp.run(every=10, callback=3)
    with pytest.raises(ValueError, match="every .* without a callback"):
        imp.run(every=10)
    assert imp.steps == 0


def test_native_whole_numbers_are_value_errors():
    with pytest.raises(ValueError, match="seed"):
        shatter.Specimen.generate(diameter=3e-3, seed=-1)
    with pytest.raises(ValueError, match="seed"):
        shatter.Material.default().fit(seed=-1)
    with pytest.raises(ValueError, match="threads"):
        shatter.Material.default().fit(threads=-2)


def test_a_tiny_diameter_is_a_value_error():
    with pytest.raises(ValueError, match="holds 0 particles"):
        shatter.Specimen.generate(diameter=1e-4)


def test_threads_are_capped_at_the_cores(small):
    cores = os.cpu_count() or 1
    with pytest.warns(UserWarning, match=f"threads={cores + 1000} is more than the {cores} cores"):
        imp = shatter.Impact(small, 150.0, threads=cores + 1000, progress=False)
    assert imp.threads == cores
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        shatter.Impact(small, 150.0, threads=cores, progress=False)


def test_the_spellings_come_back_as_given(small):
    imp = shatter.Impact(small, 150.0, stop_rule="max-time", max_time=1e-6, progress=False, threads=1)
    assert imp.stop_rule == "max-time"
    assert imp.run() == "max-time" == imp.stop_reason
    assert imp.result().summary["stop_reason"] == "max_time"  # summary.json's own spelling


def test_bad_sweep_arguments(tmp_path):
    with pytest.raises(ValueError, match=r"settle_tolerance \[-\] is a fraction"):
        shatter.sweep([100.0], diameter=3e-3, settle_tolerance=5.0, out=tmp_path / "s")
    with pytest.raises(ValueError, match=r"realizations must be a whole number"):
        shatter.sweep([100.0], diameter=3e-3, realizations=-1, out=tmp_path / "s")
    with pytest.raises(ValueError, match=r"velocities \[m/s\] must be a number"):
        shatter.sweep([100.0, "fast"], diameter=3e-3, out=tmp_path / "s")
    assert not (tmp_path / "s").exists()


def _documented(doc, names):
    return [n for n in names if not re.search(rf"\b{n}\b", doc)]


def test_help_lists_every_argument_with_its_default():
    params = [p for p in inspect.signature(shatter.Impact).parameters if p != "self"]
    assert "damping" in params and "out" in params
    assert _documented(shatter.Impact.__doc__, params) == []
    doc = shatter.Impact.__doc__
    d = shatter.DEFAULTS
    # The defaults shown are the host's named ones.
    for key, unit in (("max_time_s", "s"), ("quiet_time_s", "s"), ("gap_m", "m"), ("dt_s", "s")):
        assert f"{d[key]:g} {unit}" in doc, key
    assert f"default {d['energy_every']})" in doc and f"default {d['resolution_particles']})" in doc
    assert "Ellipsis" not in str(inspect.signature(shatter.Impact))
    sweep_params = list(inspect.signature(shatter.sweep).parameters)
    assert _documented(shatter.sweep.__doc__ + shatter.Impact.__doc__, sweep_params) == []


def test_the_stub_lists_every_native_argument():
    """Each native function's and method's arguments (its text signature)
    appear in _shatter.pyi."""
    stub = STUB.read_text()
    from shatter import _shatter

    for cls in (_shatter.Specimen, _shatter.Material, _shatter.Impact):
        for name, member in vars(cls).items():
            sig = getattr(member, "__text_signature__", None)
            if not sig or name.startswith("__"):
                continue
            args = [a.split("=")[0].strip(" *") for a in sig.strip("()").split(",")]
            args = [a for a in args if a and a not in ("$self", "$cls", "$type", "/")]
            section = stub[stub.index(f"class {cls.__name__}") :]
            block = section[section.index(f"def {name}(") :]
            block = block[: block.index(")")]
            assert _documented(block, args) == [], f"{cls.__name__}.{name}"
