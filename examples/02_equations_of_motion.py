"""Equations of motion of the planar 2R arm and three ways to drive it.

Derives the 2R arm's Euler–Lagrange equations symbolically from its DH table
(LaTeX of D, the Christoffel symbols, C and g), checks them against the numeric
pinocchio dynamics, then compares the direct-drive arm with the remotely driven
(belt) arm and the parallelogram five-bar (coupled and decoupled): their D(q) at
a few configurations, their Coriolis cross terms, and the RMS tracking error of
the same decoupled PD gains (without and with gravity compensation) on the same
short joint motion. Everything printed is also written to out/eom_2r.txt.

    python examples/02_equations_of_motion.py [--seconds 2] [--out out]
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

from controllers import PD, PDGravity, simulate
from robots import models, symbolic


class JointMove:
    """A smooth rest-to-rest joint motion q0 -> q0 + delta (cosine profile)."""

    def __init__(self, q0, delta, duration):
        self.q0, self.delta, self.duration = np.asarray(q0), np.asarray(delta), duration

    def sample(self, t):
        """Return (q, qd, qdd) at t (scalar -> (n,), array (m,) -> (m, n))."""
        t = np.asarray(t, dtype=float)
        w = math.pi / self.duration
        tc = np.clip(t, 0.0, self.duration)[..., None]
        s, sd, sdd = (
            0.5 * (1 - np.cos(w * tc)),
            0.5 * w * np.sin(w * tc),
            0.5 * w**2 * np.cos(w * tc),
        )
        inside = t[..., None] <= self.duration
        return (
            self.q0 + self.delta * s,
            self.delta * sd * inside,
            self.delta * sdd * inside,
        )


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--seconds", type=float, default=2.0, help="motion duration [s]"
    )
    parser.add_argument("--no-viz", action="store_true", help="(no viewer is used)")
    parser.add_argument("--out", default="out", help="output directory")
    args = parser.parse_args(argv)
    lines: list[str] = []

    def say(text=""):
        print(text)
        lines.append(text)

    direct = models.planar_2r()
    eom = symbolic.derive(direct)
    say("Planar 2R from its DH table (Spong §7.4.2), default 1 m / 1 kg rods:")
    say(eom.latex())
    compiled = symbolic.compile_dynamics(eom)
    rng = np.random.default_rng(0)
    worst = 0.0
    for _ in range(20):
        q, qd = rng.uniform(-math.pi, math.pi, 2), rng.normal(size=2)
        pairs = [
            (compiled.D(q.tolist(), []), direct.mass_matrix(q)),
            (compiled.C(q.tolist(), qd.tolist(), []), direct.coriolis(q, qd)),
            (compiled.g(q.tolist(), []), direct.gravity(q)),
        ]
        worst = max(worst, *(np.abs(np.ravel(a) - np.ravel(b)).max() for a, b in pairs))
    say(f"symbolic vs numeric (pinocchio), 20 random states: max |Δ| = {worst:.2e}")

    arms = {
        "direct drive": direct,
        "remote (belt)": models.remote_2link(),
        "five-bar": models.five_bar(),
        "five-bar decoupled": models.five_bar(decoupled=True),
    }
    say("\nD(q) at a few configurations (each arm in its own coordinates):")
    for q in ([0.0, 0.0], [0.5, 1.0], [-0.8, 2.0]):
        say(f"  q = {q}")
        for name, arm in arms.items():
            D = arm.mass_matrix(q)
            rows = " ".join("[" + " ".join(f"{v:7.4f}" for v in r) + "]" for r in D)
            say(f"    {name:18s} [{rows}]")
    q = np.array([0.5, 1.0])
    say(f"\nChristoffel symbols at q = {q.tolist()} (c121 = c211: q̇1q̇2 cross term):")
    say(f"  {'':18s} {'c121':>8s} {'c221':>8s} {'c112':>8s} {'c122':>8s}")
    for name, arm in arms.items():
        c = np.round(arm.christoffel(q), 12) + 0.0  # no "-0.0000" in the table
        picked = (c[0, 1, 0], c[1, 1, 0], c[0, 0, 1], c[0, 1, 1])
        say(f"  {name:18s} " + " ".join(f"{v:8.4f}" for v in picked))

    kp, kd = np.array([150.0, 80.0]), np.array([25.0, 15.0])
    say(
        f"\nSame decoupled gains kp = {kp.tolist()}, kd = {kd.tolist()}; the move "
        f"(0.2, 0.4) -> (1.0, -0.1) rad in {args.seconds:g} s, dt = 1 ms:"
    )
    say(f"  {'':18s} {'PD rms [rad]':>13s} {'PD+g rms [rad]':>15s}")
    for name, arm in arms.items():
        ref = JointMove([0.2, 0.4], [0.8, -0.5], args.seconds)
        rms = [
            simulate(arm, ctrl, ref, dt=1e-3, duration=args.seconds + 0.5).rms_error
            for ctrl in (PD(kp, kd), PDGravity(arm, kp, kd))
        ]
        say(f"  {name:18s} {rms[0]:13.5f} {rms[1]:15.5f}")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "eom_2r.txt").write_text("\n".join(lines) + "\n", encoding="utf-8")
    print(f"\nwrote {out / 'eom_2r.txt'}")


if __name__ == "__main__":
    main()
