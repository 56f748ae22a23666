"""Gymnasium environments of the batting robot and the chain walk (docs/python.md §7.2).

Both are thin layers over the Rust environments the learner itself uses (`BattingCore`,
`ChainCore` of the extension module); a seed passed to ``reset`` names the same episode
stream as ``activepi batting simulate --noise SEED`` (docs/python.md §7.3).
"""

from __future__ import annotations

import math
from numbers import Integral, Real
from typing import Any, Mapping, Optional

import gymnasium
import numpy as np
from gymnasium import spaces

from . import _activepi
from ._render import draw_batting, draw_chain

_SEEDS = 2**64
MAX_STEPS = 10_000
#: The bound of the observation space on φ̇1 and φ̇2 (rad/s): 50 turns a second, about ten times the
#: fastest rate of 24,000 random decision steps on the canonical scene (34 rad/s, docs/python.md §7.2).
#: Hinge angles are in [−π, π] by construction.
MAX_RATE = 100 * math.pi


def _check_steps(steps: Any) -> int:
    if isinstance(steps, bool) or not isinstance(steps, Integral) or not 1 <= steps <= MAX_STEPS:
        raise ValueError(f"invalid value for `steps`: {steps!r} (allowed: an integer from 1 to {MAX_STEPS})")
    return int(steps)


def _check_render_mode(render_mode: Optional[str], allowed: list) -> Optional[str]:
    if render_mode is not None and render_mode not in allowed:
        raise ValueError(f"invalid value for `render_mode`: {render_mode!r} (allowed: None or {allowed})")
    return render_mode


def scene_text(scene: Optional[Mapping[str, Any]]) -> list:
    """(key, text) pairs of a scene mapping in the CLI's dotted form, numbers written so that Rust
    parses exactly the value given (``repr`` of a float round-trips)."""
    if scene is None:
        return []
    if not isinstance(scene, Mapping):
        raise ValueError(f"invalid value for `scene`: {scene!r} (allowed: a mapping of dotted keys to numbers)")
    pairs = []
    for key, value in scene.items():
        if not isinstance(key, str):
            raise ValueError(f"invalid scene key {key!r} (allowed: dotted keys such as 'ball.distance')")
        if isinstance(value, bool) or not isinstance(value, Real):
            raise ValueError(f"scene parameter {key} = {value!r} is not a number")
        pairs.append((key, repr(int(value)) if isinstance(value, Integral) else repr(float(value))))
    return pairs


class _Seeded(gymnasium.Env):
    """Episode seeds: ``reset(seed=S)`` runs the episode stream S; each later ``reset()`` without a
    seed runs S + 1, S + 2, ... (mod 2^64); before any seed, the first is drawn from ``np_random``."""

    _next_seed: Optional[int] = None

    def _episode_seed(self, seed: Optional[int]) -> int:
        if seed is not None:
            if isinstance(seed, bool) or not isinstance(seed, Integral) or not 0 <= seed < _SEEDS:
                raise ValueError(f"invalid value for `seed`: {seed!r} (allowed: an integer from 0 to 2**64 - 1)")
            super().reset(seed=int(seed))
            self._next_seed = int(seed)
        elif self._next_seed is None:
            self._next_seed = int(self.np_random.integers(0, 2**63))
        episode = self._next_seed
        self._next_seed = (episode + 1) % _SEEDS
        return episode


class BattingEnv(_Seeded):
    """The ball-batting robot of the paper's §5 (docs/batting-scene.md §3) on the canonical ODE scene.

    Observation: s = (φ1, φ̇1, φ2, φ̇2), float64. Actions: 0 = a1 = (50, −35) N·m, 1 = a2 = (−50, 10) N·m,
    each held for 75 ms. The episode is truncated after ``steps`` decision steps; it never terminates.
    The reward is the carry of the ball (m), paid once the carry is known: the ball's flight is
    simulated after the last decision step, so the carry arrives on that step, and
    ``info["hit_step"]`` names the decision step of the hit it belongs to (docs/python.md §7.2).

    Arguments: ``steps`` (N, default 12), ``noise`` (``"normal"``: torque noise δ ~ N(0, 1) from the
    episode stream; ``"zero"``: δ = 0), ``scene`` (scene keys in the CLI's dotted form, e.g.
    ``{"ball.distance": 1.05}``, checked by the CLI's rules) and ``render_mode`` (``"rgb_array"``).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 13}

    def __init__(
        self,
        steps: int = _activepi.BATTING_STEPS,
        noise: str = "normal",
        scene: Optional[Mapping[str, Any]] = None,
        render_mode: Optional[str] = None,
    ):
        self.steps = _check_steps(steps)
        if noise not in ("normal", "zero"):
            raise ValueError(f"invalid value for `noise`: {noise!r} (allowed: 'normal' or 'zero')")
        self.noise = noise
        self.render_mode = _check_render_mode(render_mode, self.metadata["render_modes"])
        self._core = _activepi.BattingCore(scene_text(scene), noise == "zero")
        high = np.array([math.pi, MAX_RATE, math.pi, MAX_RATE])
        self.observation_space = spaces.Box(-high, high, dtype=np.float64)
        self.action_space = spaces.Discrete(2)
        self._t: Optional[int] = None

    def reset(self, *, seed: Optional[int] = None, options: Optional[dict] = None):
        episode_seed = self._episode_seed(seed)
        obs = self._core.reset(episode_seed)
        self._t = 0
        return obs, {"episode_seed": episode_seed, "hit_step": None, "carry": None}

    def step(self, action):
        if self._t is None or self._t >= self.steps:
            raise RuntimeError("BattingEnv.step: call reset() first (the episode is over or never started)")
        if not self.action_space.contains(action):
            raise ValueError(f"invalid action {action!r} (allowed: 0 = a1 or 1 = a2)")
        obs = self._core.step(int(action))
        self._t += 1
        truncated = self._t == self.steps
        reward, carry = 0.0, None
        if truncated:
            finished = self._core.finish()
            carry = finished[1] if finished is not None else 0.0
            reward = carry
        return obs, reward, False, truncated, {"hit_step": self._core.hit_step(), "carry": carry}

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        picture = self._core.picture()
        if picture is None:
            raise RuntimeError("BattingEnv.render: call reset() first")
        return draw_batting(picture)


class ChainWalkEnv(_Seeded):
    """The 10-state chain walk of the paper's §3–4 (docs/chain-walk.md §2).

    Observation: the 0-based state index as a float64 vector of one element (the paper's state is
    index + 1). Actions: 0 = L, 1 = R; the intended move succeeds with probability ``success``, a
    failed one goes the opposite way (``failed_move="opposite"``) or stays (``"stay"``). Reward
    0.3·(7 − |s' − 7|). The start state is uniform; the episode is truncated after ``steps``
    (default 50, Figure 4's test episodes).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 4}

    def __init__(
        self,
        steps: int = 50,
        success: float = 0.9,
        failed_move: str = "opposite",
        render_mode: Optional[str] = None,
    ):
        self.steps = _check_steps(steps)
        if isinstance(success, bool) or not isinstance(success, Real) or math.isnan(success):
            raise ValueError(f"invalid value for `success`: {success!r} (allowed: a number in [0, 1])")
        self.render_mode = _check_render_mode(render_mode, self.metadata["render_modes"])
        self._core = _activepi.ChainCore(float(success), failed_move)
        states = _activepi.CHAIN_STATES
        self.observation_space = spaces.Box(0.0, float(states - 1), shape=(1,), dtype=np.float64)
        self.action_space = spaces.Discrete(2)
        self._t: Optional[int] = None
        self._state = 0

    def _obs(self) -> np.ndarray:
        return np.array([float(self._state)], dtype=np.float64)

    def reset(self, *, seed: Optional[int] = None, options: Optional[dict] = None):
        episode_seed = self._episode_seed(seed)
        self._state = self._core.reset(episode_seed)
        self._t = 0
        return self._obs(), {"episode_seed": episode_seed, "state": self._state + 1}

    def step(self, action):
        if self._t is None or self._t >= self.steps:
            raise RuntimeError("ChainWalkEnv.step: call reset() first (the episode is over or never started)")
        if not self.action_space.contains(action):
            raise ValueError(f"invalid action {action!r} (allowed: 0 = L or 1 = R)")
        self._state, reward = self._core.step(int(action))
        self._t += 1
        return self._obs(), reward, False, self._t == self.steps, {"state": self._state + 1}

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        return draw_chain(self._state, _activepi.CHAIN_STATES)
