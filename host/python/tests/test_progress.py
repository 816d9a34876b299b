"""Progress: outside a terminal (here: CI set) the host draws no bar, and
a run asks shatter._progress for a notebook bar, which it moves to the
steps taken and closes."""

import shatter
import shatter._progress


class FakeBar:
    def __init__(self, total, start, unit="step"):
        self.total, self.n, self.unit, self.closed = total, start, unit, False
        self.expected = total

    def update(self, k):
        assert k > 0
        self.n += k

    def refresh(self):
        pass

    def close(self):
        self.closed = True


def test_a_run_moves_the_notebook_bar(small, monkeypatch):
    bars = []
    monkeypatch.setattr(shatter._progress, "notebook_bar", lambda *a: bars.append(FakeBar(*a)) or bars[-1])
    imp = shatter.Impact(small, 150.0, stop_rule="max-time", max_time=200e-6, threads=1)
    imp.run()
    [bar] = bars
    assert bar.total == 20000 and bar.closed
    assert bar.n == imp.steps == 20000
    # progress=False: no bar at all.
    shatter.Impact(small, 150.0, stop_rule="max-time", max_time=1e-6, progress=False, threads=1).run()
    assert len(bars) == 1


def test_no_notebook_bar_outside_jupyter():
    assert shatter._progress.notebook_bar(10) is None


def test_the_bar_of_a_settled_run_ends_full(small, monkeypatch):
    """The bar's total is the expected step count (to the maximum time)
    and, at the real end, the steps taken: a run that settles early ends
    at 100 %, not at "14378/40000"."""
    bars = []
    monkeypatch.setattr(shatter._progress, "notebook_bar", lambda *a: bars.append(FakeBar(*a)) or bars[-1])
    imp = shatter.Impact(small, 150.0, max_time=400e-6, threads=1)
    imp.run()
    [bar] = bars
    assert imp.stop_reason == "settled"
    assert bar.expected == 40000 and bar.unit == "step"
    assert bar.total == bar.n == imp.steps < 40000 and bar.closed


def test_a_sweep_moves_a_bar_of_runs(tmp_path, monkeypatch):
    bars = []
    monkeypatch.setattr(shatter._progress, "notebook_bar", lambda *a: bars.append(FakeBar(*a)) or bars[-1])
    shatter.sweep([150.0, 200.0], diameter=3e-3, stop_rule="max-time", max_time=5e-6, out=tmp_path / "s", analyze=False)
    [bar] = bars
    assert bar.unit == "run" and bar.expected == 2 and bar.n == 2 and bar.closed
