"""Progress: outside a terminal (here: CI set) the host draws no bar, and
a run asks shatter._progress for a notebook bar, which it moves to the
steps taken and closes."""

import shatter
import shatter._progress


class FakeBar:
    def __init__(self, total, start):
        self.total, self.n, self.closed = total, start, False

    def update(self, k):
        assert k > 0
        self.n += k

    def close(self):
        self.closed = True


def test_a_run_moves_the_notebook_bar(small, monkeypatch):
    bars = []
    monkeypatch.setattr(shatter._progress, "notebook_bar", lambda total, start: bars.append(FakeBar(total, start)) or bars[-1])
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
