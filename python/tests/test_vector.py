"""Both environments vectorise with gymnasium.make_vec, sync and async, and their sub-environments
run independent episodes (docs/python.md §7.2 "info", §7.3)."""

import gymnasium
import numpy as np
import pytest

import activepi  # noqa: F401

IDS = ["activepi/Batting-v0", "activepi/ChainWalk-v0"]
STEPS = 6
#: a2 four times, then a1: the best zero-noise swing, which hits at decision step 4.
SWING = [1, 1, 1, 1, 0, 0, 0]


@pytest.mark.parametrize("mode", ["sync", "async"])
@pytest.mark.parametrize("env_id", IDS)
def test_make_vec_steps_four_sub_environments_through_an_autoreset(env_id, mode):
    envs = gymnasium.make_vec(env_id, num_envs=4, vectorization_mode=mode, steps=STEPS)
    try:
        obs, info = envs.reset(seed=0)
        assert envs.single_observation_space.contains(obs[0]) and obs.shape[0] == 4
        assert info["episode_seed"].tolist() == [0, 1, 2, 3]
        truncations, seeds = [], []
        for a in SWING:  # the last step autoresets every sub-environment
            obs, reward, terminated, truncated, info = envs.step(np.full(4, a))
            truncations.append(truncated.tolist())
            seeds.append(info["episode_seed"].tolist())
            assert not terminated.any() and reward.shape == (4,)
            if env_id == "activepi/Batting-v0" and truncated.all():
                # The carry is known on the last step, in every sub-environment; the hit step in
                # those whose arm hit the ball, which the mask `_hit_step` marks.
                assert info["_carry"].all() and info["carry"].dtype == np.float64
                assert info["_hit_step"].any() and info["hit_step"].dtype == np.int64
                assert (info["carry"][~info["_hit_step"]] == 0.0).all()
                assert (info["hit_step"][info["_hit_step"]] >= 3).all() and (reward == info["carry"]).all()
        assert truncations == [[False] * 4] * (STEPS - 1) + [[True] * 4, [False] * 4]
        assert info["_episode_seed"].all() and info["episode_seed"].dtype == np.uint64
        if env_id == "activepi/Batting-v0":
            assert "_carry" not in info or not info["_carry"].any()  # a new episode: no carry yet
            assert obs.dtype == np.float64 and obs.shape == (4, 4)
        else:
            assert info["state"].dtype == np.int64 and obs.dtype == np.int64 and obs.shape == (4,)
        assert seeds[-2] == [0, 1, 2, 3] and len(set(seeds[-1]) | {0, 1, 2, 3}) == 8
    finally:
        envs.close()


def episodes(env_id, rounds, steps):
    """(episode seed, states and rewards) of every sub-environment's first `rounds` episodes."""
    envs = gymnasium.make_vec(env_id, num_envs=4, vectorization_mode="sync", steps=steps)
    obs, info = envs.reset(seed=0)
    out = []
    for _ in range(rounds):
        trajectory, seeds = [obs.reshape(4, -1)], info["episode_seed"].tolist()
        for _ in range(steps):
            obs, reward, _, truncated, info = envs.step(np.ones(4, dtype=np.int64))
            trajectory.append(np.column_stack([obs.reshape(4, -1), reward]))
        assert truncated.all()
        out += [(seeds[i], np.concatenate([t[i] for t in trajectory]).tobytes()) for i in range(4)]
        obs, _, _, _, info = envs.step(np.ones(4, dtype=np.int64))  # the autoreset
    envs.close()
    return out


# The chain walk's episodes are long enough that two independent ones practically never agree.
@pytest.mark.parametrize("env_id, steps", [(IDS[0], STEPS), (IDS[1], 40)])
def test_vectorised_sub_environments_run_independent_episodes(env_id, steps):
    ran = episodes(env_id, rounds=3, steps=steps)
    # 4 sub-environments × 3 episodes: twelve episode streams and twelve different episodes. Before
    # the streams were drawn from np_random, sub-environment i ran streams i, i + 1, ...: episode 2
    # of sub-environment 0 replayed episode 1 of sub-environment 1.
    assert len({seed for seed, _ in ran}) == 12
    assert len({trajectory for _, trajectory in ran}) == 12
    assert episodes(env_id, rounds=3, steps=steps) == ran  # and make_vec(...).reset(seed=0) is reproducible
