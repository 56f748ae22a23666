"""The paper's experiments from Python (docs/python.md §7.4): ``fig6``, ``fig4`` and ``fig23`` run
exactly what ``activepi batting fig6``, ``activepi chain fig4`` and ``activepi chain fig23`` run,
configured the way the CLI is, and return the result files as numpy arrays.

Configuration layers, in the CLI's order: the preset (``fig6`` only), the ``config`` file (the
CLI's ``--config FILE.toml``), the keyword arguments (the top-level keys of the run's
``config.toml``, which the flags set: ``trials=3``, ``j_mode="cumulative"``,
``strategies=["k=1", "AL"]``, ``candidates=[...]``, ``scene={"ball": {"distance": 1.05}}``) and,
for ``fig6``, ``set`` (the CLI's ``--set KEY=VALUE``: any numeric dotted key, scene keys may drop
``scene.``).
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from numbers import Integral, Real
from typing import Any, Mapping, Optional, Union

import numpy as np

from . import _activepi

PathLike = Union[str, "os.PathLike[str]"]

def _table(columns: list) -> np.ndarray:
    """A result table as a numpy structured array, from the library's typed columns (one field per
    column, named by the header: ``t["mean"]``): counts as int64, numbers as float64 (a missing
    cell, and a count that may be missing, as float64 with NaN), labels as str ("" if missing)."""
    names = [name for name, _ in columns]
    arrays = [cells if isinstance(cells, np.ndarray) else np.array(cells, dtype=str) for _, cells in columns]
    return np.rec.fromarrays(arrays, names=names).view(np.ndarray)


@dataclass
class Run:
    """A run's results, as the CLI writes them to its output directory (docs/choices.md §4), with
    every table built from the library's typed columns.

    ``curves``: one record per series × x × metric with ``mean, median, std, se, n`` (curves.csv);
    ``trials``: one record per trial, strategy and iteration (trials.csv), both structured arrays
    indexed by column name (``run.trials["performance"]``); ``files``: every CSV file as such an
    array, by name (``policies.csv`` and ``claims.csv`` where written);
    ``config``: the resolved ``config.toml`` text (a valid ``config=`` file for the same run);
    ``summary``: the experiment's part of ``summary.json``; ``text``: the CSV files' exact text.
    """

    curves: np.ndarray
    trials: np.ndarray
    files: dict
    config: str
    summary: dict
    text: dict

    def curve(self, series: str, metric: Optional[str] = None):
        """(x, mean, se) of one series; ``metric`` defaults to the first metric of the file."""
        c = self.curves
        metric = metric if metric is not None else str(c["metric"][0])
        rows = (c["series"] == series) & (c["metric"] == metric)
        if not rows.any():
            raise ValueError(
                f"invalid value for `series`/`metric`: {series!r}/{metric!r} (allowed: series "
                f"{sorted(set(c['series'].tolist()))}, metrics {sorted(set(c['metric'].tolist()))})"
            )
        return c["x"][rows], c["mean"][rows], c["se"][rows]

    def records(self) -> list:
        """``trials.csv`` in long format, one dict per trial row and metric: the row's keys
        (``strategy``, ``trial``, ``iteration``; ``base_policy``, ``trial``, ``k`` for Figures 2
        and 3), then ``metric`` (the column's name) and ``value`` (a float, NaN for an empty cell).
        Every numeric column is a metric; text columns other than the keys are left out."""
        return _long(self.trials)

    def to_frame(self):
        """``records()`` as a ``pandas.DataFrame`` (pandas is needed only here). Any file of the run
        goes into one directly too: ``pandas.DataFrame(run.files["curves.csv"])``."""
        return _frame(self.records())


#: The columns that identify a row of trials.csv, in the order records() gives them.
_KEYS = ("strategy", "base_policy", "trial", "iteration", "k")


def _long(trials: np.ndarray) -> list:
    names = trials.dtype.names
    keys = [k for k in _KEYS if k in names]
    metrics = [n for n in names if n not in keys and n != "point" and trials.dtype[n].kind in "if"]
    out = []
    for row in trials:
        ident = {k: row[k].item() for k in keys}
        for m in metrics:
            out.append({**ident, "metric": m, "value": float(row[m])})
    return out


def _frame(records: list):
    try:
        import pandas
    except ImportError as e:
        raise ImportError("to_frame() needs pandas (pip install pandas, or the package's extra activepi[pandas])") from e
    return pandas.DataFrame.from_records(records)


def _plain(value: Any, where: str) -> Any:
    """`value` as JSON-ready data (numpy scalars and arrays become numbers and lists)."""
    if isinstance(value, np.ndarray):
        return _plain(value.tolist(), where)
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, Mapping):
        return {str(k): _plain(v, f"{where}.{k}") for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v, where) for v in value]
    if value is None:
        raise ValueError(f"invalid value for `{where}`: None (allowed: a value of the run's config.toml; leave it out for the default)")
    return value


def _set_text(sets: Optional[Mapping[str, Any]]) -> list:
    if sets is None:
        return []
    pairs = []
    for key, value in sets.items():
        if isinstance(value, bool) or not isinstance(value, Real):
            raise ValueError(f"invalid value for `set[{key!r}]`: {value!r} (allowed: a number)")
        pairs.append((str(key), repr(int(value)) if isinstance(value, Integral) else repr(float(value))))
    return pairs


def _config_text(config: Optional[PathLike]) -> Optional[str]:
    if config is None:
        return None
    try:
        with open(config, encoding="utf-8") as f:
            return f.read()
    except OSError as e:
        raise ValueError(f"invalid value for `config`: {os.fspath(config)!r} cannot be read ({e})") from e


def _run(experiment: str, preset, config, keys, sets, threads) -> Run:
    keys_json = json.dumps(_plain(keys, "keys"))
    return _result(_activepi.run(experiment, preset, _config_text(config), keys_json, sets, threads))


def _result(returned) -> Run:
    texts, columns, config, summary = returned
    tables = {name: _table(cols) for name, cols in columns}
    return Run(tables["curves.csv"], tables["trials.csv"], tables, config, json.loads(summary), dict(texts))


def load(*dirs: PathLike, threads: Optional[int] = None) -> Run:
    """The run in ``dirs`` (one result directory of ``activepi``, or every shard directory of one
    run) as ``fig6``/``fig4``/``fig23`` return it: rebuilt through the library from the run's
    ``trials.csv`` and ``config.toml`` after checking them against its ``manifest.json``, so its
    tables are typed as the library writes them (docs/python.md §7.4). Figure 6 recomputes its
    reference levels (a few seconds)."""
    if not dirs:
        raise ValueError("invalid value for `dirs`: none given (allowed: one run directory, or all shards of one)")
    return _result(_activepi.load([os.fspath(d) for d in dirs], threads))


def presets() -> dict:
    """The built-in Figure 6 configurations, name → description (``--preset list``)."""
    return dict(_activepi.presets())


def fig6(
    preset: Optional[str] = None,
    config: Optional[PathLike] = None,
    set: Optional[Mapping[str, Any]] = None,
    threads: Optional[int] = None,
    **keys: Any,
) -> Run:
    """Figure 6, ``activepi batting fig6`` (docs/batting-scene.md §3): e.g.
    ``fig6(trials=4, iterations=2, set={"ball.distance": 1.05})``."""
    return _run("batting-fig6", preset, config, keys, _set_text(set), threads)


def fig4(config: Optional[PathLike] = None, threads: Optional[int] = None, **keys: Any) -> Run:
    """Figure 4, ``activepi chain fig4`` (docs/chain-walk.md §2.2)."""
    return _run("chain-fig4", None, config, keys, [], threads)


def fig23(config: Optional[PathLike] = None, threads: Optional[int] = None, **keys: Any) -> Run:
    """Figures 2 and 3, ``activepi chain fig23`` (docs/chain-walk.md §2.1)."""
    return _run("chain-fig23", None, config, keys, [], threads)
