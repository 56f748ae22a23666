"""An episode driven from Python equals `activepi batting simulate --noise SEED` bit for bit
(docs/python.md §7.3): reset(seed=S) runs the episode stream S."""

import gymnasium
import pytest

import activepi  # noqa: F401

SWINGS = ["2,2,2,2,1,1,1,1,1,1,1,1", "1,2,1,2,2,1,1,2,2,2,1,1", "2,2,2,2,2,2,2,2,2,2,2,2"]


def python_episode(actions: str, seed=None, **kwargs):
    env = gymnasium.make("activepi/Batting-v0", noise="zero" if seed is None else "normal", **kwargs)
    obs, _ = env.reset(seed=0 if seed is None else seed)
    states, rewards, info = [obs.tolist()], [], None
    for a in actions.split(","):
        obs, reward, _, _, info = env.step(int(a) - 1)
        states.append(obs.tolist())
        rewards.append(reward)
    return states, rewards, info


def cli_episode(cli, actions: str, noise: str, *sets: str):
    out = cli.json("batting", "simulate", "--actions", actions, "--noise", noise, *sets)
    states = [out["steps"][0]["state"]] + [s["next_state"] for s in out["steps"]]
    return states, [s["reward"] for s in out["steps"]], out


@pytest.mark.parametrize("seed, actions", [(0, SWINGS[0]), (7, SWINGS[1]), (123456789, SWINGS[2]), (2**64 - 1, SWINGS[0])])
def test_a_seeded_episode_equals_the_cli_bit_for_bit(cli, seed, actions):
    states, rewards, info = python_episode(actions, seed)
    cli_states, cli_rewards, out = cli_episode(cli, actions, str(seed))
    assert states == cli_states  # exact float equality: JSON carries shortest round-trip decimals
    assert info["hit_step"] == out["hit_step"] and info["carry"] == out["carry"]
    # The CLI credits the carry to the hit step, Gymnasium pays it on the last step: same total.
    assert sum(rewards) == sum(cli_rewards) == out["carry"]
    assert cli_rewards[out["hit_step"]] == rewards[-1]


def test_different_noise_seeds_give_different_cli_and_python_episodes(cli):
    a, _, _ = python_episode(SWINGS[0], 1)
    b, _, _ = python_episode(SWINGS[0], 2)
    assert a != b
    # The CLI draws the same two episodes from the same streams.
    assert cli_episode(cli, SWINGS[0], "1")[0] == a and cli_episode(cli, SWINGS[0], "2")[0] == b


def test_the_zero_noise_ceiling_swing_equals_the_cli(cli):
    best = cli.json("batting", "ceiling", "--top", "1")["best"]
    actions = ",".join(best[0]["actions"])  # "222211111111" in the paper's numbering
    states, rewards, info = python_episode(actions)
    cli_states, _, out = cli_episode(cli, actions, "zero")
    assert states == cli_states and rewards[-1] == out["carry"] == best[0]["carry"]
    # docs/batting-scene.md §3.1: "a2 four times, then a1" carries 6.6798 m on the canonical scene.
    assert actions == SWINGS[0] and round(rewards[-1], 4) == 6.6798


def test_the_earlier_scene_ceiling_swing_carries_2_7031_m(cli):
    # docs/batting-scene.md §3.1: with the arm plane through the ball's centre (preset arm-0.40).
    states, rewards, _ = python_episode(SWINGS[0], scene={"arm.height": 0.40})
    cli_states, _, out = cli_episode(cli, SWINGS[0], "zero", "--set", "arm.height=0.4")
    assert states == cli_states and rewards[-1] == out["carry"]
    assert round(rewards[-1], 4) == 2.7031


def test_a_scene_key_reaches_the_physics_as_on_the_cli(cli):
    states, rewards, _ = python_episode(SWINGS[1], 5, scene={"ball.distance": 1.05, "noise.std": 2})
    cli_states, cli_rewards, _ = cli_episode(cli, SWINGS[1], "5", "--set", "ball.distance=1.05", "--set", "noise.std=2")
    assert states == cli_states and sum(rewards) == sum(cli_rewards)
