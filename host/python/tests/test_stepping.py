"""A run stepped in pieces ends in the state of the whole run."""

import shatter


def test_step_by_step_equals_a_whole_run(small):
    whole = shatter.Impact(small, 180.0, max_time=60e-6, threads=2)
    reason = whole.run()
    pieces = shatter.Impact(small, 180.0, max_time=60e-6, threads=1)
    calls = 0
    while not pieces.finished:
        taken = pieces.step(777)
        calls += 1
        assert taken > 0
        if calls == 2:
            # A look at the result on the way changes nothing.
            assert pieces.result().summary["stop_reason"] is None
    assert calls > 3
    assert pieces.stop_reason == reason
    assert pieces.steps == whole.steps
    assert pieces.state_hash == whole.state_hash
    a, b = whole.result(), pieces.result()
    assert (a.energy == b.energy).all() and (a.fragments == b.fragments).all()
    assert (a.broken_beams == b.broken_beams).all()


def test_run_after_steps_continues(small):
    whole = shatter.Impact(small, 150.0, stop_rule="max-time", max_time=10e-6, threads=1)
    whole.run()
    part = shatter.Impact(small, 150.0, stop_rule="max-time", max_time=10e-6, threads=1)
    part.step(321)
    part.run()
    assert part.state_hash == whole.state_hash


def test_a_run_releases_the_gil(small):
    """Another Python thread runs while an impact runs."""
    import threading
    import time

    imp = shatter.Impact(small, 150.0, stop_rule="max-time", max_time=300e-6, progress=False, threads=1)
    span = {}

    def work():
        span["start"] = time.monotonic()
        imp.run()
        span["end"] = time.monotonic()

    t = threading.Thread(target=work)
    t.start()
    ticks = []
    while t.is_alive():
        ticks.append(time.monotonic())
        time.sleep(0.001)
    t.join()
    assert imp.finished
    during = [x for x in ticks if span["start"] < x < span["end"]]
    assert span["end"] - span["start"] > 0.05
    assert len(during) > 10
