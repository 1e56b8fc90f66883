"""The ``armtrack`` command line.

    armtrack demo [--out DIR]
    armtrack info ROBOT [URDF OPTIONS]
    armtrack derive ROBOT [--latex]
    armtrack ik ROBOT --xyz X Y Z [--rpy R P Y] [--deg] [--q0 ...] [URDF OPTIONS]
    armtrack plan ROBOT --waypoints FILE.csv --out TRAJ.{npz,csv,json} [--jerk-limited]
                  [URDF OPTIONS]
    armtrack plan ROBOT --scene SCENE.yaml --goal V [V ...] [--pose] [--deg]
                  [--q0 ...] [--seed N] [--time-budget S] [--planner NAME]
                  --out TRAJ.{npz,csv,json} [URDF OPTIONS]
    armtrack --version

``ROBOT`` is a catalog name (``robots.models.CATALOG``) or a robot description file
(``.yaml``) or a ``.urdf``. URDF OPTIONS (``.urdf`` robots only): ``--tip FRAME``
(the tip frame; ``NAME@TYPE`` when frames share the name), ``--joints NAME
[NAME ...]`` (the arm joints; one name with ``--srdf`` is an SRDF group),
``--srdf FILE``. Notes (derived limits) are one line each on stderr. Errors are
one line on stderr with exit code 2 (bad input, a file that cannot be read or
written); an unexpected failure is one line with exit code 3. The command never
prints a traceback.

``plan --out`` writes by extension: ``.npz`` the trajectory itself
(:meth:`planner.Trajectory.save`, exact, reloadable), ``.csv`` and ``.json`` its
samples at ``--rate`` Hz (columns ``t, q1..qn, qd1..qdn, qdd1..qddn``; SI units,
radians); any other extension is refused. The waypoints CSV may start with a
header row (a first line that is not numbers), ``#`` starts a comment.

``plan --scene`` plans around the obstacles of a scene file
(:meth:`robots.Scene.from_file`, YAML) with :func:`planner.plan` (OMPL search,
certified collision check, σ_min clearance) from ``--q0`` (default the robot's
``default_q``) to ``--goal``: n joint values (a configuration), or with
``--pose`` a tool pose ``x y z [roll pitch yaw]`` [m, rad; ``--deg``: degrees]
(then IK chooses the configuration). It prints the duration, the smallest
clearance (scene distance) and σ_min along the motion.
"""

from __future__ import annotations

import argparse
import os
import sys
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

import robots
from robots import ArmtrackError
from robots.description import resolve_robot

from .plan_io import read_waypoints, write_samples

#: Longest error message printed (a hostile argument must not flood the terminal).
MAX_MESSAGE = 400

#: Sample rates accepted by ``plan --rate`` [Hz].
RATE_RANGE = (1.0, 100_000.0)


def _fmt_row(values: Sequence[object], widths: Sequence[int]) -> str:
    return "  ".join(f"{str(v):>{w}}" for v, w in zip(values, widths, strict=True))


def _load(args: argparse.Namespace) -> object:
    """Resolve ``args.robot``, passing the URDF options to ``from_urdf``."""
    tip = getattr(args, "tip", None)
    joints = getattr(args, "joints", None)
    srdf = getattr(args, "srdf", None)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        if tip is None and joints is None and srdf is None:
            robot = resolve_robot(args.robot)
        elif not str(args.robot).lower().endswith(".urdf"):
            raise ArmtrackError(
                "--tip, --joints and --srdf apply to .urdf robots only, got "
                f"{str(args.robot)[:200]!r}",
                argument="robot",
            )
        else:
            from robots import from_urdf

            if tip is not None and "@" in tip:
                tip = tuple(tip.rsplit("@", 1))  # NAME@TYPE: (name, frame type)
            if joints is not None and len(joints) == 1 and srdf is not None:
                joints = joints[0]  # an SRDF group name
            robot = from_urdf(args.robot, tip_frame=tip, joints=joints, srdf=srdf)
    for w in caught:
        print(f"armtrack: note: {w.message}".splitlines()[0], file=sys.stderr)
    return robot


def _print_urdf_info(robot: object) -> None:
    tool = getattr(robot, "tool", None)
    offset = "" if tool is None or np.allclose(tool, np.eye(4)) else " + tool offset"
    print(f"tip frame {getattr(robot, 'tip_frame', '-')}{offset}")
    locked = getattr(robot, "locked_joints", {}) or {}
    text = ", ".join(f"{k}={v:.6g}" for k, v in locked.items()) or "none"
    print(f"locked joints ({len(locked)}): {text}")
    for key, value in (getattr(robot, "limits_source", {}) or {}).items():
        print(f"limits source {key}: {value}")


def cmd_info(args: argparse.Namespace) -> int:
    """Print the DH table, limits, masses and reach of a robot."""
    robot = _load(args)
    if not hasattr(robot, "fk"):
        return _info_dynamics_only(robot)
    print(f"robot {robot.name}: {robot.n} joints, convention {robot.convention}")
    kinds = "".join("R" if t == "revolute" else "P" for t in robot.joint_types)
    print(f"joints {kinds}; gravity {robot.gravity_vector.tolist()} m/s^2")
    widths = (3, 4, 9, 9, 9, 9, 19, 8, 8, 8, 8)
    print(
        _fmt_row(
            (
                "i",
                "type",
                "a[m]",
                "alpha",
                "d[m]",
                "theta",
                "qlim",
                "vlim",
                "alim",
                "tau_lim",
                "mass",
            ),
            widths,
        )
    )
    lim = robot.qlim
    masses = [robot.model.inertias[j].mass for j in range(1, robot.model.njoints)]
    for i in range(robot.n):
        if robot.links is not None:
            L = robot.links[i]
            geo = (f"{L.a:.4f}", f"{L.alpha:.4f}", f"{L.d:.4f}", f"{L.theta:.4f}")
        else:
            geo = ("-", "-", "-", "-")
        ql = f"[{lim[i, 0]:.3f}, {lim[i, 1]:.3f}]"
        print(
            _fmt_row(
                (
                    i + 1,
                    robot.joint_types[i][:4],
                    *geo,
                    ql,
                    f"{robot.vlim[i]:.3g}",
                    f"{robot.alim[i]:.3g}",
                    f"{robot.tau_lim[i]:.3g}",
                    f"{masses[i]:.3g}",
                ),
                widths,
            )
        )
    print(f"total mass {sum(masses):.3f} kg")
    _print_urdf_info(robot)
    rng = np.random.default_rng(0)
    pts = np.array([robot.fk(robot.random_q(rng))[:3, 3] for _ in range(2000)])
    base = robot.base[:3, 3]
    print(
        f"reach (max tool distance from the base over 2000 samples): "
        f"{np.linalg.norm(pts - base, axis=1).max():.4f} m"
    )
    return 0


def _info_dynamics_only(model: Any) -> int:
    """Summary of a model with dynamics but no kinematics (a Lagrangian model)."""
    n = int(model.n)
    name = getattr(model, "name", "") or type(model).__name__
    print(f"model {name}: {n} coordinates, dynamics only (no forward kinematics)")
    q0 = np.zeros(n)
    D = model.mass_matrix(q0)
    g = model.gravity(q0)
    print("D(0) [kg m^2] =")
    for row in D:
        print("  " + "  ".join(f"{v:10.4g}" for v in row))
    print("g(0) [N m] = " + "  ".join(f"{v:.4g}" for v in g))
    print("equations: armtrack derive " + name)
    return 0


def cmd_derive(args: argparse.Namespace) -> int:
    """Print the Euler–Lagrange equations of motion of a DH robot."""
    from robots import symbolic

    robot = resolve_robot(args.robot)
    equations = getattr(robot, "equations", None)
    if equations is not None:  # a Lagrangian model (remote_2link, five_bar, ...)
        print(equations.latex() if args.latex else _equations_text(equations))
        return 0
    if getattr(robot, "links", None) is None:
        raise ArmtrackError(
            "derive needs a DH robot or a Lagrangian model (catalog name or .yaml "
            "file); a URDF robot has no DH table",
            argument="robot",
        )
    if robot.n > 3 and not args.force:
        raise ArmtrackError(
            f"derive: {robot.name} has {robot.n} joints; symbolic simplification of "
            "more than 3 joints takes minutes — pass --force to do it anyway",
            argument="robot",
        )
    result = symbolic.derive(robot)
    print(result.latex() if args.latex else _equations_text(result))
    return 0


def _equations_text(eom: Any) -> str:
    """Plain-text D, the nonzero Christoffel symbols and g of equations of motion."""
    import sympy as sp

    n = int(eom.n)
    lines = [f"D(q) q'' + C(q, q') q' + g(q) = tau, {n} coordinates"]
    lines += [
        f"  D[{i + 1},{j + 1}] = {sp.sstr(eom.D[i, j])}"
        for i in range(n)
        for j in range(i, n)
    ]
    for i in range(n):
        for j in range(i, n):
            for k in range(n):
                c = eom.christoffel[i, j, k]
                if c != 0:
                    lines.append(f"  c_{i + 1}{j + 1}{k + 1} = {sp.sstr(c)}")
    lines += [f"  g[{i + 1}] = {sp.sstr(eom.g[i])}" for i in range(n)]
    return "\n".join(lines)


def cmd_ik(args: argparse.Namespace) -> int:
    """Solve IK for a target pose given as xyz and roll-pitch-yaw."""
    import pinocchio as pin

    from planner import ik

    robot = _load(args)
    rpy = np.array(args.rpy, dtype=float)
    if args.deg:
        rpy = np.deg2rad(rpy)
    T = np.eye(4)
    T[:3, :3] = pin.rpy.rpyToMatrix(*rpy)
    T[:3, 3] = args.xyz
    q0 = None if args.q0 is None else np.array(args.q0, dtype=float)
    res = ik(robot, T, q0, seed=args.seed)
    print(f"success      {res.success}")
    print(f"q [rad|m]    {np.array2string(res.q, precision=6)}")
    print(f"pos_error    {res.pos_error:.3e} m")
    print(f"rot_error    {res.rot_error:.3e} rad")
    print(f"iterations   {res.iterations}")
    print(f"sigma_min    {res.sigma_min:.4g}")
    print(f"message      {res.message}")
    return 0 if res.success else 1


def cmd_plan(args: argparse.Namespace) -> int:
    """Plan a time-optimal trajectory (CSV waypoints, or a goal in a scene)."""
    from planner import through
    from robots.validation import as_output_path

    out = as_output_path(args.out, "--out")
    ext = os.path.splitext(out)[1].lower()
    if ext not in (".npz", ".csv", ".json"):
        raise ArmtrackError(
            f"--out must end in .npz (the trajectory), .csv or .json (its samples), "
            f"got {out!r}",
            argument="out",
        )
    if not RATE_RANGE[0] <= args.rate <= RATE_RANGE[1]:
        raise ArmtrackError(
            f"--rate must be within [{RATE_RANGE[0]:g}, {RATE_RANGE[1]:g}] Hz, "
            f"got {args.rate:g}",
            argument="rate",
        )
    if args.scene is None and (args.goal is not None or args.waypoints is None):
        raise ArmtrackError(
            "plan: give --waypoints FILE, or --scene FILE with --goal ...",
            argument="goal" if args.goal is not None else "waypoints",
        )
    robot = _load(args)
    if args.scene is not None:
        from .scene_plan import plan_in_scene

        traj, summary = plan_in_scene(args, robot)
    else:
        wp = read_waypoints(Path(args.waypoints), robot.n)
        kwargs = {"jerk_limited": True} if args.jerk_limited else {}
        traj = through(robot, wp, **kwargs)
        summary = (
            f"planned {wp.shape[0]} waypoints on {robot.name}: duration "
            f"{traj.duration:.4f} s"
        )
    if ext == ".npz":
        traj.save(out)
    else:
        write_samples(traj, out, args.rate)
    print(f"{summary} -> {out}")
    return 0


def cmd_demo(args: argparse.Namespace) -> int:
    """Run the pick-and-place demo on the catalog UR5."""
    from .demo import run_demo

    out = args.out
    if not out or not out.strip():
        raise ArmtrackError("--out must name a directory, got ''", argument="out")
    if os.path.exists(out) and not os.path.isdir(out):
        raise ArmtrackError(
            f"--out must be a directory, {out!r} is an existing file", argument="out"
        )
    try:
        os.makedirs(out, exist_ok=True)
    except OSError as err:
        raise ArmtrackError(
            f"--out: cannot create the directory {out!r} ({err.strerror})",
            argument="out",
        ) from err
    return run_demo(out_dir=out, quiet=args.quiet)


def _urdf_options(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("URDF options (.urdf robots)")
    g.add_argument(
        "--tip", metavar="FRAME", help="tip frame; NAME@BODY if the name is shared"
    )
    g.add_argument(
        "--joints",
        nargs="+",
        metavar="NAME",
        help="arm joints to keep (others locked); one name with --srdf: a group",
    )
    g.add_argument("--srdf", metavar="FILE", help="SRDF: groups, states, pairs")


def build_parser() -> argparse.ArgumentParser:
    """Return the argument parser of the ``armtrack`` command."""
    ap = argparse.ArgumentParser(
        prog="armtrack",
        description="Manipulator motion: kinematics, dynamics, IK, trajectories,"
        " control.",
    )
    ap.add_argument(
        "--version", action="version", version=f"armtrack {robots.__version__}"
    )
    sub = ap.add_subparsers(dest="command", required=True, metavar="COMMAND")

    p = sub.add_parser("demo", help="pick-and-place on the UR5: plan, track, report")
    p.add_argument("--out", default="out", help="output directory (default: out)")
    p.add_argument("--quiet", action="store_true", help="no progress lines")
    p.set_defaults(func=cmd_demo)

    p = sub.add_parser("info", help="DH table, limits, mass and reach of a robot")
    p.add_argument("robot", help="catalog name, .yaml description or .urdf file")
    _urdf_options(p)
    p.set_defaults(func=cmd_info)

    p = sub.add_parser("derive", help="symbolic equations of motion of a DH robot")
    p.add_argument("robot", help="catalog name or .yaml description")
    p.add_argument("--latex", action="store_true", help="print LaTeX")
    p.add_argument("--force", action="store_true", help="allow more than 3 joints")
    p.set_defaults(func=cmd_derive)

    _add_ik(sub)
    _add_plan(sub)
    return ap


def _add_ik(sub: Any) -> None:
    p = sub.add_parser("ik", help="inverse kinematics of a pose (xyz + roll-pitch-yaw)")
    p.add_argument("robot", help="catalog name, .yaml description or .urdf file")
    p.add_argument(
        "--xyz",
        nargs=3,
        type=float,
        required=True,
        metavar=("X", "Y", "Z"),
        help="tool position in the base frame [m]",
    )
    p.add_argument(
        "--rpy",
        nargs=3,
        type=float,
        default=[0.0, 0.0, 0.0],
        metavar=("R", "P", "Y"),
        help="roll, pitch, yaw [rad] (fixed axes x-y-z)",
    )
    p.add_argument("--deg", action="store_true", help="--rpy in degrees")
    p.add_argument("--q0", nargs="+", type=float, help="initial guess")
    p.add_argument("--seed", type=int, default=0, help="seed of the random restarts")
    _urdf_options(p)
    p.set_defaults(func=cmd_ik)


def _add_plan(sub: Any) -> None:
    p = sub.add_parser(
        "plan", help="time-optimal trajectory: CSV waypoints, or a goal in a scene"
    )
    p.add_argument("robot", help="catalog name, .yaml description or .urdf file")
    p.add_argument("--waypoints", help="CSV file, one joint vector per row")
    p.add_argument("--scene", metavar="FILE", help="scene YAML: plan around it")
    p.add_argument(
        "--goal",
        nargs="+",
        type=float,
        metavar="V",
        help="with --scene: n joint values, or with --pose x y z [roll pitch yaw]",
    )
    p.add_argument("--pose", action="store_true", help="--goal is a tool pose")
    p.add_argument("--deg", action="store_true", help="--goal angles in degrees")
    p.add_argument("--q0", nargs="+", type=float, help="start (default: default_q)")
    p.add_argument("--seed", type=int, default=0, help="seed of the search")
    p.add_argument("--time-budget", type=float, default=5.0, help="search budget [s]")
    p.add_argument("--planner", default="RRTConnect", help="OMPL planner name")
    p.add_argument(
        "--out",
        required=True,
        help="output: .npz trajectory, or .csv/.json samples at --rate",
    )
    p.add_argument(
        "--rate", type=float, default=1000.0, help="sample rate of .csv/.json [Hz]"
    )
    p.add_argument("--jerk-limited", action="store_true", help="ruckig segments")
    _urdf_options(p)
    p.set_defaults(func=cmd_plan)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``armtrack`` console script."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args))
    except ArmtrackError as err:
        _say(f"armtrack: error: {err}")
        return 2
    except BrokenPipeError:  # stdout closed early (e.g. piped into head)
        sys.stderr.close()
        return 0
    except OSError as err:
        _say(f"armtrack: error: {err.strerror or err}: {err.filename or ''}")
        return 2
    except KeyboardInterrupt:
        print("armtrack: interrupted", file=sys.stderr)
        return 130
    except Exception as err:  # noqa: BLE001 - the CLI never prints a traceback
        _say(f"armtrack: internal error ({type(err).__name__}): {err}")
        return 3


def _say(message: str) -> None:
    """Print the first line of ``message`` on stderr, at most MAX_MESSAGE chars."""
    line = (message.splitlines() or [""])[0]
    if len(line) > MAX_MESSAGE:
        line = line[: MAX_MESSAGE - 3] + "..."
    print(line, file=sys.stderr)


if __name__ == "__main__":
    raise SystemExit(main())
