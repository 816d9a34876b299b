"""Ctrl-C: SIGINT sent to a process running an impact stops it after the
current step with KeyboardInterrupt; the impact stays usable, nothing is
written."""

import os
import signal
import subprocess
import sys
import textwrap
import threading
import time

import pytest

import shatter

SCRIPT = textwrap.dedent(
    """
    import signal
    import sys
    import shatter
    # A process started with SIGINT ignored (from a background job of a
    # non-interactive shell) inherits that; Python then installs no handler.
    signal.signal(signal.SIGINT, signal.default_int_handler)
    out = sys.argv[1]
    s = shatter.Specimen.generate(diameter=3e-3, seed=1)
    # max-time 1 s: about 10^8 steps, far longer than the test waits.
    imp = shatter.Impact(s, 150.0, stop_rule="max-time", max_time=1.0, progress=False, threads=1)
    print("running", flush=True)
    try:
        imp.run()
        imp.save(out)
    except KeyboardInterrupt:
        print("interrupted at step", imp.steps, flush=True)
        raise
    """
)


def test_sigint_stops_a_running_impact_without_output(tmp_path):
    out = tmp_path / "run"
    child = subprocess.Popen(
        [sys.executable, "-c", SCRIPT, str(out)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=os.environ.copy(),
    )
    assert child.stdout.readline().strip() == "running"
    time.sleep(1.0)
    started = time.monotonic()
    child.send_signal(signal.SIGINT)
    try:
        stdout, stderr = child.communicate(timeout=60)
    except subprocess.TimeoutExpired:
        child.kill()
        child.communicate()
        raise
    assert time.monotonic() - started < 5.0, "the run did not stop promptly"
    assert child.returncode != 0
    assert "KeyboardInterrupt" in stderr, stderr
    steps = int(stdout.split("interrupted at step")[1].split()[0])
    assert 0 < steps < 10**8
    assert not out.exists()


def test_interrupted_impact_goes_on_to_the_same_state(small):
    """In-process: SIGINT from a timer thread during a run far longer than
    the test; the interrupted impact, stepped on, is in the state of one
    stepped there without interruption."""
    imp = shatter.Impact(small, 150.0, stop_rule="max-time", max_time=1.0, progress=False, threads=1)
    # Python's own handler, also where the suite was started with SIGINT
    # ignored (a background job): without it the run would go on for 10^8 steps.
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        timer = threading.Timer(0.3, lambda: os.kill(os.getpid(), signal.SIGINT))
        timer.start()
        with pytest.raises(KeyboardInterrupt):
            imp.run()
        timer.join()
    finally:
        signal.signal(signal.SIGINT, previous)
    k = imp.steps
    assert k > 0 and not imp.finished
    assert imp.step(500) == 500
    same = shatter.Impact(small, 150.0, stop_rule="max-time", max_time=1.0, progress=False, threads=1)
    while same.steps < k + 500:
        same.step(min(4096, k + 500 - same.steps))
    assert same.state_hash == imp.state_hash
