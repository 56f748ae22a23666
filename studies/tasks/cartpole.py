"""CartPole-v1 solved with a basis built from the task (docs/bases.md, docs/python.md §7.5).

    .venv/bin/python studies/tasks/cartpole.py [TRIALS]      # default 10

A Fourier basis of order 2 on CartPole's four coordinates (81 features per action), normalised by
the states of 20 uniform-policy episodes; LSTD-Q with reuse and unweighted samples (ν = 0), ridge
1e-4, γ = 0.99; M = 100 episodes of up to N = 500 steps per iteration, L = 5, the task's
candidates, R_J = 1. Each iteration's greedy policy is tested on 100 episodes of 500 steps, and
each trial's best iteration is chosen on 20 held-out episodes. Writes
results/studies/tasks/cartpole/ (summary.json, curves.csv).
"""

import csv
import json
import pathlib
import sys
import time

import gymnasium

import activepi

ROOT = pathlib.Path(__file__).resolve().parents[2]
OUT = ROOT / "results" / "studies" / "tasks" / "cartpole"
SETTINGS = dict(steps=500, episodes=100, iterations=5, gamma=0.99, estimator="lstd-q", nu=0.0, ridge=1e-4,
                criterion_repeats=1, test_episodes=100, test_steps=500, test_policy="greedy",
                held_out_episodes=20, seed=1)
STRATEGIES = ["on-policy", "k=1", "AL"]


def main(trials: int, order: int, out: pathlib.Path) -> None:
    started = time.monotonic()
    c = activepi.compare(lambda: gymnasium.make("CartPole-v1"), activepi.FourierBasis(order=order), STRATEGIES, trials,
                         threads=2, progress=True, **SETTINGS)
    out.mkdir(parents=True, exist_ok=True)
    with open(out / "curves.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["strategy", "iteration", "mean_return", "se"])
        for s, means, ses in zip(c.strategies, c.means, c.ses):
            for l, (m, e) in enumerate(zip(means, ses)):
                w.writerow([s, l, repr(float(m)), repr(float(e))])
    summary = {
        "settings": {**SETTINGS, "basis": f"fourier order {order}, sampled bounds", "strategies": STRATEGIES, "trials": trials},
        "last": {s: float(m[-1]) for s, m in zip(c.strategies, c.means)},
        "best_held_out": {s: float(v) for s, v in c.best().items()},
        "best_iteration": {s: c.best_iteration[i].tolist() for i, s in enumerate(c.strategies)},
        "reward_samples_per_trial": {s: float(c.reward_samples[i, :, -1].mean()) for i, s in enumerate(c.strategies)},
        "wall_time_s": round(time.monotonic() - started, 1),
    }
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    print(json.dumps(summary, indent=2))


if __name__ == "__main__":
    # studies/tasks/cartpole.py [TRIALS [ORDER [JSON of settings to change [OUT]]]]
    args = sys.argv[1:]
    SETTINGS.update(json.loads(args[2]) if len(args) > 2 else {})
    main(int(args[0]) if args else 10, int(args[1]) if len(args) > 1 else 2,
         pathlib.Path(args[3]) if len(args) > 3 else OUT)
