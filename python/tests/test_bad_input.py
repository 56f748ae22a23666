"""Bad constructor arguments raise ValueError naming the parameter and its allowed range, by the
same rules as the CLI (docs/python.md §7.2)."""

import gymnasium
import pytest

import activepi  # noqa: F401


@pytest.mark.parametrize(
    "kwargs, words",
    [
        ({"scene": {"ball.distance": -1.0}}, ["ball.distance", "-1", "[0, 5] m"]),
        ({"scene": {"contact.ground.bounce": 1.5}}, ["contact.ground.bounce", "[0, 1]"]),
        ({"scene": {"step.hold": 0}}, ["step.hold", "1..=10000"]),
        ({"scene": {"ball.colour": 1.0}}, ["ball.colour", "ball.distance"]),
        ({"scene": {"ball.distance": float("nan")}}, ["ball.distance", "NaN"]),
        ({"scene": {"ball.distance": "far"}}, ["ball.distance", "not a number"]),
        ({"noise": "loud"}, ["noise", "'normal' or 'zero'"]),
        ({"steps": 0}, ["steps", "1 to 10000"]),
        ({"steps": 2.5}, ["steps", "integer"]),
    ],
)
def test_batting_refuses_bad_arguments_naming_them(kwargs, words):
    with pytest.raises(ValueError) as e:
        gymnasium.make("activepi/Batting-v0", **kwargs)
    assert all(w in str(e.value) for w in words), str(e.value)


def test_overlapping_bodies_are_refused_as_the_cli_refuses_them():
    with pytest.raises(ValueError, match="overlap"):
        gymnasium.make("activepi/Batting-v0", scene={"ball.distance": 0.0})


def test_the_scene_prefix_of_a_run_config_is_accepted():
    env = gymnasium.make("activepi/Batting-v0", scene={"scene.ball.distance": 1.05})
    assert env.reset(seed=0)[0].shape == (4,)


@pytest.mark.parametrize(
    "kwargs, words",
    [({"success": 1.5}, ["success", "1.5", "0", "1"]), ({"failed_move": "sideways"}, ["failed_move", "stay"])],
)
def test_the_chain_walk_refuses_bad_arguments_naming_them(kwargs, words):
    with pytest.raises(ValueError) as e:
        gymnasium.make("activepi/ChainWalk-v0", **kwargs)
    assert all(w in str(e.value) for w in words), str(e.value)


def test_a_bad_seed_is_refused():
    env = gymnasium.make("activepi/Batting-v0")
    with pytest.raises(ValueError, match="seed"):
        env.reset(seed=-1)


def test_a_render_mode_other_than_rgb_array_is_refused():
    with pytest.raises(ValueError, match="render_mode.*rgb_array"):
        activepi.BattingEnv(render_mode="ansi")
