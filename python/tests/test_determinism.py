"""Determinism (docs/python.md §7.3): the same seed gives the same episode, different seeds differ,
and a reset without a seed continues with the next episode stream."""

import gymnasium
import numpy as np
import pytest

import activepi  # noqa: F401


def episode(env, seed, actions):
    obs, _ = env.reset(seed=seed)
    out = [obs]
    for a in actions:
        obs, reward, *_ = env.step(a)
        out.append(np.append(obs, reward))
    return np.concatenate(out)


@pytest.mark.parametrize("env_id", ["activepi/Batting-v0", "activepi/ChainWalk-v0"])
def test_the_same_seed_gives_the_same_episode_and_other_seeds_differ(env_id):
    env = gymnasium.make(env_id)
    actions = [1, 0, 1, 1, 0, 0, 1, 0, 1, 1, 0, 1]
    first = episode(env, 11, actions)
    assert np.array_equal(first, episode(env, 11, actions))
    assert np.array_equal(first, episode(gymnasium.make(env_id), 11, actions))
    others = [episode(env, s, actions) for s in (12, 13, 14)]
    assert all(not np.array_equal(first, o) for o in others)


def test_an_unseeded_reset_runs_the_next_episode_stream():
    env = gymnasium.make("activepi/Batting-v0")
    actions = [1, 1, 0, 1]
    env.reset(seed=40)
    obs, info = env.reset()
    assert info["episode_seed"] == 41
    follow = np.concatenate([obs] + [env.step(a)[0] for a in actions])
    direct = np.concatenate([env.reset(seed=41)[0]] + [env.step(a)[0] for a in actions])
    assert np.array_equal(follow, direct)
