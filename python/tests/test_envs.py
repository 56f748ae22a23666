"""The two Gymnasium environments follow Gymnasium's Env API exactly (docs/python.md §7.2)."""

import warnings

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import activepi

IDS = ["activepi/Batting-v0", "activepi/ChainWalk-v0"]


@pytest.mark.parametrize("env_id", IDS)
def test_the_environment_checker_passes_and_warns_nothing(env_id):
    env = gymnasium.make(env_id, render_mode="rgb_array").unwrapped
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env, skip_render_check=False)
    assert [str(w.message) for w in caught] == []


@pytest.mark.parametrize("env_id, space", [(IDS[0], gymnasium.spaces.Box), (IDS[1], gymnasium.spaces.Discrete)])
def test_observations_lie_in_their_space_and_episodes_are_truncated_after_n_steps(env_id, space):
    env = gymnasium.make(env_id, steps=7)
    obs, _ = env.reset(seed=3)
    assert isinstance(env.observation_space, space) and env.observation_space.contains(obs)
    assert obs.dtype == (np.float64 if space is gymnasium.spaces.Box else np.int64)
    assert env.action_space == gymnasium.spaces.Discrete(2)
    flags = []
    for _ in range(7):
        obs, reward, terminated, truncated, info = env.step(1)
        flags.append((terminated, truncated))
    assert flags == [(False, False)] * 6 + [(False, True)]


def test_the_carry_is_paid_once_and_info_names_its_hit_step():
    env = gymnasium.make("activepi/Batting-v0", noise="zero")
    env.reset(seed=0)
    rewards, infos = [], []
    for a in [1, 1, 1, 1] + [0] * 8:
        _, reward, _, _, info = env.step(a)
        rewards.append(reward)
        infos.append(info)
    assert rewards[:-1] == [0.0] * 11 and rewards[-1] > 6.0
    assert infos[-1]["carry"] == rewards[-1]
    assert all("carry" not in i for i in infos[:-1])  # not known before the last step
    # docs/batting-scene.md §3.1: the best swing hits at decision step 4; before it, no hit_step.
    assert [i.get("hit_step") for i in infos] == [None] * 4 + [4] * 8


def test_an_episode_without_a_hit_pays_nothing():
    # docs/batting-scene.md §3.1: repeating a1 never reaches the ball.
    env = gymnasium.make("activepi/Batting-v0", noise="zero")
    env.reset(seed=0)
    results = [env.step(0) for _ in range(12)]
    assert sum(r[1] for r in results) == 0.0
    assert results[-1][4] == {"episode_seed": 0, "carry": 0.0}


def test_rgb_array_draws_arm_ball_and_pin():
    env = gymnasium.make("activepi/Batting-v0", render_mode="rgb_array")
    env.reset(seed=1)
    image = env.render()
    assert image.shape == (400, 400, 3) and image.dtype == np.uint8
    colours = {tuple(c) for c in image.reshape(-1, 3)}
    assert {(40, 80, 160), (200, 40, 40), (120, 120, 120)} <= colours
    env.step(1)
    assert not np.array_equal(env.render(), image)  # the arm moved


def test_the_registration_truncates_where_the_environment_does():
    assert gymnasium.spec("activepi/Batting-v0").max_episode_steps == activepi.BattingEnv().steps == 12
    assert gymnasium.spec("activepi/ChainWalk-v0").max_episode_steps == activepi.ChainWalkEnv().steps == 50
    env = gymnasium.make("activepi/Batting-v0")
    assert env.spec.max_episode_steps == 12


def test_the_chain_walk_observes_the_state_index_and_info_the_papers_state():
    env = gymnasium.make("activepi/ChainWalk-v0")
    assert env.observation_space == gymnasium.spaces.Discrete(10)
    obs, info = env.reset(seed=5)
    assert isinstance(obs, np.int64) and info["state"] == obs + 1
    for _ in range(30):
        obs, reward, _, _, info = env.step(1)
        assert info["state"] == obs + 1 and reward == pytest.approx(0.3 * (7 - abs(int(obs) + 1 - 7)))


@pytest.mark.parametrize("env_id", IDS)
def test_render_without_a_render_mode_warns_and_draws_nothing(env_id):
    env = gymnasium.make(env_id).unwrapped
    env.reset(seed=0)
    with pytest.warns(UserWarning, match="without a render mode.*rgb_array"):
        assert env.render() is None


def test_the_inverted_pendulum_falls_under_random_pushes_repeats_its_seed_and_passes_the_checker():
    import copy
    import pickle

    env = gymnasium.make("activepi/InvertedPendulum-v0")
    check_env(env.unwrapped, skip_render_check=True)
    obs, _ = env.reset(seed=5)
    assert obs.shape == (2,) and np.all(np.abs(obs) <= 0.1)
    rng = np.random.default_rng(0)
    actions, rewards, terminated = [], [], False
    while not terminated:
        actions.append(int(rng.integers(3)))
        obs, reward, terminated, truncated, _ = env.step(actions[-1])
        rewards.append(reward)
        assert not truncated and len(actions) < 100
    assert rewards[-1] == -1.0 and set(rewards[:-1]) <= {0.0} and abs(obs[0]) > np.pi / 2
    # The same seed and actions give the same episode; a pickled copy mid-episode goes on alike.
    again = activepi.InvertedPendulumEnv()
    again.reset(seed=5)
    for a in actions[:-1]:
        again.step(a)
    copied = pickle.loads(pickle.dumps(again))
    assert np.array_equal(again.step(actions[-1])[0], obs)
    assert np.array_equal(copied.step(actions[-1])[0], obs) and copy.deepcopy(copied)._t == len(actions)
    fresh = activepi.InvertedPendulumEnv()
    fresh.reset(seed=1)
    with pytest.raises(ValueError, match="allowed: 0, 1 or 2"):
        fresh.step(3)
