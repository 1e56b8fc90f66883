"""The source material's arms: DH tables, A_i, T_0^n, and the elbow arm's singularities.

Shows the Cartesian PPP arm and Spong's elbow manipulator with spherical wrist
(their DH tables, the link transforms A_i numerically and symbolically, T_0^n),
then finds the elbow arm's three singularities from det J. With the wrist centre as
reference point, J is block triangular, so det J = det J11 · det J22 (arm × wrist):
the example derives both factors with sympy, checks the product against the numeric
6x6 determinant, and lets ``Robot.singularity`` name each kind.

    python examples/01_source_arms.py
"""

from __future__ import annotations

import argparse

import numpy as np
import sympy as sp

from robots import models


def sym_dh(a, alpha, d, theta):
    """Standard DH transform Rot_z(θ) Trans_z(d) Trans_x(a) Rot_x(α) in sympy."""
    ct, st, ca, sa = sp.cos(theta), sp.sin(theta), sp.cos(alpha), sp.sin(alpha)
    return sp.Matrix(
        [
            [ct, -st * ca, st * sa, a * ct],
            [st, ct * ca, -ct * sa, a * st],
            [0, sa, ca, d],
            [0, 0, 0, 1],
        ]
    )


def print_table(robot) -> None:
    print(f"  {'i':>2} {'type':>9} {'a':>8} {'alpha':>8} {'d':>8} {'theta':>8}")
    for i, L in enumerate(robot.links, 1):
        print(
            f"  {i:>2} {L.joint:>9} {L.a:8.3f} {np.degrees(L.alpha):7.1f}° "
            f"{L.d:8.3f} {np.degrees(L.theta):7.1f}°"
        )


def ppp() -> None:
    print("== Cartesian PPP arm")
    robot = models.cartesian_ppp()
    print_table(robot)
    d1, d2, d3 = sp.symbols("d1 d2 d3", real=True)
    A = [
        sym_dh(0, -sp.pi / 2, d1, 0),
        sym_dh(0, sp.pi / 2, d2, sp.pi / 2),
        sym_dh(0, 0, d3, -sp.pi / 2),
    ]
    for i, Ai in enumerate(A, 1):
        print(f"  A_{i} = {sp.simplify(Ai).tolist()}")
    T = sp.simplify(A[0] * A[1] * A[2])
    print(f"  T_0^3 = {T.tolist()}")
    q = np.array([0.2, 0.5, 0.7])
    T_num = np.array(T.subs({d1: q[0], d2: q[1], d3: q[2]}), dtype=float)
    err = np.abs(T_num - robot.fk(q)).max()
    print(f"  numeric check at q={q}: |T_sym - robot.fk| = {err:.1e}")


def elbow() -> None:
    print("== Elbow manipulator with spherical wrist (Spong)")
    robot = models.elbow_6dof()
    print_table(robot)
    a2, a3, d6 = robot.links[1].a, robot.links[2].a, robot.links[5].d
    th = sp.symbols("theta1:7", real=True)
    A2, A3 = sp.symbols("a2 a3", positive=True)
    rows = [
        (0, sp.pi / 2, 0),
        (A2, 0, 0),
        (A3, 0, 0),
        (0, -sp.pi / 2, 0),
        (0, sp.pi / 2, 0),
        (0, 0, sp.Symbol("d6", positive=True)),
    ]
    A = [sym_dh(a, al, d, t) for (a, al, d), t in zip(rows, th, strict=True)]
    for i, Ai in enumerate(A, 1):
        print(f"  A_{i} = {Ai.tolist()}")
    T03 = sp.simplify(A[0] * A[1] * A[2])
    print(f"  T_0^3 = {T03.tolist()}")
    q = np.array([0.3, -0.7, 1.1, 0.4, 0.9, -0.2])
    subs = {
        **dict(zip(th, q, strict=True)),
        A2: a2,
        A3: a3,
        sp.Symbol("d6", positive=True): d6,
    }
    T = sp.eye(4)
    for Ai in A:
        T = T * Ai
    print(
        f"  T_0^6 numeric check: |T_sym - robot.fk| = "
        f"{np.abs(np.array(T.subs(subs), dtype=float) - robot.fk(q)).max():.1e}"
    )

    # det J11: position Jacobian of the wrist centre o_3 w.r.t. theta1..theta3
    o3 = T03[:3, 3]
    J11 = o3.jacobian(sp.Matrix(th[:3]))
    det11 = sp.factor(sp.simplify(J11.det()))
    # det J22: the wrist's angular columns z_3, z_4, z_5
    T04 = T03 * A[3]
    T05 = T04 * A[4]
    J22 = sp.Matrix.hstack(T03[:3, 2], T04[:3, 2], T05[:3, 2])
    det22 = sp.factor(sp.trigsimp(J22.det()))
    print(f"  det J11 (arm)   = {det11}")
    print(f"  det J22 (wrist) = {det22}")
    rng = np.random.default_rng(0)
    worst = 0.0
    for _ in range(5):
        qr = rng.uniform(-np.pi, np.pi, 6)
        s = {**dict(zip(th, qr, strict=True)), A2: a2, A3: a3}
        predicted = float((det11 * det22).subs(s))
        worst = max(worst, abs(predicted - np.linalg.det(robot.jacobian(qr))))
    print(f"  det J = det J11 · det J22 at 5 random q: max difference {worst:.1e}")
    print(
        "  singular when sin θ3 = 0 (elbow), a2 cos θ2 + a3 cos(θ2+θ3) = 0 "
        "(shoulder: wrist centre on z0), sin θ5 = 0 (wrist)"
    )
    cases = {
        "wrist (θ5 = 0)": [0.3, -0.7, 1.1, 0.4, 0.0, -0.2],
        "elbow (θ3 = 0)": [0.3, -0.7, 0.0, 0.4, 0.9, -0.2],
        # with a2 = a3, a2 cos θ2 + a3 cos(θ2 + θ3) = 0 when θ2 + θ3 = π - θ2
        "shoulder": [0.3, 1.2, np.pi - 2 * 1.2, 0.4, 0.9, -0.2],
        "regular": q.tolist(),
    }
    for label, qc in cases.items():
        rep = robot.singularity(np.array(qc))
        print(f"  {label:16s} sigma_min = {rep.sigma_min:.2e}  kind = {rep.kind}")


def main() -> int:
    argparse.ArgumentParser(description=__doc__).parse_args()
    ppp()
    elbow()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
