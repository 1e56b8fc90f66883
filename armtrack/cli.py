"""The ``armtrack`` command line.

    armtrack demo [--out DIR]
    armtrack info ROBOT [URDF OPTIONS]
    armtrack derive ROBOT [--latex]
    armtrack ik ROBOT --xyz X Y Z [--rpy R P Y] [--deg] [--q0 ...] [URDF OPTIONS]
    armtrack plan ROBOT --waypoints FILE.csv --out TRAJ.npz [--jerk-limited]
                  [URDF OPTIONS]

``ROBOT`` is a catalog name (``armtrack info --list``) or a robot description file
(``.yaml``) or a ``.urdf``. URDF OPTIONS (``.urdf`` robots only): ``--tip FRAME``
(the tip frame), ``--joints NAME [NAME ...]`` (the arm joints; one name with
``--srdf`` is an SRDF group), ``--srdf FILE``. Errors are one line on stderr with
exit code 2; notes (derived limits) are one line each on stderr.
"""

from __future__ import annotations

import argparse
import sys
import warnings
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from robots import ArmtrackError
from robots.description import resolve_robot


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


def cmd_derive(args: argparse.Namespace) -> int:
    """Print the Euler–Lagrange equations of motion of a DH robot."""
    from robots import symbolic

    robot = resolve_robot(args.robot)
    if robot.links is None:
        raise ArmtrackError(
            "derive needs a DH robot (catalog name or .yaml file)", argument="robot"
        )
    if robot.n > 3 and not args.force:
        raise ArmtrackError(
            f"derive: {robot.name} has {robot.n} joints; symbolic simplification of "
            "more than 3 joints takes minutes — pass --force to do it anyway",
            argument="robot",
        )
    result = symbolic.derive(robot)
    if args.latex:
        print(result.latex())
    else:
        print(result)
    return 0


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
    """Plan a time-optimal trajectory through CSV waypoints and save it."""
    from planner import through

    robot = _load(args)
    path = Path(args.waypoints)
    if not path.is_file():
        raise ArmtrackError(f"--waypoints: no such file {path}", argument="waypoints")
    try:
        wp = np.loadtxt(path, delimiter=",", ndmin=2, comments="#")
    except ValueError as err:
        raise ArmtrackError(
            f"--waypoints: {path} must be a CSV of numbers, one waypoint per row "
            f"with {robot.n} columns ({err})",
            argument="waypoints",
        ) from err
    kwargs = {"jerk_limited": True} if args.jerk_limited else {}
    traj = through(robot, wp, **kwargs)
    traj.save(args.out)
    print(
        f"planned {wp.shape[0]} waypoints on {robot.name}: duration "
        f"{traj.duration:.4f} s -> {args.out}"
    )
    return 0


def cmd_demo(args: argparse.Namespace) -> int:
    """Run the pick-and-place demo on the catalog UR5."""
    from .demo import run_demo

    return run_demo(out_dir=args.out, quiet=args.quiet)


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

    p = sub.add_parser("plan", help="time-optimal trajectory through CSV waypoints")
    p.add_argument("robot", help="catalog name, .yaml description or .urdf file")
    p.add_argument(
        "--waypoints", required=True, help="CSV file, one joint vector per row"
    )
    p.add_argument("--out", required=True, help="output .npz trajectory")
    p.add_argument("--jerk-limited", action="store_true", help="ruckig segments")
    _urdf_options(p)
    p.set_defaults(func=cmd_plan)
    return ap


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``armtrack`` console script."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args))
    except ArmtrackError as err:
        print(f"armtrack: error: {err}".splitlines()[0], file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("armtrack: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    raise SystemExit(main())
