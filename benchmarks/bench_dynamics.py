"""Per-call cost of Robot's dynamics next to the raw pinocchio calls (same run).

Floor (issue 2): each of our calls <= 1.5x the raw pinocchio call on the same
model — validation at the boundary must be cheap.

    python benchmarks/bench_dynamics.py
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _timing import interleaved_us  # noqa: E402

from robots import models  # noqa: E402

FLOOR = 1.5


def rows_for(robot, number: int, repeat: int) -> list[tuple[str, float, float]]:
    rng = np.random.default_rng(0)
    q = robot.random_q(rng)
    qd, qdd = rng.normal(size=robot.n), rng.normal(size=robot.n)
    tau = robot.inverse_dynamics(q, qd, qdd)
    m, d = robot.model, robot.model.createData()
    eye = np.eye(robot.n)

    def raw_christoffel():
        out = np.empty((robot.n, robot.n, robot.n))
        for i in range(robot.n):
            out[i] = pin.computeCoriolisMatrix(m, d, q, eye[i]).T
        return out

    pairs = {
        "mass_matrix": (lambda: robot.mass_matrix(q), lambda: pin.crba(m, d, q)),
        "coriolis": (
            lambda: robot.coriolis(q, qd),
            lambda: pin.computeCoriolisMatrix(m, d, q, qd),
        ),
        "gravity": (
            lambda: robot.gravity(q),
            lambda: pin.computeGeneralizedGravity(m, d, q),
        ),
        "christoffel": (lambda: robot.christoffel(q), raw_christoffel),
        "inverse_dynamics": (
            lambda: robot.inverse_dynamics(q, qd, qdd),
            lambda: pin.rnea(m, d, q, qd, qdd),
        ),
        "forward_dynamics": (
            lambda: robot.forward_dynamics(q, qd, tau),
            lambda: pin.aba(m, d, q, qd, tau),
        ),
    }
    out = []
    for name, (ours, raw) in pairs.items():
        k = max(1, number // (robot.n if name == "christoffel" else 1))
        t = interleaved_us({"ours": ours, "raw": raw}, number=k, repeat=repeat)
        out.append((name, t["ours"], t["raw"]))
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--number", type=int, default=3000)
    ap.add_argument("--repeat", type=int, default=15)
    args = ap.parse_args()
    worst = 0.0
    print(
        f"{'robot':8s} {'call':18s} {'ours µs':>9s} {'pinocchio µs':>13s} {'ratio':>7s}"
    )
    for robot in (models.ur5(), models.panda()):
        for name, ours, raw in rows_for(robot, args.number, args.repeat):
            ratio = ours / raw
            worst = max(worst, ratio)
            print(f"{robot.name:8s} {name:18s} {ours:9.2f} {raw:13.2f} {ratio:7.2f}")
    verdict = "OK" if worst <= FLOOR else "ABOVE FLOOR"
    print(f"worst ratio {worst:.2f} (floor {FLOOR}): {verdict}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
