"""Ctrl-C stops every long call within a second, with KeyboardInterrupt (docs/python.md §7.4)."""

import os
import signal
import subprocess
import sys
import time

import pytest

#: Each call runs far longer than the test waits (fig6 with 200 trials takes minutes).
CALLS = {
    "fig6": "activepi.fig6(trials=200)",
    "fig4": "activepi.fig4(trials=100000)",
    "fig23": "activepi.fig23(trials=100000)",
    "compare": (
        "activepi.compare(lambda: gymnasium.make('CartPole-v1'), "
        "activepi.GaussianBasis(np.zeros((1, 4)), 1.0), trials=100000)"
    ),
}

# A child started from a background job inherits SIGINT ignored, and Python then installs no
# KeyboardInterrupt handler: restore the interactive default, as a user's terminal session has it.
SCRIPT = """
import signal, sys, time
signal.signal(signal.SIGINT, signal.default_int_handler)
import gymnasium, numpy as np
import activepi
print("running", flush=True)
started = time.monotonic()
try:
    {call}
except KeyboardInterrupt:
    print(f"KeyboardInterrupt after {{time.monotonic() - started:.2f}} s", flush=True)
    raise
print("finished", flush=True)
"""


@pytest.mark.parametrize("name", list(CALLS))
def test_sigint_stops_a_long_call_within_a_second(name):
    child = subprocess.Popen(
        [sys.executable, "-c", SCRIPT.format(call=CALLS[name])],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        cwd=os.path.dirname(__file__),
    )
    try:
        assert child.stdout.readline() == "running\n"
        time.sleep(1.5)  # well into the run
        assert child.poll() is None, child.communicate()
        sent = time.monotonic()
        child.send_signal(signal.SIGINT)
        out, err = child.communicate(timeout=30)
        waited = time.monotonic() - sent
    finally:
        child.kill()
    assert "KeyboardInterrupt after" in out and "KeyboardInterrupt" in err, (out, err)
    assert "finished" not in out
    # The process ended by the re-raised SIGINT, as Python does after an uncaught KeyboardInterrupt.
    assert child.returncode == -signal.SIGINT, (child.returncode, err)
    assert waited < 1.5, f"{name}: {waited:.2f} s from SIGINT to exit"
