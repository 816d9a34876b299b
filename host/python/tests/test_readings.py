"""The readings as keywords: every reading of ``shatter.READINGS`` (the
host's one default of each) is a keyword of ``Impact`` and ``sweep``, a
run with the bond readings named equals the CLI's run with the flags of
the same names, and a bad value raises ValueError naming the keyword."""

import inspect

import pytest

import shatter

# 3000 steps at the default 10 ns: the last checkpoint (every 1000 steps)
# is the final state.
MAX_TIME = 30e-6


def test_every_reading_is_a_keyword_with_the_material_files_default():
    assert set(shatter.READINGS) >= {"compression_rule", "bond_friction", "bonded_contact"}
    material = shatter.Material.default().to_dict()
    assert {k: material[k] for k in shatter.READINGS} == shatter.READINGS
    for f in (shatter.Impact.__init__, shatter.sweep):
        params = inspect.signature(f).parameters
        missing = [k for k in shatter.READINGS if k not in params]
        assert not missing, f"{f.__qualname__} lacks {missing}"
        assert all(params[k].default is None for k in shatter.READINGS)
    assert "bond_friction" in shatter.Impact.__doc__ and "compression_rule" in shatter.Impact.__doc__


def test_bond_readings_equal_the_cli_flags(cli, small, small_file, tmp_path):
    out = tmp_path / "cli"
    cli("impact", "--specimen", small_file, "--velocity", "150m/s", "--stop-rule", "max-time", "--max-time", "30us",
        "--compression-rule", "friction", "--bond-friction", "0.5", "--bonded-contact", "excluded",
        "--checkpoint-every", "1000", "--no-pictures", "--threads", "1", "--out", out)
    py = shatter.Impact(shatter.Specimen.load(small_file), 150.0, stop_rule="max-time", max_time=MAX_TIME, threads=1,
                        compression_rule="friction", bond_friction=0.5, bonded_contact="excluded")
    py.run()
    assert shatter.Impact.resume(out).state_hash == py.state_hash
    plain = shatter.Impact(small, 150.0, stop_rule="max-time", max_time=MAX_TIME, threads=1)
    plain.run()
    assert plain.state_hash != py.state_hash
    # The defaults named are the defaults.
    named = shatter.Impact(small, 150.0, stop_rule="max-time", max_time=MAX_TIME, threads=1, **shatter.READINGS)
    named.run()
    assert named.state_hash == plain.state_hash


def test_bad_readings_raise_value_errors_naming_the_keyword(small, tmp_path):
    with pytest.raises(ValueError, match="for compression_rule"):
        shatter.Impact(small, 100.0, compression_rule="sometimes")
    with pytest.raises(ValueError, match="for bonded_contact"):
        shatter.Impact(small, 100.0, bonded_contact="glued")
    with pytest.raises(ValueError, match="bond_friction must be a finite number >= 0"):
        shatter.Impact(small, 100.0, bond_friction=-1.0)
    with pytest.raises(ValueError, match=r"bond_friction \[-\] must be a number"):
        shatter.Impact(small, 100.0, bond_friction="high")
    with pytest.raises(ValueError, match="compression_rule must be a name"):
        shatter.Impact(small, 100.0, compression_rule=1)
    with pytest.raises(ValueError, match="for compression_rule"):
        shatter.sweep([100.0], out=tmp_path / "sweep", compression_rule="sometimes")
