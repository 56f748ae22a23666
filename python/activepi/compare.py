"""Active policy iteration on any Gymnasium environment (docs/python.md §7.5): the Rust learner of
docs/method.md §1.7 calls the Python environment for every step.

The environment needs a ``Discrete`` action space and a ``Box`` observation space; Q̂ is linear in a
Gaussian basis, exp(−Σ_d (s_d − c_d)² / (2 σ_d²)) per centre c and action, plus one constant per
action. Every strategy starts from the uniform policy and is tested on the same test episodes
(common random numbers), so iteration 0 of every curve is the uniform policy's performance.
"""

from __future__ import annotations

import itertools
import json
import sys
from dataclasses import dataclass
from typing import Callable, Optional, Sequence

import gymnasium
import numpy as np
from gymnasium import spaces

from . import _activepi

#: Figure 6's candidates (ε, α, μ): lean on action 0, explore, lean on action 1 (docs/batting-scene.md §3).
FIG6_CANDIDATES = ((0.1, 0, 0.7), (0.4, None, 0.0), (0.1, 1, 0.25))


@dataclass(frozen=True)
class GaussianBasis:
    """Centres (C × d) and widths σ (one, or one per observation coordinate)."""

    centres: np.ndarray
    widths: np.ndarray

    @staticmethod
    def grid(axes: Sequence[Sequence[float]], widths) -> "GaussianBasis":
        """Centres on the cartesian grid of ``axes`` (one axis per coordinate, the last varying
        fastest, as docs/batting-scene.md §3 orders the batting basis)."""
        centres = np.array(list(itertools.product(*[list(map(float, a)) for a in axes])), dtype=np.float64)
        return GaussianBasis(centres, np.broadcast_to(np.asarray(widths, dtype=np.float64), (len(axes),)).copy())


@dataclass(frozen=True)
class _TaskBasis:
    """A basis built from the task (docs/bases.md) on coordinates normalised to [0, 1]:
    ``bounds`` is ``"sampled"`` (the states of ``sample_episodes`` uniform-policy episodes, between
    their ``quantile`` and ``1 - quantile`` quantiles), ``"space"`` (the observation space's finite
    ``low`` and ``high``) or a pair ``(low, high)``."""

    def features(self) -> dict:
        raise NotImplementedError

    def resolve_bounds(self, space: spaces.Box):
        bounds = self.bounds
        if isinstance(bounds, str) and bounds == "sampled":
            return None
        if isinstance(bounds, str) and bounds == "space":
            low, high = np.asarray(space.low, dtype=np.float64).ravel(), np.asarray(space.high, dtype=np.float64).ravel()
            if not (np.all(np.isfinite(low)) and np.all(np.isfinite(high))):
                raise ValueError(
                    f"invalid value for `basis.bounds`: 'space' on an observation space with infinite bounds "
                    f"{space} (allowed: 'sampled', or a (low, high) pair)")
            return low.tolist(), high.tolist()
        try:
            low, high = bounds
            return np.asarray(low, dtype=np.float64).ravel().tolist(), np.asarray(high, dtype=np.float64).ravel().tolist()
        except (TypeError, ValueError):
            raise ValueError(f"invalid value for `basis.bounds`: {bounds!r} (allowed: 'sampled', 'space' or (low, high))") from None


@dataclass(frozen=True)
class RbfBasis(_TaskBasis):
    """Gaussians on a grid of ``per_axis`` centres per normalised coordinate, of width the grid's
    spacing, plus a constant, per action block (per_axis ** d + 1 features per action)."""

    per_axis: int = 5
    bounds: object = "sampled"
    sample_episodes: int = 20
    quantile: float = 0.01

    def features(self) -> dict:
        return {"kind": "rbf", "per_axis": self.per_axis}


@dataclass(frozen=True)
class FourierBasis(_TaskBasis):
    """``cos(pi c . x)`` for every integer vector c in {0..order}^d on the normalised coordinates
    ((order + 1) ** d features per action; c = 0 is the constant)."""

    order: int = 3
    bounds: object = "sampled"
    sample_episodes: int = 20
    quantile: float = 0.01

    def features(self) -> dict:
        return {"kind": "fourier", "order": self.order}


@dataclass(frozen=True)
class TileBasis(_TaskBasis):
    """``tilings`` grids of ``tiles`` tiles per normalised coordinate, each shifted by a fraction
    of a tile, one indicator per tile, plus a constant."""

    tilings: int = 8
    tiles: int = 4
    bounds: object = "sampled"
    sample_episodes: int = 20
    quantile: float = 0.01

    def features(self) -> dict:
        return {"kind": "tiles", "tilings": self.tilings, "tiles": self.tiles}


def _basis(basis, dim: int) -> GaussianBasis:
    if isinstance(basis, GaussianBasis):
        centres, widths = basis.centres, basis.widths
    elif isinstance(basis, dict) and set(basis) == {"centres", "widths"}:
        centres, widths = basis["centres"], basis["widths"]
    else:
        raise ValueError(
            f"invalid value for `basis`: {basis!r} (allowed: activepi.GaussianBasis or {{'centres': C × d, 'widths': σ}})"
        )
    centres = np.asarray(centres, dtype=np.float64)
    if centres.ndim != 2 or centres.shape[1] != dim or centres.shape[0] == 0:
        raise ValueError(
            f"invalid value for `basis.centres`: shape {centres.shape} (allowed: (C, {dim}) with C >= 1, "
            f"{dim} = the observation's size)"
        )
    # Widths and centres are checked by the library (experiments::compare::GaussianComparison).
    return GaussianBasis(centres, np.broadcast_to(np.asarray(widths, dtype=np.float64), (dim,)).copy())


def _integer(name: str, value) -> None:
    """Refuses what is no integer the library can take (its ranges are the library's)."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or not 0 <= value < 2**64:
        raise ValueError(f"invalid value for `{name}`: {value!r} (allowed: an integer >= 0)")


def _progress(progress):
    """``compare``'s ``progress`` as a callable ``(done, total)``, or None."""
    if progress is None or progress is False:
        return None
    if callable(progress):
        return progress
    if progress is not True:
        raise ValueError(f"invalid value for `progress`: {progress!r} (allowed: None, True or a callable (done, total))")
    try:
        from tqdm import tqdm
    except ImportError:
        def plain(done, total):
            if done % max(1, -(-total // 10)) == 0 or done == total:
                print(f"compare: {done}/{total} ({100 * done // total}%)", file=sys.stderr, flush=True)
        return plain
    bar = {}

    def draw(done, total):
        if "bar" not in bar:
            bar["bar"] = tqdm(total=total, desc="compare")
        bar["bar"].update(done - bar["bar"].n)
        if done == total:
            bar["bar"].close()
    return draw


class _Adapter:
    """What the Rust learner calls: observations as lists of floats, and plain Python numbers."""

    def __init__(self, env: gymnasium.Env):
        self.env = env

    def reset(self, seed: int):
        obs, _ = self.env.reset(seed=seed)
        return np.asarray(obs, dtype=np.float64).reshape(-1).tolist()

    def step(self, action: int):
        obs, reward, terminated, truncated, _ = self.env.step(action)
        return np.asarray(obs, dtype=np.float64).reshape(-1).tolist(), float(reward), bool(terminated), bool(truncated)


class LearnedPolicy:
    """A greedy policy ``compare`` learned: θ̂ on the comparison's basis (its sampled bounds
    resolved), acting by ``argmax_a θ̂ᵀφ(obs, a)`` with ties to the lowest action."""

    def __init__(self, json_text: str):
        self._policy = _activepi.Policy(json_text)

    @property
    def theta(self) -> np.ndarray:
        return np.asarray(json.loads(self._policy.to_json())["theta"], dtype=np.float64)

    def q(self, obs) -> np.ndarray:
        """Q̂(obs, a) for every action."""
        return np.asarray(self._policy.q(np.asarray(obs, dtype=np.float64).ravel().tolist()))

    def act(self, obs) -> int:
        """The greedy action at ``obs``."""
        return self._policy.act(np.asarray(obs, dtype=np.float64).ravel().tolist())

    def save(self, path) -> None:
        """Writes the policy (basis, bounds and θ̂) as JSON."""
        with open(path, "w", encoding="utf-8") as f:
            f.write(self._policy.to_json())

    @staticmethod
    def load(path) -> "LearnedPolicy":
        """Reads a policy ``save`` wrote; a damaged file raises ``ValueError``."""
        with open(path, encoding="utf-8") as f:
            return LearnedPolicy(f.read())

    def rollout(self, env: gymnasium.Env, seed: int = 0, steps: Optional[int] = None):
        """One greedy episode on ``env`` from ``reset(seed=seed)``, for at most ``steps`` steps
        (default: until it terminates or truncates). Returns the undiscounted return and, when the
        environment renders ``rgb_array`` frames, the list of frames (else an empty list)."""
        frames = []
        obs, _ = env.reset(seed=seed)
        rgb = getattr(env, "render_mode", None) == "rgb_array"
        if rgb:
            frames.append(env.render())
        total, n = 0.0, 0
        while steps is None or n < steps:
            obs, reward, terminated, truncated, _ = env.step(self.act(obs))
            total += float(reward)
            n += 1
            if rgb:
                frames.append(env.render())
            if terminated or truncated:
                break
        return total, frames


@dataclass
class Comparison:
    """What ``compare`` measured, per strategy, trial and iteration 0..L.

    ``undiscounted`` (also ``returns``): the mean undiscounted return of the test episodes;
    ``discounted``: their mean
    discounted return; ``chosen``: the candidate that sampled (1-based; 0 at iteration 0 and for
    ``on-policy``); ``ess``, ``reward_samples`` and ``transitions``: what each fit cost. ``uniform``: per trial, the uniform policy's return (iteration 0, shared by
    every strategy).
    """

    strategies: list
    undiscounted: np.ndarray
    discounted: np.ndarray
    chosen: np.ndarray
    #: [strategy, iteration]: the mean of ``undiscounted`` over the trials and its standard error.
    means: np.ndarray
    ses: np.ndarray
    #: [strategy, trial, iteration]: the fit's effective sample size of its importance weights
    #: (NaN at iteration 0), the rewarded samples and all transitions (rewarded and reward-free,
    #: J's draws included) simulated so far.
    ess: Optional[np.ndarray] = None
    reward_samples: Optional[np.ndarray] = None
    transitions: Optional[np.ndarray] = None
    #: The basis with its bounds resolved (JSON) and, per [strategy][trial][iteration], θ̂ (None at
    #: iteration 0): what ``policy`` builds the learned policies from.
    basis: Optional[str] = None
    theta: Optional[list] = None

    def policy(self, strategy: str, trial: int, iteration: int) -> LearnedPolicy:
        """The greedy version of the policy ``strategy`` learned in ``trial`` after ``iteration``
        (≥ 1)."""
        if strategy not in self.strategies:
            raise ValueError(f"invalid value for `strategy`: {strategy!r} (allowed: one of {self.strategies})")
        i = self.strategies.index(strategy)
        last = self.returns.shape[2] - 1
        if not (isinstance(iteration, (int, np.integer)) and 1 <= iteration <= last):
            raise ValueError(f"invalid value for `iteration`: {iteration!r} (allowed: 1..={last})")
        if not (isinstance(trial, (int, np.integer)) and 0 <= trial < self.returns.shape[1]):
            raise ValueError(f"invalid value for `trial`: {trial!r} (allowed: 0..{self.returns.shape[1]})")
        theta = self.theta[i][trial][iteration]
        return LearnedPolicy(json.dumps({"basis": json.loads(self.basis), "theta": list(theta)}))

    #: [strategy, trial]: the best iteration chosen on held-out rollouts (the iteration ≥ 1 whose
    #: held-out episodes return most, ties to the earliest) and the test episodes' return there.
    best_iteration: Optional[np.ndarray] = None
    best_return: Optional[np.ndarray] = None

    def best(self) -> dict:
        """Strategy → the mean over the trials of the return at each trial's best iteration,
        chosen on held-out rollouts and scored on the test episodes, beside ``mean()``'s last."""
        return dict(zip(self.strategies, self.best_return.mean(axis=1)))

    @property
    def returns(self) -> np.ndarray:
        """``undiscounted``, by the name earlier versions gave it."""
        return self.undiscounted

    @property
    def uniform(self) -> np.ndarray:
        return self.undiscounted[0, :, 0]

    def mean(self) -> dict:
        """Strategy → mean return over the trials at each iteration."""
        return dict(zip(self.strategies, self.means))

    def se(self) -> dict:
        """Strategy → standard error of that mean (NaN for one trial)."""
        return dict(zip(self.strategies, self.ses))

    #: The metrics of ``records()``, by array: the library's metric names (``undiscounted`` and
    #: ``discounted``, the mean undiscounted and discounted test return) and ``chosen``.
    METRICS = ("undiscounted", "discounted", "chosen")

    def records(self) -> list:
        """Every number in long format: one dict per strategy, trial, iteration and metric
        (``undiscounted``, ``discounted``, ``chosen``), with keys ``strategy``, ``trial``,
        ``iteration``, ``metric`` and ``value`` (a float)."""
        arrays = (self.undiscounted, self.discounted, self.chosen)
        out = []
        for (i, trial, iteration) in np.ndindex(self.undiscounted.shape):
            for metric, array in zip(self.METRICS, arrays):
                out.append({"strategy": self.strategies[i], "trial": trial, "iteration": iteration,
                            "metric": metric, "value": float(array[i, trial, iteration])})
        return out

    def to_frame(self):
        """``records()`` as a ``pandas.DataFrame`` (pandas is needed only here)."""
        from .experiments import _frame

        return _frame(self.records())


def compare(
    env_fn: Callable[[], gymnasium.Env],
    basis,
    strategies: Optional[Sequence[str]] = None,
    trials: int = 10,
    *,
    candidates: Optional[Sequence] = None,
    seed: int = 1,
    iterations: int = 4,
    episodes: int = 20,
    steps: int = 20,
    criterion_repeats: int = 5,
    gamma: float = 0.95,
    ridge: float = 0.0,
    cutoff: float = 1.0,
    nu=1.0,
    estimator: str = "bellman",
    weights: str = "per-decision",
    test_episodes: int = 20,
    test_steps: Optional[int] = None,
    test_gamma: Optional[float] = None,
    test_policy: str = "evaluation",
    held_out_episodes: int = 10,
    j_mode: str = "candidate",
    j_form: str = "norm",
    threads: int = 1,
    progress=None,
) -> Comparison:
    """Runs ``strategies`` (default: every fixed candidate ``k=1..``, ``AL``, ``on-policy`` and
    ``random``) for ``trials`` trials on the environment ``env_fn()`` builds. Each iteration draws
    M = ``episodes`` episodes of N = ``steps`` steps; ``candidates`` are (ε, α, μ) triples
    (docs/method.md §1.6), by default ``task_candidates(n)`` (docs/bases.md §3). ``basis`` is a
    ``GaussianBasis`` or one built from the task (``RbfBasis``, ``FourierBasis``, ``TileBasis``).
    The fit takes ``ridge``, ``cutoff``, ``nu`` (a number or ``"iwcv"``), ``estimator`` and
    ``weights`` (``per-decision``, ``truncated:C``, ``self-normalised``); test episodes run
    ``test_steps`` steps (default N), discount by ``test_gamma`` (default γ) and follow
    ``test_policy`` (``"evaluation"``, the learned ε-greedy policy, or ``"greedy"``); each trial's
    best iteration is chosen on ``held_out_episodes`` further episodes of their own. ``threads``
    workers run the trials in parallel, each on environments of its own from ``env_fn`` (the
    result does not depend on their number, provided an environment depends only on its reset
    seeds); ``progress`` is ``True`` (a tqdm bar if tqdm is installed, plain lines otherwise) or a
    callable ``(done, total)`` called once per finished trial of a strategy. Bad values raise
    ``ValueError`` naming the parameter; a non-finite observation or reward from the environment
    raises ``ValueError`` naming the call."""
    for name, value in (("trials", trials), ("iterations", iterations), ("episodes", episodes), ("steps", steps),
                        ("criterion_repeats", criterion_repeats), ("test_episodes", test_episodes), ("seed", seed)):
        _integer(name, value)
    if test_steps is not None:
        _integer("test_steps", test_steps)
    env = env_fn()
    if not isinstance(env.action_space, spaces.Discrete):
        raise ValueError(f"invalid value for `env_fn`: its action space is {env.action_space} (allowed: Discrete)")
    if not isinstance(env.observation_space, spaces.Box):
        raise ValueError(f"invalid value for `env_fn`: its observation space is {env.observation_space} (allowed: Box)")
    if int(env.action_space.start) != 0:
        raise ValueError(f"invalid value for `env_fn`: Discrete actions start at {env.action_space.start} (allowed: 0)")
    dim = int(np.prod(env.observation_space.shape))
    num_actions = int(env.action_space.n)
    if isinstance(basis, _TaskBasis):
        for name in ("sample_episodes",):
            _integer(f"basis.{name}", getattr(basis, name))
        task = dict(features=json.dumps(basis.features()), centres=[], widths=[],
                    bounds=basis.resolve_bounds(env.observation_space),
                    sample_episodes=basis.sample_episodes, quantile=float(basis.quantile))
    else:
        b = _basis(basis, dim)
        task = dict(features=None, centres=b.centres.tolist(), widths=b.widths.tolist(), bounds=None,
                    sample_episodes=1, quantile=0.0)
    if candidates is None:
        candidates = _activepi.task_candidates(num_actions)
    specs = []
    for i, c in enumerate(candidates):
        try:
            epsilon, alpha, mu = c
        except (TypeError, ValueError):
            raise ValueError(f"invalid value for `candidates[{i}]`: {c!r} (allowed: (epsilon, alpha or None, mu))") from None
        if alpha is not None and (isinstance(alpha, bool) or not isinstance(alpha, (int, np.integer)) or alpha < 0):
            raise ValueError(f"invalid value for `candidates[{i}]` alpha: {alpha!r} (allowed: None or an action index >= 0)")
        specs.append((float(epsilon), None if alpha is None else int(alpha), float(mu)))
    if strategies is None:
        strategies = [f"k={k + 1}" for k in range(len(specs))] + ["AL", "on-policy", "random"]
    _integer("threads", threads)
    _integer("held_out_episodes", held_out_episodes)
    out = _activepi.compare(lambda: _Adapter(env_fn()), dict(
        num_actions=num_actions,
        dim=dim,
        **task,
        candidates=specs,
        strategies=[str(s) for s in strategies],
        trials=trials,
        seed=seed,
        iterations=iterations,
        episodes=episodes,
        steps=steps,
        criterion_repeats=criterion_repeats,
        gamma=float(gamma),
        ridge=float(ridge),
        cutoff=float(cutoff),
        nu=str(nu),
        estimator=str(estimator),
        weights=str(weights),
        test_episodes=test_episodes,
        test_steps=test_steps,
        test_gamma=None if test_gamma is None else float(test_gamma),
        test_policy=str(test_policy),
        held_out_episodes=held_out_episodes,
        j_mode=j_mode,
        j_form=j_form,
    ), threads, _progress(progress))
    env.close()
    return Comparison(list(out["strategies"]), out["returns"], out["discounted"], out["chosen"], out["mean"], out["se"],
                      out["ess"], out["reward_samples"], out["transitions"], out["basis"], out["theta"],
                      np.asarray(out["best_iteration"], dtype=np.int64), np.asarray(out["best_return"], dtype=np.float64))
