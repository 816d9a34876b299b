"""A Python run and the CLI's run of the same input give the same state
hash and the same files."""

import json

import shatter

# 3000 steps at the default 10 ns: the last checkpoint (every 1000 steps)
# is the final state.
MAX_TIME = 30e-6


def test_state_hash_equals_the_cli_run(cli, small, small_file, tmp_path):
    out = tmp_path / "cli"
    cli("impact", "--specimen", small_file, "--velocity", "150m/s", "--stop-rule", "max-time", "--max-time", "30us",
        "--checkpoint-every", "1000", "--no-pictures", "--threads", "2", "--out", out)
    py = shatter.Impact(shatter.Specimen.load(small_file), 150.0, stop_rule="max-time", max_time=MAX_TIME, threads=1)
    # The stop rule's spelling, as given (summary.json writes max_time).
    assert py.run() == "max-time"
    from_cli = shatter.Impact.resume(out)
    assert from_cli.steps == py.steps == 3000
    assert from_cli.state_hash == py.state_hash
    # A different run has a different hash (the comparison can fail).
    other = shatter.Impact(small, 151.0, stop_rule="max-time", max_time=MAX_TIME, threads=1)
    other.run()
    assert other.state_hash != py.state_hash


def _summary(path):
    s = json.loads(path.read_text())
    for volatile in ("wall_seconds", "threads"):
        s.pop(volatile)
    return s


def test_saved_files_equal_the_cli_files(cli, small, tmp_path):
    """The default settled rule on a generated specimen: `shatter impact
    --diameter 3mm --seed 1 --velocity 150m/s`."""
    out = tmp_path / "cli"
    cli("impact", "--diameter", "3mm", "--seed", "1", "--velocity", "150m/s", "--no-pictures", "--threads", "1", "--out", out)
    imp = shatter.Impact(small, 150.0, pictures=False, threads=1)
    reason = imp.run()
    written = imp.save(tmp_path / "py")
    names = sorted(p.name for p in written)
    assert names == sorted(p.name for p in out.iterdir() if p.is_file())
    for name in ("fragments.csv", "broken_beams.csv", "energy.csv"):
        assert (tmp_path / "py" / name).read_text() == (out / name).read_text(), name
    assert _summary(tmp_path / "py" / "summary.json") == _summary(out / "summary.json")
    assert reason == json.loads((out / "summary.json").read_text())["stop_reason"]
    r = imp.result()
    assert r.summary["broken_beams"] == len(r.broken_beams) > 0


def test_contact_readings_equal_the_cli_flags(cli, small, small_file, tmp_path):
    """`damping`, `hertz_prefactor` and `friction` are the CLI's
    `--damping`, `--hertz-prefactor` and `--friction`: the same state hash,
    and another than the defaults'."""
    out = tmp_path / "cli"
    cli("impact", "--specimen", small_file, "--velocity", "150m/s", "--stop-rule", "max-time", "--max-time", "30us",
        "--damping", "ratio", "--hertz-prefactor", "literal", "--friction", "spring", "--checkpoint-every", "1000",
        "--no-pictures",
        "--threads", "1", "--out", out)
    py = shatter.Impact(shatter.Specimen.load(small_file), 150.0, stop_rule="max-time", max_time=MAX_TIME, threads=1,
                        damping="ratio", hertz_prefactor="literal", friction="spring")
    py.run()
    assert shatter.Impact.resume(out).state_hash == py.state_hash
    plain = shatter.Impact(small, 150.0, stop_rule="max-time", max_time=MAX_TIME, threads=1)
    plain.run()
    assert plain.state_hash != py.state_hash
