"""Gain sweeps: evaluate many controllers on one plant and rank them.

:func:`sweep` runs serially by default, or on any :class:`concurrent.futures.Executor`
— a thread or process pool, or a Dask ``distributed`` client's
``client.get_executor()``. Nothing here imports Dask.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Iterable, Mapping, Sequence
from concurrent.futures import Executor
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from robots.errors import InvalidArgument

from .base import Controller
from .simulate import SimResult, simulate

Array = NDArray[np.float64]

__all__ = ["SweepEntry", "SweepResult", "expand_grid", "sweep"]

_METRICS = ("rms_error", "max_error", "tool_rms_error", "tool_max_error")


@dataclass(frozen=True)
class SweepEntry:
    """One evaluated gain set.

    Attributes:
        params: the keyword arguments given to ``make_controller``.
        rms_error, max_error: tracking figures of its simulation [rad or m].
        rms_error_joint: (n,) per-joint RMS.
        saturated_fraction: (n,) fraction of time saturated per joint.
        tool_rms_error: tool-position RMS [m] or None.
        score: the ranking value (the chosen metric).
        rank: 0 for the best.
        result: the full :class:`SimResult` when ``keep_results`` was True.
    """

    params: dict[str, Any]
    rms_error: float
    max_error: float
    rms_error_joint: Array
    saturated_fraction: Array
    tool_rms_error: float | None
    score: float
    rank: int
    result: SimResult | None = None


@dataclass(frozen=True)
class SweepResult:
    """The ranked entries of a sweep, best (lowest score) first.

    Attributes:
        entries: the entries sorted by ``score``.
        metric: the metric used for ranking.
    """

    entries: tuple[SweepEntry, ...]
    metric: str

    @property
    def best(self) -> SweepEntry:
        """The entry with the lowest score."""
        return self.entries[0]

    def table(self, limit: int | None = 10) -> str:
        """Return a text table of the ranking."""
        rows = self.entries if limit is None else self.entries[:limit]
        lines = [f"{'rank':>4} {'rms':>11} {'max':>11}  params"]
        for e in rows:
            lines.append(
                f"{e.rank:>4} {e.rms_error:>11.3e} {e.max_error:>11.3e}  {e.params}"
            )
        return "\n".join(lines)


def _values(v: Any, name: Any) -> list[Any]:
    """The values of one grid entry: a non-empty iterable that is not a string."""
    if isinstance(v, (str, bytes, Mapping)) or not isinstance(v, Iterable):
        raise InvalidArgument(
            f"grid[{name!r}] must be a list of values (e.g. {{{name!r}: [{v!r:.20}]}})"
            f", got {type(v).__name__}",
            argument="grid",
        )
    out = list(v)
    if not out:
        raise InvalidArgument(f"grid[{name!r}] must not be empty", argument="grid")
    return out


def expand_grid(
    grid: Mapping[str, Iterable[Any]] | Sequence[Mapping[str, Any]],
) -> list[dict[str, Any]]:
    """Return the list of parameter dicts of a grid.

    Args:
        grid: a mapping ``name -> values`` (Cartesian product, in order), or a
            sequence of parameter dicts used as they are.

    Raises:
        InvalidArgument: an empty grid, a value that is not a list of values
            (``{"kp": 5}``), or entries that are not mappings.
    """
    if isinstance(grid, Mapping):
        names = list(grid)
        if not names:
            raise InvalidArgument(
                "grid must contain at least one gain set", argument="grid"
            )
        values = [_values(grid[k], k) for k in names]
        combos = [dict(zip(names, c, strict=True)) for c in itertools.product(*values)]
    elif isinstance(grid, Sequence) and not isinstance(grid, (str, bytes)):
        if not all(isinstance(p, Mapping) for p in grid):
            raise InvalidArgument(
                "grid must be a mapping name -> values or a sequence of dicts",
                argument="grid",
            )
        combos = [dict(p) for p in grid]
    else:
        raise InvalidArgument(
            "grid must be a mapping name -> values or a sequence of dicts, got "
            f"{type(grid).__name__}",
            argument="grid",
        )
    if not combos:
        raise InvalidArgument(
            "grid must contain at least one gain set", argument="grid"
        )
    return combos


def _evaluate(
    make_controller: Callable[..., Controller],
    params: dict[str, Any],
    plant: Any,
    reference: Any,
    sim_kwargs: dict[str, Any],
    keep: bool,
) -> dict[str, Any]:
    ctrl = make_controller(**params)
    res = simulate(plant, ctrl, reference, **sim_kwargs)
    return {
        "rms_error": res.rms_error,
        "max_error": res.max_error,
        "tool_rms_error": res.tool_rms_error,
        "tool_max_error": res.tool_max_error,
        "rms_error_joint": res.rms_error_joint,
        "saturated_fraction": res.saturated_fraction,
        "result": res if keep else None,
    }


def sweep(
    grid: Mapping[str, Iterable[Any]] | Sequence[Mapping[str, Any]],
    make_controller: Callable[..., Controller],
    plant: Any,
    reference: Any,
    *,
    executor: Executor | None = None,
    metric: str = "rms_error",
    keep_results: bool = False,
    **sim_kwargs: Any,
) -> SweepResult:
    """Simulate one controller per gain set and rank them by tracking error.

    Args:
        grid: ``{"kp": [...], "kd": [...]}`` (Cartesian product) or a sequence of
            parameter dicts; each is passed as ``make_controller(**params)``.
        make_controller: builds a :class:`Controller` from one parameter set. With
            a process-based executor it must be picklable (a module-level
            function or ``functools.partial``).
        plant: the simulated plant (see :func:`simulate`).
        reference: the reference (``duration``, ``sample(t)``).
        executor: None (serial, in order), or any ``concurrent.futures.Executor``
            such as ``ThreadPoolExecutor`` or ``distributed.Client.get_executor()``.
        metric: ranking key: ``"rms_error"``, ``"max_error"``, ``"tool_rms_error"``
            or ``"tool_max_error"``.
        keep_results: keep each full :class:`SimResult` in its entry.
        **sim_kwargs: keyword options of :func:`simulate` (``dt``, ``q0``,
            ``tau_limit``, ...), the same for every gain set.

    Returns:
        The :class:`SweepResult`, best first.

    Raises:
        InvalidArgument: bad grid, metric or executor; errors of
            ``make_controller`` or :func:`simulate` propagate.
    """
    if metric not in _METRICS:
        raise InvalidArgument(
            f"metric must be one of {', '.join(_METRICS)}, got {metric!r}",
            argument="metric",
        )
    if not callable(make_controller):
        raise InvalidArgument(
            "make_controller must be a callable(**params) -> Controller",
            argument="make_controller",
        )
    combos = expand_grid(grid)
    if executor is None:
        outs = [
            _evaluate(make_controller, p, plant, reference, sim_kwargs, keep_results)
            for p in combos
        ]
    else:
        if not hasattr(executor, "submit"):
            raise InvalidArgument(
                "executor must be a concurrent.futures.Executor (with submit), got "
                f"{type(executor).__name__}",
                argument="executor",
            )
        futures = [
            executor.submit(
                _evaluate,
                make_controller,
                p,
                plant,
                reference,
                sim_kwargs,
                keep_results,
            )
            for p in combos
        ]
        outs = [f.result() for f in futures]
    return _ranked(combos, outs, metric)


def _ranked(
    combos: list[dict[str, Any]], outs: list[dict[str, Any]], metric: str
) -> SweepResult:
    """Sort the evaluated gain sets by ``metric`` into a :class:`SweepResult`."""
    for o in outs:
        if o[metric] is None:
            raise InvalidArgument(
                f"metric {metric!r} needs a plant with forward kinematics",
                argument="metric",
            )
    order = sorted(range(len(combos)), key=lambda i: float(outs[i][metric]))
    entries = tuple(
        SweepEntry(
            params=combos[i],
            rms_error=outs[i]["rms_error"],
            max_error=outs[i]["max_error"],
            rms_error_joint=outs[i]["rms_error_joint"],
            saturated_fraction=outs[i]["saturated_fraction"],
            tool_rms_error=outs[i]["tool_rms_error"],
            score=float(outs[i][metric]),
            rank=rank,
            result=outs[i]["result"],
        )
        for rank, i in enumerate(order)
    )
    return SweepResult(entries=entries, metric=metric)
