"""Ctrl-C and the GIL: evaluation runs without the GIL and stops on SIGINT.

The runs below would take many minutes to finish (a 10^7-point grid of the most stable forces,
about 0.1 ms a point, for `sweep` and `evaluate`; a table that fits the memory, which `sweep`
and `evaluate` ask for first): each test sends SIGINT after half a second and simply completes
when the run stops (if it did not stop, CI would time out).
The time from the signal to the exception is printed (``pytest -s``), not asserted.
"""

import os
import signal
import threading
import time

import pytest

import graspopt

from conftest import REPO

SLOW = (REPO / "scenarios" / "max_stability_three_rolling.toml").read_text()
SLOW = SLOW.replace(
    "cy = { from = -0.005, to = 0.01, steps = 4 }", "cy = { from = -0.005, to = 0.01, steps = 10000 }"
).replace("mu = { from = 0.3, to = 0.9, steps = 4 }", "mu = { from = 0.3, to = 0.9, steps = 1000 }")


@pytest.fixture(scope="module")
def slow():
    s = graspopt.loads(SLOW)
    assert s.size == 10**7
    return s


def interrupted(run, after=0.5):
    """Runs `run()` with a SIGINT sent from another thread `after` seconds in; returns the
    seconds from the signal to the KeyboardInterrupt."""
    sent = []

    def send():
        sent.append(time.monotonic())
        os.kill(os.getpid(), signal.SIGINT)

    timer = threading.Timer(after, send)
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            run()
    finally:
        timer.cancel()
    return time.monotonic() - sent[0]


@pytest.mark.parametrize("threads", [1, 2])
def test_ctrl_c_stops_a_sweep(slow, threads):
    latency = interrupted(lambda: slow.sweep(threads=threads))
    print(f"sweep(threads={threads}): KeyboardInterrupt {latency:.3f} s after SIGINT")
    # the scenario is still usable afterwards
    assert len(slow.evaluate([0, 1])) == 2


def test_ctrl_c_stops_evaluate(slow):
    latency = interrupted(lambda: slow.evaluate(range(10**7)))
    print(f"evaluate: KeyboardInterrupt {latency:.3f} s after SIGINT")


def test_ctrl_c_stops_best(slow):
    s = graspopt.loads(SLOW + "\n[select]\ntop = 5\n")
    latency = interrupted(lambda: s.best())
    print(f"best: KeyboardInterrupt {latency:.3f} s after SIGINT")


# One point that takes seconds: the most stable forces of five rolling fingers, scored over the
# 4097 placements of a robust ranking (the two extra fingers those of the test above, moved up).
SLOW_POINT = (
    (REPO / "scenarios" / "max_stability_three_rolling.toml").read_text()
    + """
[select]
robust = { vary = { cy = 0.002 }, samples = 4096 }
"""
    + "".join(
        f"""
[[finger]]
name = "{name}"
links = [0.03, 0.03]
angles = [{angles}]
tip_radius = 0.005
stiffness = [1, 1]
[finger.contact]
point = [{x}, 0.005]
normal = {normal}
curvature = 50
mode = "rolling"
friction = "mu"
"""
        for name, angles, x, normal in [
            ("r2", '"pi/4", "pi/2"', 0.02, 0.2),
            ("l2", '"3*pi/4", "-pi/2"', -0.02, '"pi-0.2"'),
        ]
    )
)


def test_ctrl_c_stops_analyze():
    """A robust point is thousands of evaluations: `analyze` stops between them (it ran to the
    point's end, 2-4 s after the signal)."""
    s = graspopt.loads(SLOW_POINT)
    latency = interrupted(lambda: s.analyze(0), after=0.3)
    print(f"analyze: KeyboardInterrupt {latency:.3f} s after SIGINT")
    # the scenario is still usable afterwards
    assert s.size == 16


def test_the_gil_is_released_while_evaluating(slow):
    """Another Python thread runs while a sweep evaluates: with the GIL held it could not
    count at all until the sweep returned."""
    done = threading.Event()
    result = []

    def work():
        result.append(len(slow.evaluate(range(2000))))
        done.set()

    worker = threading.Thread(target=work)
    count = 0
    worker.start()
    while not done.is_set():
        count += 1
    worker.join()
    assert result == [2000]
    assert count > 10_000, count
