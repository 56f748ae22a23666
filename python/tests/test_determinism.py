"""Determinism (docs/python.md §7.3): the same seed gives the same episode, different seeds differ,
and a reset without a seed runs a stream drawn from np_random, reproducibly."""

import gymnasium
import numpy as np
import pytest

import activepi  # noqa: F401


def episode(env, seed, actions):
    obs, _ = env.reset(seed=seed)
    out = [np.atleast_1d(obs)]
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


@pytest.mark.parametrize("env_id", ["activepi/Batting-v0", "activepi/ChainWalk-v0"])
def test_an_unseeded_reset_draws_its_stream_from_np_random_and_reset_seed_replays_it(env_id):
    env = gymnasium.make(env_id)
    actions = [1, 1, 0, 1]
    assert env.reset(seed=40)[1]["episode_seed"] == 40
    streams = [int(env.reset()[1]["episode_seed"]) for _ in range(3)]
    # The next streams are not 41, 42, 43 (which sub-environments seeded 41.. run first), and a
    # second environment seeded 40 draws the same ones.
    assert len(set(streams)) == 3 and not set(streams) & {41, 42, 43}
    again = gymnasium.make(env_id)
    again.reset(seed=40)
    assert [int(again.reset()[1]["episode_seed"]) for _ in range(3)] == streams
    # info["episode_seed"] replays an episode, here the last unseeded one: reset(seed=E) runs stream E.
    env.reset(seed=40)
    obs, info = [env.reset() for _ in range(3)][-1]
    follow = np.concatenate([np.atleast_1d(obs)] + [np.atleast_1d(env.step(a)[0]) for a in actions])
    direct = np.concatenate([np.atleast_1d(env.reset(seed=int(info["episode_seed"]))[0])]
                            + [np.atleast_1d(env.step(a)[0]) for a in actions])
    assert int(info["episode_seed"]) == streams[-1] and np.array_equal(follow, direct)
