"""The two Gymnasium environments follow Gymnasium's Env API exactly (docs/python.md §7.2)."""

import warnings

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import activepi  # noqa: F401  (registers the environments)

IDS = ["activepi/Batting-v0", "activepi/ChainWalk-v0"]


@pytest.mark.parametrize("env_id", IDS)
def test_the_environment_checker_passes_and_warns_nothing(env_id):
    env = gymnasium.make(env_id, render_mode="rgb_array").unwrapped
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env, skip_render_check=False)
    assert [str(w.message) for w in caught] == []


@pytest.mark.parametrize("env_id", IDS)
def test_observations_are_float64_and_episodes_are_truncated_after_n_steps(env_id):
    env = gymnasium.make(env_id, steps=7)
    obs, _ = env.reset(seed=3)
    assert obs.dtype == np.float64 and env.observation_space.contains(obs)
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
    # docs/batting-scene.md §3.1: the best swing hits at decision step 4.
    assert [i["hit_step"] for i in infos] == [None] * 4 + [4] * 8


def test_an_episode_without_a_hit_pays_nothing():
    # docs/batting-scene.md §3.1: repeating a1 never reaches the ball.
    env = gymnasium.make("activepi/Batting-v0", noise="zero")
    env.reset(seed=0)
    results = [env.step(0) for _ in range(12)]
    assert sum(r[1] for r in results) == 0.0
    assert results[-1][4] == {"hit_step": None, "carry": 0.0}


def test_rgb_array_draws_arm_ball_and_pin():
    env = gymnasium.make("activepi/Batting-v0", render_mode="rgb_array")
    env.reset(seed=1)
    image = env.render()
    assert image.shape == (400, 400, 3) and image.dtype == np.uint8
    colours = {tuple(c) for c in image.reshape(-1, 3)}
    assert {(40, 80, 160), (200, 40, 40), (120, 120, 120)} <= colours
    env.step(1)
    assert not np.array_equal(env.render(), image)  # the arm moved
