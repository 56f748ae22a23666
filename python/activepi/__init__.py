"""activepi: Active Policy Iteration (Akiyama, Hachiya & Sugiyama, IJCAI-09) from Python.

Importing the package registers two Gymnasium environments, ``activepi/Batting-v0`` (the ODE
ball-batting robot) and ``activepi/ChainWalk-v0`` (the 10-state chain walk); ``fig6``, ``fig4``
and ``fig23`` run the paper's experiments as the CLI does; ``compare`` runs active policy
iteration on any Gymnasium environment with discrete actions. See docs/python.md.
"""

import gymnasium

from . import _activepi
from .compare import FIG6_CANDIDATES, Comparison, GaussianBasis, compare
from .envs import BattingEnv, ChainWalkEnv
from .experiments import Run, fig4, fig6, fig23, presets, table

__all__ = [
    "BattingEnv",
    "ChainWalkEnv",
    "Comparison",
    "FIG6_CANDIDATES",
    "GaussianBasis",
    "Run",
    "compare",
    "fig4",
    "fig6",
    "fig23",
    "presets",
    "scene_keys",
    "table",
]

scene_keys = _activepi.scene_keys

for _id, _entry in (("activepi/Batting-v0", "activepi.envs:BattingEnv"), ("activepi/ChainWalk-v0", "activepi.envs:ChainWalkEnv")):
    if _id not in gymnasium.registry:
        gymnasium.register(id=_id, entry_point=_entry)
