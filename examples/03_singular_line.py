"""A Cartesian line through the wrist singularity: σ_min, and raise / slow / damp.

The elbow arm's tool moves on a straight line that passes the wrist singularity
(θ5 = 0: joint axes 4 and 6 align) within σ_min ≈ 1e-3 halfway. ``lin`` watches
σ_min at every sample; the caller chooses what happens near the singularity:

* ``raise`` (default) — ``SingularPath`` with the path parameter, pose, σ_min, kind;
* ``slow``  — the tool stays on the line, the timing slows the joints down;
* ``damp``  — damped least squares: a bounded tool deviation, reported.

    python examples/03_singular_line.py [--no-viz]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from controllers import plot_sigma
from planner import SingularPath, lin
from robots import models


def off_line(robot, traj, p0, p1) -> float:
    """Largest distance of the tool from the segment p0-p1 on dense samples [m]."""
    t = np.linspace(0.0, traj.duration, 2000)
    q, _, _ = traj.sample(t)
    d = (p1 - p0) / np.linalg.norm(p1 - p0)
    rel = np.array([robot.fk(x)[:3, 3] for x in q]) - p0
    return float(np.linalg.norm(rel - np.outer(rel @ d, d), axis=1).max())


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--no-viz", action="store_true", help="write no PNG")
    ap.add_argument("--out", default="out", help="output directory")
    args = ap.parse_args()
    robot = models.elbow_6dof()
    # θ4 = 0.3, θ6 = -1.5: on the branch continuous with this start θ4 and θ6
    # swing by -π and +π where the line passes the singularity, ending at
    # 0.3 - π and -1.5 + π, inside the ±π limits (see the note printed below)
    qa = np.array([0.0, 0.6, -1.2, 0.3, 0.3, -1.5])
    qb = qa.copy()
    qb[4] = -0.3  # θ5 goes from +0.3 to -0.3: singular halfway
    Ta, Tb = robot.fk(qa), robot.fk(qb)
    s = np.linspace(0.0, 1.0, 201)
    # σ_min along the straight joint interpolation, for orientation
    sig = [robot.singularity(qa + si * (qb - qa)).sigma_min for si in s]
    print(
        f"sigma_min along the joint-space line: min {min(sig):.2e} at s = "
        f"{s[int(np.argmin(sig))]:.3f}"
    )

    try:
        lin(robot, qa, Tb)
    except SingularPath as err:
        print(
            f"raise: SingularPath at s = {err.s:.3f}, sigma_min = {err.sigma_min:.2e}, "
            f"kind = {err.kind}"
        )
    for mode in ("slow", "damp"):
        try:
            traj = lin(robot, qa, Tb, on_singularity=mode)
        except SingularPath as err:
            print(f"{mode}: could not follow the line: {err}")
            continue
        print(
            f"{mode}: duration {traj.duration:.3f} s, min sigma "
            f"{traj.metadata['min_sigma']:.2e}, tool deviation reported "
            f"{traj.metadata['deviation']:.2e} m, measured off-line "
            f"{off_line(robot, traj, Ta[:3, 3], Tb[:3, 3]):.2e} m"
        )
        if not args.no_viz:
            out = Path(args.out)
            out.mkdir(parents=True, exist_ok=True)
            png = plot_sigma(
                traj.sigma.t,
                traj.sigma.sigma_min,
                out / f"sigma_{mode}.png",
                threshold=0.01,
                xlabel="time [s]",
                title=f"σ_min along lin(on_singularity={mode!r})",
            )
            print(f"  wrote {png}")
    # the swing direction depends on the start: from θ4 = 1.5 (and from the
    # original θ4 = 0.2, θ6 = 0.1) the continuous branch leaves the ±π limits,
    # and "slow" says so instead of flipping branches
    for t4, t6 in ((1.5, -1.5), (0.2, 0.1)):
        qc = qa.copy()
        qc[3], qc[5] = t4, t6
        qd = qc.copy()
        qd[4] = -0.3
        try:
            lin(robot, qc, robot.fk(qd), on_singularity="slow")
            print(f"note: from theta4 = {t4}, theta6 = {t6} slow succeeds too")
        except SingularPath as err:
            reason = str(err).split("cannot follow it: ")[-1].split(", tool")[0]
            print(f"note: from theta4 = {t4}, theta6 = {t6} slow raises: {reason}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
