"""Per-call time of the Lagrangian catalog models' dynamics (floor: <= 10 µs).

Run: ``.venv/bin/python benchmarks/bench_lagrangian.py``. Prints one row per model
and call, the best of several repeats (µs per call), and exits non-zero when a D,
C or g call is above the floor.
"""

from __future__ import annotations

import argparse
import sys
import timeit

import numpy as np

from robots import models

FLOOR_US = 10.0


def per_call_us(fn, number: int, repeat: int) -> float:
    return min(timeit.repeat(fn, number=number, repeat=repeat)) / number * 1e6


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--number", type=int, default=20000)
    parser.add_argument("--repeat", type=int, default=7)
    args = parser.parse_args(argv)
    rng = np.random.default_rng(0)
    q, qd, qdd = rng.uniform(-1, 1, (3, 2))
    tau = np.array([1.0, -0.5])
    arms = {
        "remote_2link": models.remote_2link(),
        "five_bar": models.five_bar(),
        "five_bar_decoupled": models.five_bar(decoupled=True),
    }
    print(f"{'model':20s} {'call':18s} {'µs/call':>8s}  floor")
    failed = False
    for name, m in arms.items():
        calls = {
            "mass_matrix": (lambda m=m: m.mass_matrix(q), True),
            "coriolis": (lambda m=m: m.coriolis(q, qd), True),
            "gravity": (lambda m=m: m.gravity(q), True),
            "christoffel": (lambda m=m: m.christoffel(q), False),
            "inverse_dynamics": (lambda m=m: m.inverse_dynamics(q, qd, qdd), False),
            "forward_dynamics": (lambda m=m: m.forward_dynamics(q, qd, tau), False),
        }
        for call, (fn, floored) in calls.items():
            us = per_call_us(fn, args.number, args.repeat)
            mark = ""
            if floored:
                ok = us <= FLOOR_US
                failed |= not ok
                mark = "ok" if ok else f"ABOVE {FLOOR_US:g} µs"
            print(f"{name:20s} {call:18s} {us:8.2f}  {mark}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
