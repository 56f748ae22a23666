"""Batting-v0 decision steps per second from Python, side by side with the Rust loop and with a
plain pyode implementation of the same scene (docs/python.md §7.6). A benchmark, not a test:

    .venv/bin/python python/bench/bench_batting.py [--episodes 200] [--repeats 3]

Every contestant plays the same episodes: episode e has seed e and the same uniformly random
actions, its flight is simulated to the landing, and the time is the minimum over the repeats.

- ``gymnasium.make``: ``gymnasium.make("activepi/Batting-v0")`` with Gymnasium's default wrappers;
- ``BattingEnv``: the same environment without the wrappers;
- ``Rust loop``: the same Rust environment driven from Rust (``_activepi.rust_loop``);
- ``Rust loop, full``: the Rust loop with ball and pin in the dynamics at every sub-step (no
  pre-hit track, no detachment: the physics the pyode version does);
- ``pyode``: ``pyode_batting.py``, the scene written on Debian's python3-pyode.
"""

from __future__ import annotations

import argparse
import time

import gymnasium
import numpy as np

import activepi
from activepi import _activepi

STEPS = 12


def gym_loop(env, actions) -> float:
    started = time.perf_counter()
    for seed, row in enumerate(actions):
        env.reset(seed=seed)
        for a in row:
            env.step(int(a))
    return time.perf_counter() - started


def pyode_loop(actions) -> float:
    import pyode_batting

    rng = np.random.default_rng(0)
    deltas = rng.standard_normal((len(actions), STEPS, 2)).tolist()
    rows = actions.tolist()
    started = time.perf_counter()
    for row, d in zip(rows, deltas):
        pyode_batting.episode(row, d)
    return time.perf_counter() - started


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=200)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    actions = np.random.default_rng(1).integers(0, 2, (args.episodes, STEPS))
    contestants = {
        "gymnasium.make": lambda: gym_loop(gymnasium.make("activepi/Batting-v0"), actions),
        "BattingEnv": lambda: gym_loop(activepi.BattingEnv(), actions),
        "Rust loop": lambda: _activepi.rust_loop(actions.tolist(), False),
        "Rust loop, full": lambda: _activepi.rust_loop(actions.tolist(), True),
    }
    try:
        import pyode_batting

        contestants["pyode"] = lambda: pyode_loop(actions)
        best = [1, 1, 1, 1] + [0] * 8
        carry = pyode_batting.episode(best, [(0.0, 0.0)] * STEPS)
        env = activepi.BattingEnv(noise="zero")
        env.reset(seed=0)
        rust = [env.step(a)[1] for a in best][-1]
        print(f"zero-noise swing 222211111111: pyode carry {carry:.4f} m, Rust scene {rust:.4f} m")
    except ImportError as e:
        print(f"pyode not available ({e}): install Debian's python3-pyode (make deps)")
    times = {name: [] for name in contestants}
    for _ in range(args.repeats):  # interleaved, so that a change of load hits every contestant
        for name, run in contestants.items():
            times[name].append(run())
    steps = args.episodes * STEPS
    base = min(times["BattingEnv"])
    print(f"{args.episodes} episodes × {STEPS} decision steps, minimum of {args.repeats} runs")
    print(f"{'':18} {'steps/s':>10} {'µs/step':>9} {'time / BattingEnv':>18}")
    for name, ts in times.items():
        t = min(ts)
        print(f"{name:18} {steps / t:10.0f} {t / steps * 1e6:9.1f} {t / base:18.3f}")


if __name__ == "__main__":
    main()
