"""PNG plots of trajectories, singularity measures and tracking results.

This is armtrack's only importer of matplotlib, and it imports it lazily (on the
first plot). Figures are drawn on matplotlib's Agg canvas directly
(``matplotlib.figure.Figure`` + ``FigureCanvasAgg``), never through pyplot's
global state, so plotting is headless whatever backend the user has selected
and no window ever opens.

Every function writes one PNG file and returns its path. Axes carry units:
time in s, joint positions in rad (m for prismatic joints), velocities in rad/s
(m/s), accelerations in rad/s² (m/s²), torques in N·m (N).
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from robots.errors import InvalidArgument, MissingDependency
from robots.validation import (
    as_array,
    as_count,
    as_output_path,
    as_scalar,
    trajectory_duration,
    writing,
)

Array = NDArray[np.float64]

_DPI = 100


def _figure(n_rows: int, *, width: float = 9.0, row_height: float = 2.8) -> Any:
    """Return (figure, axes list) on an Agg canvas."""
    try:
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure
    except ImportError as err:  # pragma: no cover - matplotlib is a dependency
        raise MissingDependency(
            "controllers.plots needs matplotlib: pip install 'matplotlib>=3.7'",
            argument="matplotlib",
        ) from err
    fig = Figure(figsize=(width, row_height * n_rows), dpi=_DPI)
    FigureCanvasAgg(fig)
    axes = [fig.add_subplot(n_rows, 1, k + 1) for k in range(n_rows)]
    return fig, axes


def _check_path(path: Any) -> str:
    return as_output_path(path, "path")


def _save(fig: Any, path: str) -> str:
    fig.tight_layout()
    with writing(path, "path"):
        fig.savefig(path, format="png", dpi=_DPI)
    return path


def _colors(n: int) -> list[Any]:
    from matplotlib import colormaps

    cmap = colormaps["tab10" if n <= 10 else "tab20"]
    return [cmap(k % cmap.N) for k in range(n)]


def _units(joint_types: Sequence[str] | None, n: int) -> tuple[str, str, str]:
    if joint_types is None:
        return "rad or m", "rad/s or m/s", "rad/s² or m/s²"
    kinds = set(joint_types)
    if kinds == {"revolute"}:
        return "rad", "rad/s", "rad/s²"
    if kinds == {"prismatic"}:
        return "m", "m/s", "m/s²"
    return "rad or m", "rad/s or m/s", "rad/s² or m/s²"


def _limit_field(limits: Any, name: str) -> Any:
    if limits is None:
        return None
    if isinstance(limits, dict):
        return limits.get(name)
    return getattr(limits, name, None)


def _sym_limit(x: Any, n: int, name: str) -> Array | None:
    if x is None:
        return None
    v = np.asarray(x, dtype=float)
    if v.ndim == 0:
        v = np.full(n, float(v))
    if v.shape != (n,) or np.isnan(v).any():
        raise InvalidArgument(
            f"{name} must be a number or a vector of length {n} (no NaN), "
            f"got shape {v.shape}",
            argument=name,
        )
    return np.abs(v)


def _sample_traj(traj: Any, n_samples: int) -> tuple[Array, Array, Array, Array]:
    duration = trajectory_duration(traj)
    t = np.linspace(0.0, duration, n_samples)
    try:
        out = traj.sample(t)
        q, qd, qdd = (np.asarray(a, dtype=float) for a in out)
        ok = q.ndim == 2 and q.shape[0] == t.size and qd.shape == qdd.shape == q.shape
    except Exception:  # noqa: BLE001 - fall back to scalar sampling
        ok = False
    if not ok:
        rows = [
            tuple(np.asarray(a, dtype=float) for a in traj.sample(float(s))) for s in t
        ]
        try:
            q, qd, qdd = (np.array([r[k] for r in rows]) for k in range(3))
        except ValueError as err:
            raise InvalidArgument(
                "traj.sample(t) must return (q, qd, qdd) of shape (n,) each",
                argument="traj",
            ) from err
    if q.ndim != 2 or qd.shape != q.shape or qdd.shape != q.shape:
        raise InvalidArgument(
            "traj.sample(t) must return (q, qd, qdd) of shape (n,) for scalar t "
            f"and (m, n) for m times, got shapes {q.shape}, {qd.shape}, {qdd.shape}",
            argument="traj",
        )
    if not (np.isfinite(q).all() and np.isfinite(qd).all() and np.isfinite(qdd).all()):
        raise InvalidArgument("traj.sample(t) returned NaN or inf", argument="traj")
    return t, q, qd, qdd


def _traj_limits(
    robot: Any, limits: Any, n: int
) -> tuple[Array | None, Array | None, Array | None]:
    """(qlim (n, 2), |q̇| (n,), |q̈| (n,)) to draw: ``limits`` over the robot's."""
    qlim = None if robot is None else np.asarray(robot.qlim, dtype=float)
    vlim = None if robot is None else _sym_limit(robot.vlim, n, "robot.vlim")
    alim = (
        None if robot is None else _sym_limit(getattr(robot, "alim", None), n, "alim")
    )
    pos = _limit_field(limits, "position")
    if pos is not None:
        qlim = as_array(pos, (n, 2), "limits.position", finite=False)
    vel = _sym_limit(_limit_field(limits, "velocity"), n, "limits.velocity")
    acc = _sym_limit(_limit_field(limits, "acceleration"), n, "limits.acceleration")
    vlim = vel if vel is not None else vlim
    alim = acc if acc is not None else alim
    return qlim, vlim, alim


def plot_trajectory(
    traj: Any,
    path: str | os.PathLike[str],
    limits: Any = None,
    *,
    robot: Any = None,
    n_samples: int = 400,
    title: str | None = None,
) -> str:
    """Plot joint positions, velocities and accelerations against their limits.

    Three stacked panels (q, q̇, q̈ over time), one colour per joint; each
    joint's finite limits are dashed lines of the same colour.

    Args:
        traj: anything with ``duration`` [s] and ``sample(t) -> (q, qd, qdd)``.
        path: PNG file to write; its directory must exist.
        limits: optional limits overriding the robot's: a ``planner.Limits``
            (fields ``velocity``, ``acceleration``) or a dict with keys
            ``"position"`` ((n, 2) [min, max]), ``"velocity"``, ``"acceleration"``
            ((n,) or scalars, symmetric). None entries fall back to the robot's.
        robot: optional robot supplying ``qlim``, ``vlim``, ``alim`` and the joint
            types (for the units).
        n_samples: number of sample times (>= 2).
        title: figure title (default "Joint trajectory").

    Returns:
        The path written.

    Raises:
        InvalidArgument: bad trajectory, limits of the wrong shape, bad path or
            n_samples.
    """
    path = _check_path(path)
    n_samples = as_count(n_samples, "n_samples", minimum=2)
    t, q, qd, qdd = _sample_traj(traj, int(n_samples))
    n = q.shape[1]
    if robot is not None and getattr(robot, "n", n) != n:
        raise InvalidArgument(
            f"robot has {robot.n} joints but the trajectory has {n}", argument="robot"
        )
    qlim, vlim, alim = _traj_limits(robot, limits, n)
    units = _units(getattr(robot, "joint_types", None), n)

    fig, axes = _figure(3)
    colors = _colors(n)
    panels = (
        (q, "position", units[0], None),
        (qd, "velocity", units[1], vlim),
        (qdd, "acceleration", units[2], alim),
    )
    for ax, (data, label, unit, sym) in zip(axes, panels, strict=True):
        for j in range(n):
            ax.plot(t, data[:, j], color=colors[j], label=f"joint {j + 1}")
            if label == "position" and qlim is not None:
                bounds = [b for b in qlim[j] if np.isfinite(b)]
            elif sym is not None and np.isfinite(sym[j]):
                bounds = [-sym[j], sym[j]]
            else:
                bounds = []
            for b in bounds:
                ax.axhline(b, color=colors[j], linestyle="--", linewidth=0.8)
        ax.set_ylabel(f"{label} [{unit}]")
        ax.set_xlabel("time [s]")
        ax.grid(True, alpha=0.3)
    handles, labels = axes[0].get_legend_handles_labels()
    from matplotlib.lines import Line2D

    handles.append(Line2D([], [], color="k", linestyle="--", linewidth=0.8))
    labels.append("limits")
    axes[0].legend(
        handles, labels, loc="upper right", fontsize="small", ncol=min(n + 1, 4)
    )
    axes[0].set_title(title or "Joint trajectory")
    return _save(fig, path)


def plot_sigma(
    s_or_t: Any,
    sigma: Any,
    path: str | os.PathLike[str],
    threshold: float | None = None,
    *,
    xlabel: str = "path parameter s [-]",
    title: str | None = None,
) -> str:
    """Plot σ_min of the Jacobian along a path, with the singularity threshold.

    Points at or below the threshold are marked and the band under it shaded.

    Args:
        s_or_t: (m,) path parameter or time along the path (label via ``xlabel``,
            e.g. ``"time [s]"``).
        sigma: (m,) smallest singular value of J at each point (J mixes m and
            rad, so σ_min is reported in J's units).
        path: PNG file to write; its directory must exist.
        threshold: σ_min below which a configuration counts as near-singular.
        xlabel: label of the x axis (with units).
        title: figure title (default "Distance to singularity").

    Returns:
        The path written.

    Raises:
        InvalidArgument: arrays not finite vectors of the same length >= 2, a
            negative or non-finite threshold, or a bad path.
    """
    path = _check_path(path)
    s = as_array(s_or_t, (None,), "s_or_t")
    sig = as_array(sigma, (None,), "sigma")
    if s.size < 2 or sig.shape != s.shape:
        raise InvalidArgument(
            "s_or_t and sigma must be vectors of the same length m >= 2, got "
            f"lengths {s.size} and {sig.size}",
            argument="sigma",
        )
    thr = (
        None
        if threshold is None
        else as_scalar(threshold, "threshold", nonnegative=True)
    )
    fig, (ax,) = _figure(1, row_height=4.0)
    ax.plot(s, sig, color="tab:blue", label="σ_min(J)")
    if thr is not None:
        ax.axhline(thr, color="tab:red", linestyle="--", label=f"threshold {thr:g}")
        ax.axhspan(0.0, thr, color="tab:red", alpha=0.12)
        low = sig <= thr
        if low.any():
            ax.plot(
                s[low],
                sig[low],
                "o",
                color="tab:red",
                markersize=3,
                label="near singular",
            )
    ax.set_xlabel(xlabel)
    ax.set_ylabel("σ_min of J [J's units: m or rad per rad]")
    ax.set_ylim(bottom=0.0)
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper right")
    ax.set_title(title or "Distance to singularity")
    return _save(fig, path)


def _field(result: Any, name: str) -> Any:
    if isinstance(result, dict):
        return result.get(name)
    return getattr(result, name, None)


def _tracking_arrays(result: Any) -> tuple[Array, dict[str, Array], Array]:
    """Validated ``t`` (m,), ``q``/``q_ref``/``tau`` (m, n) and the error (m, n)."""
    raw_t = _field(result, "t")
    if raw_t is None:
        raise InvalidArgument(
            "result must have fields t (m,), q, q_ref, error, tau (m, n); t is missing",
            argument="result",
        )
    t = as_array(raw_t, (None,), "result.t")
    m = t.size
    if m < 2:
        raise InvalidArgument(
            f"result.t must have at least 2 samples, got {m}", argument="result.t"
        )
    arrays: dict[str, Array] = {}
    for name in ("q", "q_ref", "tau"):
        raw = _field(result, name)
        if raw is None:
            raise InvalidArgument(
                f"result must have fields t, q, q_ref, error, tau; {name} is missing",
                argument="result",
            )
        a = np.asarray(raw, dtype=float)
        if a.ndim == 1:
            a = a[:, None]
        arrays[name] = as_array(a, (m, None), f"result.{name}")
    n = arrays["q"].shape[1]
    for name in ("q_ref", "tau"):
        if arrays[name].shape != (m, n):
            raise InvalidArgument(
                f"result.{name} must be an array of shape ({m}, {n}), got "
                f"{arrays[name].shape}",
                argument=f"result.{name}",
            )
    raw_e = _field(result, "error")
    if raw_e is None:
        err = arrays["q_ref"] - arrays["q"]
    else:
        e = np.asarray(raw_e, dtype=float)
        err = as_array(e[:, None] if e.ndim == 1 else e, (m, n), "result.error")
    return t, arrays, err


def plot_tracking(
    result: Any,
    path: str | os.PathLike[str],
    *,
    title: str | None = None,
    joint_types: Sequence[str] | None = None,
) -> str:
    """Plot a closed-loop simulation: reference vs actual, tracking error, torques.

    Args:
        result: a simulation result (e.g. ``controllers.SimResult``, or a dict)
            with fields ``t`` (m,) [s], ``q`` (m, n), ``q_ref`` (m, n),
            ``error`` (m, n) (``q_ref - q``; computed when absent) and ``tau``
            (m, n) [N·m or N].
        path: PNG file to write; its directory must exist.
        title: figure title (default "Tracking").
        joint_types: optional ``"revolute"``/``"prismatic"`` per joint, for units.

    Returns:
        The path written.

    Raises:
        InvalidArgument: a field is missing, not finite or has the wrong shape;
            bad path.
    """
    path = _check_path(path)
    t, arrays, err = _tracking_arrays(result)
    n = err.shape[1]
    units = _units(joint_types, n)
    torque_unit = {"rad": "N·m", "m": "N"}.get(units[0], "N·m or N")

    fig, axes = _figure(3)
    colors = _colors(n)
    for j in range(n):
        c = colors[j]
        axes[0].plot(t, arrays["q_ref"][:, j], color=c, linestyle="--", linewidth=1.0)
        axes[0].plot(t, arrays["q"][:, j], color=c, label=f"joint {j + 1}")
        axes[1].plot(t, err[:, j], color=c, label=f"joint {j + 1}")
        axes[2].plot(t, arrays["tau"][:, j], color=c, label=f"joint {j + 1}")
    from matplotlib.lines import Line2D

    handles, labels = axes[0].get_legend_handles_labels()
    handles.append(Line2D([], [], color="k", linestyle="--", linewidth=1.0))
    labels.append("reference")
    axes[0].legend(
        handles, labels, loc="upper right", fontsize="small", ncol=min(n + 1, 4)
    )
    axes[0].set_ylabel(f"q, q_ref [{units[0]}]")
    rms = float(np.sqrt(np.mean(err**2)))
    axes[1].set_ylabel(f"error q_ref − q [{units[0]}]")
    axes[1].set_title(f"tracking error (RMS {rms:.3g} {units[0]})", fontsize="medium")
    axes[1].legend(loc="upper right", fontsize="small", ncol=min(n, 4))
    axes[2].set_ylabel(f"torque [{torque_unit}]")
    axes[2].legend(loc="upper right", fontsize="small", ncol=min(n, 4))
    for ax in axes:
        ax.set_xlabel("time [s]")
        ax.grid(True, alpha=0.3)
    axes[0].set_title(title or "Tracking")
    return _save(fig, path)


__all__ = ["plot_sigma", "plot_tracking", "plot_trajectory"]
