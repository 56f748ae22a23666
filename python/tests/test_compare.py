"""compare: the Rust learner on a Gymnasium environment written in Python (docs/python.md §7.5)."""

import gymnasium
import numpy as np
import pytest

import activepi

# CartPole's (x, ẋ, θ, θ̇): centres across the range an episode of 30 steps visits.
BASIS = activepi.GaussianBasis.grid([[0.0], [-1.0, 0.0, 1.0], [-0.1, 0.0, 0.1], [-1.5, 0.0, 1.5]], [1.0, 1.0, 0.1, 1.0])
SMALL = dict(trials=4, seed=3, iterations=3, episodes=10, steps=30, criterion_repeats=2, test_episodes=10)


@pytest.fixture(scope="module")
def cartpole():
    return activepi.compare(lambda: gymnasium.make("CartPole-v1"), BASIS, ["k=2", "AL", "random"], **SMALL)


def test_compare_on_cartpole_returns_finite_numbers_and_al_beats_the_uniform_policy(cartpole):
    assert cartpole.strategies == ["k=2", "AL", "random"]
    assert cartpole.returns.shape == (3, 4, 4) and np.isfinite(cartpole.returns).all()
    assert np.isfinite(cartpole.discounted).all()
    # Every strategy starts from the uniform policy, tested on the same episodes.
    assert (cartpole.returns[:, :, 0] == cartpole.uniform).all()
    assert cartpole.mean()["AL"][-1] > cartpole.uniform.mean() + 2.0
    # The task's default candidates: three ε-greedy ones and one biased to each of the 2 actions.
    assert set(cartpole.chosen[1, :, 1:].ravel().tolist()) <= {1, 2, 3, 4, 5}
    assert (cartpole.chosen[0, :, 1:] == 2).all()


def test_compare_is_deterministic_for_a_seed(cartpole):
    again = activepi.compare(lambda: gymnasium.make("CartPole-v1"), BASIS, ["k=2", "AL", "random"], **SMALL)
    assert np.array_equal(again.returns, cartpole.returns)


class NaNAfter(gymnasium.Wrapper):
    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        return obs * np.nan, reward, terminated, truncated, info


def test_a_non_finite_observation_raises_naming_the_call():
    with pytest.raises(ValueError, match=r"env.step\(\d\) at step 1 .* non-finite observation"):
        activepi.compare(lambda: NaNAfter(gymnasium.make("CartPole-v1")), BASIS, ["AL"], trials=1, iterations=1)


class InfReward(gymnasium.Wrapper):
    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        return obs, float("inf"), terminated, truncated, info


def test_a_non_finite_reward_raises_naming_the_call():
    with pytest.raises(ValueError, match="non-finite reward inf"):
        activepi.compare(lambda: InfReward(gymnasium.make("CartPole-v1")), BASIS, ["k=1"], trials=1, iterations=1)


def test_a_python_exception_in_the_environment_reaches_the_caller():
    class Broken(gymnasium.Wrapper):
        def step(self, action):
            raise KeyError("broken on purpose")

    with pytest.raises(KeyError, match="broken on purpose"):
        activepi.compare(lambda: Broken(gymnasium.make("CartPole-v1")), BASIS, ["AL"], trials=1, iterations=1)


@pytest.mark.parametrize(
    "kwargs, words",
    [
        (dict(strategies=["k=9"]), ["k=9"]),
        (dict(strategies=["best"]), ["best", "AL"]),
        (dict(trials=0), ["trials", "0"]),
        (dict(basis=activepi.GaussianBasis(np.zeros((2, 3)), np.ones(3))), ["basis.centres", "(2, 3)"]),
        (dict(basis=activepi.GaussianBasis(np.zeros((2, 4)), np.zeros(4))), ["widths", "> 0"]),
        (dict(candidates=[(1.5, None, 0.0)]), ["epsilon", "1.5"]),
        (dict(env=lambda: gymnasium.make("CartPole-v1", max_episode_steps=5), steps=30), ["truncated", "steps = 30", "time limit"]),
    ],
)
def test_bad_arguments_raise_value_errors_naming_them(kwargs, words):
    args = dict(basis=BASIS, strategies=["AL"], trials=1, iterations=1, episodes=2, criterion_repeats=1, test_episodes=1)
    env = kwargs.pop("env", lambda: gymnasium.make("CartPole-v1"))
    args.update(kwargs)
    with pytest.raises(ValueError) as e:
        activepi.compare(env, **args)
    assert all(w in str(e.value) for w in words), str(e.value)


def test_an_environment_without_discrete_actions_is_refused():
    with pytest.raises(ValueError, match="Discrete"):
        activepi.compare(lambda: gymnasium.make("Pendulum-v1"), activepi.GaussianBasis(np.zeros((1, 3)), 1.0))


def test_records_and_to_frame_give_every_number_in_long_format(cartpole):
    records = cartpole.records()
    assert len(records) == 3 * 4 * 4 * 3  # strategies × trials × iterations 0..3 × metrics
    assert {"strategy": "AL", "trial": 2, "iteration": 3, "metric": "undiscounted",
            "value": cartpole.undiscounted[1, 2, 3]} in records
    assert {"strategy": "k=2", "trial": 0, "iteration": 1, "metric": "chosen", "value": 2.0} in records
    frame = cartpole.to_frame()
    assert list(frame.columns) == ["strategy", "trial", "iteration", "metric", "value"]
    discounted = frame[frame.metric == "discounted"].pivot_table(index=["strategy", "trial"], columns="iteration", values="value")
    assert np.array_equal(discounted.loc["random"].to_numpy(), cartpole.discounted[2])
    means = frame[frame.metric == "undiscounted"].groupby(["strategy", "iteration"])["value"].mean()
    assert np.allclose(means.loc["AL"].to_numpy(), cartpole.mean()["AL"], rtol=0, atol=1e-12)


def test_the_controls_run_and_choose_as_they_are_defined():
    # random among k=2 and k=3 never picks k=1; anti-AL picks the candidate of the largest J̄,
    # so it never agrees with AL at the first iteration, where both see the same draws.
    out = activepi.compare(lambda: gymnasium.make("CartPole-v1"), BASIS, ["AL", "anti-AL", "random:k=2+k=3"],
                           **dict(SMALL, trials=3, iterations=2))
    assert out.strategies == ["AL", "anti-AL", "random:k=2+k=3"]
    assert set(out.chosen[2, :, 1:].ravel().tolist()) <= {2, 3}
    assert (out.chosen[0, :, 1] != out.chosen[1, :, 1]).all()
    assert np.isfinite(out.returns).all()


def test_a_control_that_names_no_candidate_or_one_candidate_is_refused():
    for bad in ["random:k=2+k=9", "random:k=2", "anti-al"]:
        with pytest.raises(ValueError, match="strateg"):
            activepi.compare(lambda: gymnasium.make("CartPole-v1"), BASIS, [bad], trials=1, iterations=1)


def test_j_form_is_a_choice_and_an_unknown_form_is_refused():
    common = dict(SMALL, trials=1, iterations=1)
    trace = activepi.compare(lambda: gymnasium.make("CartPole-v1"), BASIS, ["AL"], j_form="trace", **common)
    assert np.isfinite(trace.returns).all()
    with pytest.raises(ValueError, match="j_form"):
        activepi.compare(lambda: gymnasium.make("CartPole-v1"), BASIS, ["AL"], j_form="frobenius", **common)


PENDULUM = dict(trials=2, seed=2, iterations=2, episodes=8, steps=20, criterion_repeats=2, test_episodes=5)


@pytest.mark.parametrize("basis", [activepi.FourierBasis(order=2), activepi.RbfBasis(per_axis=3),
                                   activepi.TileBasis(tilings=4, tiles=3), activepi.RbfBasis(per_axis=3, bounds="space")])
def test_a_basis_built_from_the_task_learns_and_reports_what_each_fit_cost(basis):
    c = activepi.compare(lambda: gymnasium.make("activepi/InvertedPendulum-v0"), basis, ["k=1", "AL"],
                         weights="self-normalised", nu="iwcv", test_policy="greedy", test_steps=50, **PENDULUM)
    assert c.returns.shape == (2, 2, 3) and np.isfinite(c.returns).all()
    # Iteration 0 has no fit; every later fit has an effective sample size within (0, n].
    assert np.isnan(c.ess[:, :, 0]).all()
    assert ((c.ess[:, :, 1:] > 0) & (c.ess[:, :, 1:] <= c.reward_samples[:, :, 1:] + 1e-9)).all()
    # Rewarded samples are M x N per iteration at most; AL also simulates J's reward-free draws.
    assert (c.reward_samples[:, :, -1] <= 2 * 8 * 20).all()
    assert (c.transitions[0] == c.reward_samples[0]).all()
    assert (c.transitions[1, :, 1:] > c.reward_samples[1, :, 1:]).all()
    assert c.chosen[1, :, 1:].max() <= 3 + 3  # the pendulum's 3 actions give 6 candidates


def test_a_task_basis_and_the_learning_options_are_refused_by_name():
    pendulum = lambda: gymnasium.make("activepi/InvertedPendulum-v0")
    cases = [
        (dict(basis=activepi.FourierBasis(order=0)), "basis.order"),
        (dict(basis=activepi.TileBasis(tiles=0)), "basis.tiles"),
        (dict(basis=activepi.FourierBasis(order=8, bounds=([0.0], [1.0]))), "bounds"),
        (dict(basis=activepi.FourierBasis(bounds="nowhere")), "basis.bounds"),
        (dict(basis=activepi.FourierBasis(quantile=0.5)), "basis.quantile"),
        (dict(basis=activepi.FourierBasis(), weights="truncated:0.5"), "weights"),
        (dict(basis=activepi.FourierBasis(), test_policy="lucky"), "test_policy"),
        (dict(basis=activepi.FourierBasis(), nu="often"), "nu"),
        (dict(basis=activepi.FourierBasis(), estimator="lasso"), "estimator"),
    ]
    for kwargs, name in cases:
        basis = kwargs.pop("basis")
        with pytest.raises(ValueError, match=name):
            activepi.compare(pendulum, basis, ["k=1"], **kwargs, **PENDULUM)
    # CartPole's velocities are unbounded: its space cannot normalise a basis.
    with pytest.raises(ValueError, match=r"basis.bounds.*infinite"):
        activepi.compare(lambda: gymnasium.make("CartPole-v1"), activepi.FourierBasis(bounds="space"), ["k=1"], **PENDULUM)


def test_the_task_candidates_favour_no_action():
    c = activepi.task_candidates(4)
    assert len(c) == 7 and [a for (_, a, _) in c[3:]] == [0, 1, 2, 3]
    assert all(alpha is None and mu == 0.0 for (_, alpha, mu) in c[:3])


def test_parallel_trials_give_the_serial_result_and_progress_counts_every_job():
    make = lambda: gymnasium.make("activepi/InvertedPendulum-v0")
    basis = activepi.FourierBasis(order=2)
    seen = []
    serial = activepi.compare(make, basis, ["k=1", "AL"], progress=lambda done, total: seen.append((done, total)),
                              **PENDULUM)
    parallel = activepi.compare(make, basis, ["k=1", "AL"], threads=2, **PENDULUM)
    for name in ("returns", "discounted", "chosen", "ess", "reward_samples", "transitions"):
        assert np.array_equal(getattr(serial, name), getattr(parallel, name), equal_nan=True), name
    # Two trials of two strategies: four jobs, each reported once, in order, out of four.
    assert seen == [(1, 4), (2, 4), (3, 4), (4, 4)]


def test_a_failing_progress_callback_stops_the_run_with_its_exception():
    def broken(done, total):
        raise RuntimeError("progress broke")

    for threads in (1, 2):
        with pytest.raises(RuntimeError, match="progress broke"):
            activepi.compare(lambda: gymnasium.make("activepi/InvertedPendulum-v0"), activepi.FourierBasis(order=2),
                             ["k=1"], threads=threads, progress=broken, **PENDULUM)
    with pytest.raises(ValueError, match="threads"):
        activepi.compare(lambda: gymnasium.make("activepi/InvertedPendulum-v0"), activepi.FourierBasis(order=2),
                         ["k=1"], threads=0, **PENDULUM)
    with pytest.raises(ValueError, match="progress"):
        activepi.compare(lambda: gymnasium.make("activepi/InvertedPendulum-v0"), activepi.FourierBasis(order=2),
                         ["k=1"], progress="loud", **PENDULUM)


def test_the_learned_policies_come_back_act_as_their_theta_says_and_save_and_load(tmp_path):
    make = lambda: gymnasium.make("activepi/InvertedPendulum-v0")
    c = activepi.compare(make, activepi.FourierBasis(order=2), ["k=1", "AL"], test_policy="greedy", **PENDULUM)
    policy = c.policy("AL", 1, 2)
    # 3 actions x 9 Fourier features; θ̂ is the one the fit produced, Q̂ is linear in it.
    assert policy.theta.shape == (27,) and np.isfinite(policy.theta).all()
    obs = np.array([0.05, -0.2])
    q = policy.q(obs)
    assert policy.act(obs) == int(np.argmax(q))
    path = tmp_path / "policy.json"
    policy.save(path)
    again = activepi.LearnedPolicy.load(path)
    assert np.array_equal(again.theta, policy.theta) and np.array_equal(again.q(obs), q)
    # A greedy rollout of the saved policy on the environment itself.
    total, frames = again.rollout(make(), seed=3, steps=50)
    assert total in (0.0, -1.0) and frames == []
    # The best iteration is chosen per trial on held-out episodes and scored on the test ones.
    assert c.best_iteration.shape == (2, 2) and ((c.best_iteration >= 1) & (c.best_iteration <= 2)).all()
    for i in range(2):
        for t in range(2):
            assert c.best_return[i, t] == c.returns[i, t, c.best_iteration[i, t]]
    # Refused: a damaged file, an iteration without a fit, a strategy that did not run.
    path.write_text('{"basis": "task", "theta": [1.0]}')
    with pytest.raises(ValueError, match="policy"):
        activepi.LearnedPolicy.load(path)
    with pytest.raises(ValueError, match="iteration"):
        c.policy("AL", 0, 0)
    with pytest.raises(ValueError, match="strategy"):
        c.policy("k=9", 0, 1)
    with pytest.raises(ValueError, match="obs"):
        policy.act([0.0])


def test_cartpole_is_learned_with_a_fourier_basis_from_sampled_states():
    # A reduced-scale studies/tasks/cartpole.py: horizon 200, 30 episodes, 2 iterations, 4 trials.
    c = activepi.compare(lambda: gymnasium.make("CartPole-v1"), activepi.FourierBasis(order=2), ["on-policy"], 4,
                         seed=1, steps=200, episodes=30, iterations=2, gamma=0.99, estimator="lstd-q", nu=0.0,
                         ridge=1e-4, test_episodes=20, test_steps=200, test_policy="greedy", held_out_episodes=5,
                         threads=2)
    best = c.best()["on-policy"]
    # The uniform policy balances about 22 steps; the best iteration's greedy policy several times that.
    assert best >= 100 and best > 4 * c.uniform.mean(), (best, c.uniform.mean())
