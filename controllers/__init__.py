"""armtrack ``controllers``: tracking control, closed-loop simulation, gain design.

Public API: :class:`PD`, :class:`PDGravity`, :class:`ComputedTorque`,
:func:`simulate`, :class:`SimResult`, :func:`sweep`, :func:`plot`, and the
modules :mod:`tuning` (python-control gain design; imports ``control`` on first
use) and :mod:`testing` (``assert_tracking`` for CI). Of armtrack's packages this
one imports only ``robots``; references come through the :class:`Reference`
protocol (``duration`` and ``sample(t)``).
"""

from __future__ import annotations

import importlib
from typing import Any

from .base import Controller, Reference
from .computed_torque import ComputedTorque
from .pd import PD, PDGravity
from .references import Quintic
from .simulate import SimOptions, SimResult, SimulationDiverged, simulate
from .sweep import SweepEntry, SweepResult, sweep

__all__ = [
    "ComputedTorque",
    "Controller",
    "PD",
    "PDGravity",
    "Quintic",
    "Reference",
    "SimOptions",
    "SimResult",
    "SimulationDiverged",
    "SweepEntry",
    "SweepResult",
    "plot",
    "plot_sigma",
    "plot_trajectory",
    "simulate",
    "sweep",
    "testing",
    "tuning",
]


def plot(result: SimResult, path: Any) -> Any:
    """Write a PNG of the tracking error and torques of ``result`` to ``path``.

    matplotlib (Agg) is imported only here, on first use.
    """
    from .plots import plot_tracking

    return plot_tracking(result, path)


def plot_trajectory(traj: Any, path: Any, limits: Any = None, **kwargs: Any) -> Any:
    """Write a PNG of q, q̇, q̈ of ``traj`` against the limits (matplotlib Agg).

    See :func:`controllers.plots.plot_trajectory`.
    """
    from .plots import plot_trajectory as _plot

    return _plot(traj, path, limits, **kwargs)


def plot_sigma(
    s_or_t: Any, sigma: Any, path: Any, threshold: Any = None, **kw: Any
) -> Any:
    """Write a PNG of σ_min along a path with the threshold (matplotlib Agg).

    See :func:`controllers.plots.plot_sigma`.
    """
    from .plots import plot_sigma as _plot

    return _plot(s_or_t, sigma, path, threshold, **kw)


def __getattr__(name: str) -> Any:
    # tuning pulls in python-control: import it (and testing) on first access.
    if name in ("tuning", "testing", "metrics"):
        return importlib.import_module(f".{name}", __name__)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
