"""Active policy iteration on Gymnasium's CartPole-v1, called from Python (docs/python.md §7.5).

AL (the sampling policy chosen each iteration by the reward-free criterion J) against the three
fixed candidates of Figure 6 and the two passive baselines, on-policy and random. The Rust learner
calls CartPole for every step. Run it after `make python`:

    .venv/bin/python examples/cartpole_compare.py [trials]
"""

import sys

import gymnasium

import activepi

# A Gaussian on a grid of CartPole's (x, ẋ, θ, θ̇), widths of one grid step; the last coordinate
# varies fastest.
basis = activepi.GaussianBasis.grid(
    [[-1.0, 0.0, 1.0], [-1.0, 0.0, 1.0], [-0.1, 0.0, 0.1], [-1.5, 0.0, 1.5]],
    widths=[1.0, 1.0, 0.1, 1.5],
)
trials = int(sys.argv[1]) if len(sys.argv) > 1 else 10
result = activepi.compare(
    lambda: gymnasium.make("CartPole-v1"),
    basis=basis,
    strategies=["k=1", "k=2", "k=3", "AL", "on-policy", "random"],
    candidates=activepi.FIG6_CANDIDATES,
    trials=trials,
    seed=1,
    iterations=4,
    episodes=10,
    steps=100,
    test_episodes=10,
    criterion_repeats=3,
)
means, ses = result.mean(), result.se()
print(f"CartPole-v1: mean return of 10 test episodes of at most 100 steps, {trials} trials (± standard error)")
print("iteration " + "".join(f"{s:>16}" for s in result.strategies))
for it in range(means["AL"].shape[0]):
    print(f"{it:9} " + "".join(f"{means[s][it]:9.1f} ± {ses[s][it]:4.1f}" for s in result.strategies))
print(f"uniform policy (iteration 0): {result.uniform.mean():.1f}")
