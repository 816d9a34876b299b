"""A run you can watch: a callback every N steps, properties read from
another thread while it runs, and step(n) writing the checkpoints."""

import threading

import numpy as np
import pytest

import shatter

RUN = dict(stop_rule="max-time", max_time=30e-6, progress=False, threads=1)


def test_a_callback_watches_the_run(small):
    seen = []
    imp = shatter.Impact(small, 200.0, **RUN)
    reason = imp.run(every=500, callback=lambda v: seen.append((v.step, v.time, v.broken_beams, v.energy["total_j"])))
    assert reason == "max-time" and imp.steps == 3000
    assert [s for s, *_ in seen] == [500, 1000, 1500, 2000, 2500, 3000]
    times = [t for _, t, *_ in seen]
    assert times == sorted(times) and times[-1] == pytest.approx(imp.time)
    broken = [b for _, _, b, _ in seen]
    assert broken == sorted(broken) and broken[-1] == int(imp.broken.sum()) > 0
    # The callback changes nothing: the same state as a run without it.
    plain = shatter.Impact(small, 200.0, **RUN)
    plain.run()
    assert plain.state_hash == imp.state_hash


def test_the_callback_gets_arrays_on_request(small):
    views = []
    imp = shatter.Impact(small, 200.0, **RUN)
    imp.run(every=1500, callback=views.append, arrays=True)
    assert len(views) == 2
    last = views[-1]
    assert last.positions.shape == (len(small), 3) and last.fragment.shape == (len(small),)
    assert np.array_equal(last.positions, imp.positions)
    # The fragment ids are the fragments of the final state, as result() finds them.
    assert np.array_equal(last.fragment, imp.result().particle_fragment)
    light = []
    shatter.Impact(small, 200.0, **RUN).run(every=1500, callback=light.append)
    assert light[0].positions is None and light[0].fragment is None


def test_returning_false_stops_the_run(small):
    imp = shatter.Impact(small, 200.0, **RUN)
    assert imp.run(every=400, callback=lambda v: v.step < 1200) is None
    assert imp.steps == 1200 and not imp.finished
    # It goes on to the same end as an unbroken run.
    assert imp.run() == "max-time"
    whole = shatter.Impact(small, 200.0, **RUN)
    whole.run()
    assert imp.state_hash == whole.state_hash


def test_an_exception_in_the_callback_stops_the_run_and_is_raised(small):
    imp = shatter.Impact(small, 200.0, **RUN)

    def boom(view):
        raise RuntimeError(f"boom at {view.step}")

    with pytest.raises(RuntimeError, match="boom at 100"):
        imp.run(every=100, callback=boom)
    assert imp.steps == 100


def test_another_thread_reads_properties_while_it_runs(small):
    """No "Already mutably borrowed": the properties are taken between two
    steps of the running impact."""
    imp = shatter.Impact(small, 200.0, stop_rule="max-time", max_time=300e-6, progress=False, threads=1)
    started = threading.Event()
    errors = []

    def work():
        try:
            imp.run(every=1000, callback=lambda v: started.set())
        except Exception as e:  # pragma: no cover - the test's failure
            errors.append(e)

    t = threading.Thread(target=work)
    t.start()
    started.wait(30)
    steps, shapes = [], []
    while t.is_alive() and len(steps) < 20:
        steps.append(imp.steps)
        shapes.append(imp.positions.shape)
        assert imp.time >= 0.0 and "total_j" in imp.energy and not imp.finished
    t.join()
    assert not errors
    assert len(steps) == 20, "the run ended before 20 reads: make it longer"
    assert steps == sorted(steps) and steps[-1] > steps[0]
    assert all(s == (len(small), 3) for s in shapes)
    assert imp.finished and imp.steps == 30000


def test_step_writes_the_checkpoints(small, tmp_path):
    out = tmp_path / "run"
    imp = shatter.Impact(small, 150.0, checkpoint_every=500, out=out, **RUN)
    assert imp.step(1200) == 1200
    resumed = shatter.Impact.resume(out)
    assert resumed.steps == 1000
    imp2 = shatter.Impact(small, 150.0, **RUN)
    imp2.step(1000)
    assert resumed.state_hash == imp2.state_hash


def test_a_callback_reads_properties_and_cannot_step(small):
    imp = shatter.Impact(small, 200.0, **RUN)
    seen, refused = [], []

    def look(view):
        seen.append((imp.steps, imp.positions.shape))
        for call in (lambda: imp.step(1), imp.result):
            with pytest.raises(RuntimeError, match="the impact is running"):
                call()
            refused.append(call)

    imp.run(every=1000, callback=look)
    assert seen == [(1000, (len(small), 3)), (2000, (len(small), 3)), (3000, (len(small), 3))]
    assert len(refused) == 6
    # Once run() has returned, both work again.
    assert imp.result().summary["steps"] == 3000
