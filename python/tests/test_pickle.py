"""Pickling and copy.deepcopy keep an environment's scene, seed and episode: the copy continues the
episode, and the episodes after it, exactly as the original does (docs/python.md §7.2)."""

import copy
import pickle

import gymnasium
import numpy as np
import pytest

import activepi

ACTIONS = [1, 1, 0, 1, 0, 0, 1, 0, 1, 1, 0, 1] * 5


def play(env, actions, resets):
    """Steps `actions`, then `resets` whole unseeded episodes; every number seen, as bytes."""
    seen = []

    def record(out):
        obs, *rest, info = out
        seen.append(np.asarray(obs, dtype=np.float64).tobytes() + repr(rest).encode() + repr(sorted(info.items())).encode())

    for a in actions:
        record(env.step(a))
    for _ in range(resets):
        record(env.reset())
        for a in ACTIONS[: env.unwrapped.steps]:
            record(env.step(a))
    return seen


@pytest.mark.parametrize("copier", [lambda e: pickle.loads(pickle.dumps(e)), copy.deepcopy], ids=["pickle", "deepcopy"])
@pytest.mark.parametrize(
    "make",
    [
        lambda: activepi.BattingEnv(scene={"ball.distance": 1.05, "noise.std": 2}, render_mode="rgb_array"),
        lambda: gymnasium.make("activepi/Batting-v0", steps=6),
        lambda: activepi.ChainWalkEnv(steps=12, success=0.7, failed_move="stay"),
        lambda: gymnasium.make("activepi/ChainWalk-v0"),
    ],
    ids=["BattingEnv", "make(Batting-v0)", "ChainWalkEnv", "make(ChainWalk-v0)"],
)
def test_a_copy_in_mid_episode_continues_it_and_the_next_episodes_identically(make, copier):
    env = make()
    env.reset(seed=7)
    for a in ACTIONS[:3]:
        env.step(a)
    twin = copier(env)
    assert twin.unwrapped._core is not env.unwrapped._core
    rest = ACTIONS[3 : env.unwrapped.steps]
    ours = play(env, rest, resets=2)
    assert play(twin, rest, resets=2) == ours
    assert len(ours) == len(rest) + 2 * (env.unwrapped.steps + 1)


def test_a_copied_batting_env_keeps_its_scene_and_draws_the_same_picture():
    env = activepi.BattingEnv(noise="zero", scene={"arm.height": 0.40}, render_mode="rgb_array")
    env.reset(seed=0)
    for a in ACTIONS[:2]:
        env.step(a)
    twin = copy.deepcopy(env)
    assert np.array_equal(twin.render(), env.render())
    rewards = [twin.step(a)[1] for a in [1, 1, 0, 0, 0, 0, 0, 0, 0, 0]]
    # With zero noise, only the actions matter: the copy plays a2 a2 then a1 × 10 from step 2.
    reference = activepi.BattingEnv(noise="zero", scene={"arm.height": 0.40})
    reference.reset(seed=0)
    assert [reference.step(a)[1] for a in ACTIONS[:2] + [1, 1] + [0] * 8][2:] == rewards
    assert rewards[-1] > 0  # the copy's swing hit the ball


def test_an_environment_never_reset_pickles_and_resets_like_the_original():
    env = activepi.ChainWalkEnv()
    twin = pickle.loads(pickle.dumps(env))
    assert twin.reset(seed=3)[1] == env.reset(seed=3)[1]
    with pytest.raises(RuntimeError, match="reset"):
        pickle.loads(pickle.dumps(activepi.BattingEnv())).step(0)
