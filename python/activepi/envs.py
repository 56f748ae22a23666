"""Gymnasium environments of the batting robot, the chain walk (docs/python.md §7.2) and
Lagoudakis & Parr's inverted pendulum (docs/pendulum.md §2).

They are thin layers over the Rust environments the learner itself uses (`BattingCore`,
`ChainCore`, `PendulumCore` of the extension module); a seed passed to ``reset`` names the same episode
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
#: The chain walk's default horizon: the length of Figure 4's test episodes.
CHAIN_STEPS = 50
#: The pendulum's default horizon: the 3,000 steps (five minutes) of Lagoudakis & Parr's tests.
PENDULUM_STEPS = 3000
#: The bound of the pendulum's observation space on θ̇ (rad/s): more than ten times the fastest rate
#: of 20,000 random episodes and of 6,000 pushed always one way (8.6 rad/s; |θ| stayed below 2.33,
#: inside its bound π; docs/pendulum.md §2).
PENDULUM_MAX_RATE = 100.0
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


def _check_seed(seed: Any) -> int:
    if isinstance(seed, bool) or not isinstance(seed, Integral) or not 0 <= seed < _SEEDS:
        raise ValueError(f"invalid value for `seed`: {seed!r} (allowed: an integer from 0 to 2**64 - 1)")
    return int(seed)


class _Episodes(gymnasium.Env):
    """What both environments share: episode streams, pickling, and ``render()`` without a mode.

    Episode streams (docs/python.md §7.3): ``reset(seed=S)`` seeds ``np_random`` with S and runs the
    episode stream S (the CLI's ``--noise S``); every ``reset()`` without a seed runs a stream drawn
    from ``np_random``. Sub-environments seeded with different seeds therefore never share episodes.

    Pickling and ``copy.deepcopy`` (docs/python.md §7.2) keep the constructor's arguments,
    ``np_random`` and the episode so far (its stream and actions); the copy rebuilds the Rust
    environment and replays the episode, which is deterministic, so both continue alike.
    """

    #: The current episode: (episode seed, actions so far); None before the first reset.
    _episode: Optional[tuple] = None
    _t: Optional[int] = None

    def _new_core(self):
        raise NotImplementedError

    def _replay(self, action: int, t: int) -> None:
        """Decision step ``t`` (1-based) of the Rust environment, as ``step`` takes it and as a copy
        replays it."""
        raise NotImplementedError

    def _start(self, seed: Optional[int], options: Optional[dict]) -> int:
        """Begins an episode: seeds ``np_random`` when a seed is given and returns the episode seed."""
        if seed is not None:
            seed = _check_seed(seed)
            super().reset(seed=seed)
            episode_seed = seed
        else:
            super().reset()
            episode_seed = int(self.np_random.integers(0, _SEEDS, dtype=np.uint64))
        self._episode = (episode_seed, [])
        self._t = None  # until the Rust reset succeeded
        return episode_seed

    def _advance(self, action: int) -> None:
        """Steps the Rust environment; after a failure inside it, the episode needs a new reset."""
        t, self._t = self._t, None
        self._replay(action, t + 1)
        self._episode[1].append(action)
        self._t = t + 1

    def _warn_no_render_mode(self) -> None:
        gymnasium.logger.warn(
            f"{type(self).__name__}.render() was called without a render mode, so it draws nothing; "
            f"give render_mode='rgb_array' (allowed: {self.metadata['render_modes']}), e.g. "
            f"gymnasium.make(..., render_mode='rgb_array')"
        )

    def __getstate__(self) -> dict:
        state = self.__dict__.copy()
        state.pop("_core", None)
        return state

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self._core = self._new_core()
        if self._episode is not None and self._t is not None:
            seed, actions = self._episode
            self._core.reset(seed)
            for t, a in enumerate(actions, start=1):
                self._replay(a, t)


class BattingEnv(_Episodes):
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
        self._scene = scene_text(scene)
        self._core = self._new_core()
        high = np.array([math.pi, MAX_RATE, math.pi, MAX_RATE])
        self.observation_space = spaces.Box(-high, high, dtype=np.float64)
        self.action_space = spaces.Discrete(2)
        self._obs: Optional[np.ndarray] = None
        self._carry: Optional[float] = None

    def _new_core(self):
        return _activepi.BattingCore(self._scene, self.noise == "zero")

    def _replay(self, action: int, t: int) -> None:
        self._obs = self._core.step(action)
        self._carry = None
        if t == self.steps:
            finished = self._core.finish()
            self._carry = finished[1] if finished is not None else 0.0

    def _info(self) -> dict:
        """``episode_seed`` always; ``hit_step`` once the arm has hit the ball; ``carry`` on the last
        step. A key is left out until its value is known, so every value has one type (docs/python.md §7.2)."""
        info = {"episode_seed": np.uint64(self._episode[0])}
        hit = self._core.hit_step()
        if hit is not None:
            info["hit_step"] = hit
        if self._carry is not None:
            info["carry"] = self._carry
        return info

    def reset(self, *, seed: Optional[int] = None, options: Optional[dict] = None):
        episode_seed = self._start(seed, options)
        self._obs = self._core.reset(episode_seed)
        self._t, self._carry = 0, None
        return self._obs, self._info()

    def step(self, action):
        if self._t is None or self._t >= self.steps:
            raise RuntimeError("BattingEnv.step: call reset() first (the episode is over or never started)")
        if not self.action_space.contains(action):
            raise ValueError(f"invalid action {action!r} (allowed: 0 = a1 or 1 = a2)")
        self._advance(int(action))
        truncated = self._t == self.steps
        reward = self._carry if truncated else 0.0
        return self._obs, reward, False, truncated, self._info()

    def render(self):
        if self.render_mode is None:
            self._warn_no_render_mode()
            return None
        picture = self._core.picture()
        if picture is None:
            raise RuntimeError("BattingEnv.render: call reset() first")
        return draw_batting(dict(zip(("arm", "link_radii", "ball", "pin"), picture)))


class ChainWalkEnv(_Episodes):
    """The 10-state chain walk of the paper's §3–4 (docs/chain-walk.md §2).

    Observation: the 0-based state index, in ``Discrete(10)`` (the paper's state is index + 1,
    ``info["state"]``). Actions: 0 = L, 1 = R; the intended move succeeds with probability ``success``, a
    failed one goes the opposite way (``failed_move="opposite"``) or stays (``"stay"``). Reward
    0.3·(7 − |s' − 7|). The start state is uniform; the episode is truncated after ``steps``
    (default 50, Figure 4's test episodes).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 4}

    def __init__(
        self,
        steps: int = CHAIN_STEPS,
        success: float = 0.9,
        failed_move: str = "opposite",
        render_mode: Optional[str] = None,
    ):
        self.steps = _check_steps(steps)
        if isinstance(success, bool) or not isinstance(success, Real) or math.isnan(success):
            raise ValueError(f"invalid value for `success`: {success!r} (allowed: a number in [0, 1])")
        self.render_mode = _check_render_mode(render_mode, self.metadata["render_modes"])
        self.success, self.failed_move = float(success), failed_move
        self._core = self._new_core()
        self.observation_space = spaces.Discrete(_activepi.CHAIN_STATES)
        self.action_space = spaces.Discrete(2)
        self._state = 0
        self._reward = 0.0

    def _new_core(self):
        return _activepi.ChainCore(self.success, self.failed_move)

    def _replay(self, action: int, t: int) -> None:
        self._state, self._reward = self._core.step(action)

    def _info(self) -> dict:
        return {"episode_seed": np.uint64(self._episode[0]), "state": self._state + 1}

    def reset(self, *, seed: Optional[int] = None, options: Optional[dict] = None):
        episode_seed = self._start(seed, options)
        self._state = self._core.reset(episode_seed)
        self._t = 0
        return np.int64(self._state), self._info()

    def step(self, action):
        if self._t is None or self._t >= self.steps:
            raise RuntimeError("ChainWalkEnv.step: call reset() first (the episode is over or never started)")
        if not self.action_space.contains(action):
            raise ValueError(f"invalid action {action!r} (allowed: 0 = L or 1 = R)")
        self._advance(int(action))
        return np.int64(self._state), self._reward, False, self._t == self.steps, self._info()

    def render(self):
        if self.render_mode is None:
            self._warn_no_render_mode()
            return None
        return draw_chain(self._state, _activepi.CHAIN_STATES)


class InvertedPendulumEnv(_Episodes):
    """Lagoudakis & Parr's inverted pendulum (2003, §9.1; docs/pendulum.md §2).

    Observation: (θ, θ̇), the pole's angle from upright and its angular velocity, float64. Actions:
    0, 1, 2 push the cart with −50, 0, +50 N, plus noise uniform in ±10 N; one step is 0.1 s. The
    episode terminates with reward −1 when |θ| > π/2 (the pole has fallen); every other step gives
    0. It starts with θ and θ̇ uniform in ±0.1 and is truncated after ``steps`` (default 3,000).
    """

    metadata = {"render_modes": []}

    def __init__(self, steps: int = PENDULUM_STEPS, render_mode: Optional[str] = None):
        self.steps = _check_steps(steps)
        self.render_mode = _check_render_mode(render_mode, self.metadata["render_modes"])
        self._core = self._new_core()
        high = np.array([math.pi, PENDULUM_MAX_RATE])
        self.observation_space = spaces.Box(-high, high, dtype=np.float64)
        self.action_space = spaces.Discrete(3)
        self._obs = np.zeros(2)
        self._reward, self._fallen = 0.0, False

    def _new_core(self):
        return _activepi.PendulumCore()

    def _replay(self, action: int, t: int) -> None:
        theta, rate, self._reward, self._fallen = self._core.step(action)
        self._obs = np.array([theta, rate])

    def _info(self) -> dict:
        return {"episode_seed": np.uint64(self._episode[0])}

    def reset(self, *, seed: Optional[int] = None, options: Optional[dict] = None):
        episode_seed = self._start(seed, options)
        self._obs = np.array(self._core.reset(episode_seed))
        self._fallen = False
        self._t = 0
        return self._obs.copy(), self._info()

    def step(self, action):
        if self._t is None or self._t >= self.steps or self._fallen:
            raise RuntimeError("InvertedPendulumEnv.step: call reset() first (the episode is over or never started)")
        if not self.action_space.contains(action):
            raise ValueError(f"invalid action {action!r} (allowed: 0, 1 or 2)")
        self._advance(int(action))
        truncated = self._t == self.steps and not self._fallen
        return self._obs.copy(), self._reward, self._fallen, truncated, self._info()
