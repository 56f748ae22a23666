"""activepi: Active Policy Iteration (Akiyama, Hachiya & Sugiyama, IJCAI-09) from Python.

Importing the package registers three Gymnasium environments, ``activepi/Batting-v0`` (the ODE
ball-batting robot), ``activepi/ChainWalk-v0`` (the 10-state chain walk) and
``activepi/InvertedPendulum-v0`` (Lagoudakis & Parr's pendulum, docs/pendulum.md); ``fig6``, ``fig4``
and ``fig23`` run the paper's experiments as the CLI does, ``load`` reads a run the CLI wrote; ``compare`` runs active policy
iteration on any Gymnasium environment with discrete actions. See docs/python.md.
"""

import gymnasium

from . import _activepi
from .compare import (
    FIG6_CANDIDATES,
    Comparison,
    FourierBasis,
    GaussianBasis,
    LearnedPolicy,
    RbfBasis,
    TileBasis,
    compare,
)
from .envs import CHAIN_STEPS, PENDULUM_STEPS, BattingEnv, ChainWalkEnv, InvertedPendulumEnv
from .experiments import Run, fig4, fig6, fig23, load, presets

__all__ = [
    "BattingEnv",
    "ChainWalkEnv",
    "InvertedPendulumEnv",
    "Comparison",
    "FIG6_CANDIDATES",
    "FourierBasis",
    "GaussianBasis",
    "LearnedPolicy",
    "RbfBasis",
    "TileBasis",
    "Run",
    "compare",
    "fig4",
    "fig6",
    "fig23",
    "load",
    "presets",
    "scene_keys",
    "task_candidates",
]

scene_keys = _activepi.scene_keys
task_candidates = _activepi.task_candidates

# max_episode_steps is each environment's default horizon (`steps`), so the TimeLimit wrapper of
# gymnasium.make truncates where the environment itself does (docs/python.md §7.2).
for _id, _entry, _steps in (
    ("activepi/Batting-v0", "activepi.envs:BattingEnv", _activepi.BATTING_STEPS),
    ("activepi/ChainWalk-v0", "activepi.envs:ChainWalkEnv", CHAIN_STEPS),
    ("activepi/InvertedPendulum-v0", "activepi.envs:InvertedPendulumEnv", PENDULUM_STEPS),
):
    if _id not in gymnasium.registry:
        gymnasium.register(id=_id, entry_point=_entry, max_episode_steps=_steps)
