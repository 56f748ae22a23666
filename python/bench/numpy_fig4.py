"""The chain walk's Figure 4 (active policy iteration) written in plain numpy, for timing
``activepi chain fig4`` against it side by side (docs/chain-walk.md §2.2). A benchmark, not a test:

    .venv/bin/python python/bench/numpy_fig4.py [--trials 150] [--repeats 3] [--cli PATH]

from the project root, after `make build` (the CLI it times is target/release/activepi) and
`make python` (numpy in .venv/).

It follows the method and the defaults of ``activepi chain fig4`` (docs/method.md §1): M = 5
episodes of N = 5 steps per data set, γ = 0.9, λ = 0 (minimum-norm least squares, the same
singular-value cut-off), R_J = 5 reward-free draws per candidate, J per candidate, ε-greedy
improvement ε_l = 2^−l, candidates (ε, α, μ) = (0.4, R, 0.8) and (0.4, L, 0.8), 50 test
episodes of 50 steps, and the exact expected performance. Its random numbers are numpy's, not
the Rust streams, so its curves agree with the CLI's within their standard errors, not digit
for digit. It prints both programs' final means next to the timings.
"""

from __future__ import annotations

import argparse
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np

S, A = 10, 2
LEFT, RIGHT = 0, 1
GAMMA, M, N, R_J, ITER = 0.9, 5, 5, 5, 5
TEST_EPISODES, TEST_STEPS = 50, 50
CANDIDATES = [(0.4, RIGHT, 0.8), (0.4, LEFT, 0.8)]


def model(success: float = 0.9):
    p = np.zeros((S, A, S))
    for s in range(S):
        left, right = max(s - 1, 0), min(s + 1, S - 1)
        for a in range(A):
            intended, opposite = (left, right) if a == LEFT else (right, left)
            p[s, a, intended] += success
            p[s, a, opposite] += 1.0 - success
    reward = 0.3 * (7.0 - np.abs(np.arange(1, S + 1) - 7.0))
    return p, reward, p @ reward


def basis() -> np.ndarray:
    """φ[s, a] (12 functions): Gaussians at 1, 3, 5, 7, 9 with σ = 3 per action, one constant per action."""
    centres = np.array([1.0, 3.0, 5.0, 7.0, 9.0])
    g = np.exp(-((np.arange(1, S + 1)[:, None] - centres) ** 2) / (2 * 3.0**2))
    phi = np.zeros((S, A, A * (len(centres) + 1)))
    for a in range(A):
        phi[:, a, a : A * len(centres) : A] = g
        phi[:, a, A * len(centres) + a] = 1.0
    return phi


P, REWARD, R_BAR = model()
PHI = basis()
B = PHI.shape[2]


def greedy_table(theta: np.ndarray) -> np.ndarray:
    return np.argmax(PHI @ theta, axis=1)  # ties to the lowest action


def eps_greedy(greedy: np.ndarray | None, eps: float) -> np.ndarray:
    if greedy is None:
        return np.full((S, A), 1.0 / A)
    pi = np.full((S, A), eps / A)
    pi[np.arange(S), greedy] += 1.0 - eps
    return pi


def candidate(greedy: np.ndarray | None, spec) -> np.ndarray:
    eps, alpha, mu = spec
    pi = (1.0 - mu) * eps_greedy(greedy, eps)
    pi[:, alpha] += mu
    return pi


def episodes(pi: np.ndarray, m: int, n: int, rng) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """States (m × n+1), actions and rewards (m × n) of m episodes following the table pi."""
    states = np.zeros((m, n + 1), dtype=int)
    actions = np.zeros((m, n), dtype=int)
    states[:, 0] = rng.integers(0, S, m)
    for t in range(n):
        s = states[:, t]
        a = (rng.random(m)[:, None] > np.cumsum(pi[s], axis=1)).sum(axis=1).clip(max=A - 1)
        cum = np.cumsum(P[s, a], axis=1)
        states[:, t + 1] = (rng.random(m)[:, None] > cum).sum(axis=1).clip(max=S - 1)
        actions[:, t] = a
    return states, actions, REWARD[states[:, 1:]]


def weights(states, actions, pi, sampler) -> np.ndarray:
    """Per-decision importance weights Π_{n' ≤ n} π(a|s) / π̃(a|s)."""
    s, a = states[:, :-1], actions
    return np.cumprod(pi[s, a] / sampler[s, a], axis=1)


def psi_hat(sets, pi) -> np.ndarray:
    """ψ̂[s, a] = φ(s, a) − γ · mean over the pool's next states of E_π φ(s', ·)."""
    expected = np.einsum("sa,sab->sb", pi, PHI)
    total, count = np.zeros((S, A, B)), np.zeros((S, A))
    for states, actions, *_ in sets:
        s, a, s2 = states[:, :-1].ravel(), actions.ravel(), states[:, 1:].ravel()
        np.add.at(total, (s, a), expected[s2])
        np.add.at(count, (s, a), 1.0)
    mean = np.divide(total, count[..., None], out=np.zeros_like(total), where=count[..., None] > 0)
    return PHI - GAMMA * mean


def min_norm(z: np.ndarray):
    """Z⁺ with σ ≤ σ_max (rows + B) ε counted as zero (docs/method.md §1.4)."""
    u, sigma, vt = np.linalg.svd(z, full_matrices=False)
    keep = sigma > sigma[0] * (z.shape[0] + z.shape[1]) * np.finfo(float).eps
    return (vt[keep].T / sigma[keep]) @ u[:, keep].T


def design(psi, states, actions) -> np.ndarray:
    return psi[states[:, :-1].ravel(), actions.ravel()]


def fit(sets, pi) -> np.ndarray:
    psi = psi_hat(sets, pi)
    x = np.vstack([design(psi, st, ac) for st, ac, _, _ in sets])
    w = np.concatenate([weights(st, ac, pi, sp).ravel() for st, ac, _, sp in sets])
    r = np.concatenate([rw.ravel() for _, _, rw, _ in sets])
    sw = np.sqrt(w)
    return min_norm(x * sw[:, None]) @ (r * sw)


def criterion(pi, greedy, rng) -> np.ndarray:
    total = np.zeros(len(CANDIDATES))
    for _ in range(R_J):
        fresh = []
        for spec in CANDIDATES:
            sp = candidate(greedy, spec)
            st, ac, _ = episodes(sp, M, N, rng)
            fresh.append((st, ac, None, sp))
        psi = psi_hat(fresh, pi)
        blocks = [(design(psi, st, ac), weights(st, ac, pi, sp).ravel()) for st, ac, _, sp in fresh]
        n = sum(len(w) for _, w in blocks)
        u = sum((x * w[:, None]).T @ x for x, w in blocks) / n
        for k, (x, w) in enumerate(blocks):
            sw = np.sqrt(w)
            lhat = min_norm(x * sw[:, None]) * sw  # L̂ = (W^½X)⁺ W^½
            total[k] += np.sum(u * (lhat @ lhat.T))
    return total / R_J


def performance(pi, rng) -> tuple[float, float]:
    states, actions, rewards = episodes(pi, TEST_EPISODES, TEST_STEPS, rng)
    discount = GAMMA ** np.arange(TEST_STEPS)
    monte_carlo = float((rewards @ discount).mean())
    p = np.full(S, 1.0 / S)[:, None] * pi
    exact = 0.0
    for t in range(TEST_STEPS):
        exact += GAMMA**t * float((p * R_BAR).sum())
        p = np.einsum("sa,sat->t", p, P)[:, None] * pi
    return monte_carlo, exact


def trial(strategy: str, seed: int) -> list[tuple[float, float]]:
    rng = np.random.default_rng(seed)
    pi, greedy, sets = np.full((S, A), 1.0 / A), None, []
    measured = [performance(pi, rng)]
    for l in range(1, ITER + 1):
        k = int(np.argmin(criterion(pi, greedy, rng))) if strategy == "AL" else int(strategy[-1]) - 1
        sp = candidate(greedy, CANDIDATES[k])
        st, ac, rw = episodes(sp, M, N, rng)
        sets.append((st, ac, rw, sp))
        greedy = greedy_table(fit(sets, pi))
        pi = eps_greedy(greedy, 2.0**-l)
        measured.append(performance(pi, rng))
    return measured


def numpy_run(trials: int) -> dict[str, np.ndarray]:
    return {s: np.array([trial(s, 1000 * t + i) for t in range(trials)]) for i, s in enumerate(["k=1", "k=2", "AL"])}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--trials", type=int, default=150)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--cli", default="target/release/activepi")
    args = parser.parse_args()
    rust, plain = [], []
    for _ in range(args.repeats):
        with tempfile.TemporaryDirectory() as out:
            started = time.perf_counter()
            subprocess.run(
                [args.cli, "chain", "fig4", "--trials", str(args.trials), "--out", f"{out}/run", "--quiet"], check=True
            )
            rust.append(time.perf_counter() - started)
            curves = Path(f"{out}/run/curves.csv").read_text().splitlines()
        started = time.perf_counter()
        result = numpy_run(args.trials)
        plain.append(time.perf_counter() - started)
    print(f"chain fig4, {args.trials} trials x 3 strategies x {ITER} iterations (minimum of {args.repeats}):")
    print(f"  activepi chain fig4 (whole command, files and figures included): {min(rust):8.3} s")
    print(f"  plain numpy (the runs alone):                                    {min(plain):8.3} s")
    print(f"  numpy / activepi = {min(plain) / min(rust):.1f}")
    print("final exact performance, mean ± SE over trials (numpy; the CLI's curves.csv):")
    for s, values in result.items():
        exact = values[:, -1, 1]
        cli = next(line for line in curves if line.startswith(f"{s},{ITER},exact_performance,"))
        mean, se = cli.split(",")[3], cli.split(",")[6]
        print(f"  {s:>3}: {exact.mean():6.3f} ± {exact.std(ddof=1) / np.sqrt(len(exact)):.3f}   CLI {float(mean):6.3f} ± {float(se):.3f}")


if __name__ == "__main__":
    main()
