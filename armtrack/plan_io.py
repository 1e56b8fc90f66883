"""Files of ``armtrack plan``: the waypoints CSV it reads, the samples it writes.

The waypoints CSV holds one joint vector per row (SI units, radians), comma
separated; a first line that is not numbers is a header and is skipped, ``#``
starts a comment. Samples are written as CSV (a header ``t, q1..qn, qd1..qdn,
qdd1..qddn``) or JSON (``duration``, ``rate_hz``, ``t``, ``q``, ``qd``, ``qdd``).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from robots import ArmtrackError

#: Most samples written by ``plan --out x.csv|x.json``.
MAX_SAMPLES = 10_000_000


def read_waypoints(path: Path, n: int) -> np.ndarray:
    """Waypoints from a CSV (one joint vector per row; an optional header row)."""
    if not path.is_file():
        raise ArmtrackError(f"--waypoints: no such file {path}", argument="waypoints")
    try:
        text = path.read_text(encoding="utf-8-sig")
    except (OSError, UnicodeDecodeError) as err:
        raise ArmtrackError(
            f"--waypoints: cannot read {path} ({err})", argument="waypoints"
        ) from err
    rows = [r.split("#", 1)[0].strip() for r in text.splitlines()]
    rows = [r for r in rows if r]
    if rows:
        try:
            [float(v) for v in rows[0].split(",")]
        except ValueError:
            rows = rows[1:]  # a header row
    form = f"a CSV of numbers, one waypoint per row with {n} columns"
    if not rows:
        raise ArmtrackError(
            f"--waypoints: {path} holds no waypoints; expected {form}",
            argument="waypoints",
        )
    try:
        wp = np.array([[float(v) for v in r.split(",")] for r in rows], dtype=float)
    except ValueError as err:
        raise ArmtrackError(
            f"--waypoints: {path} must be {form} ({err})", argument="waypoints"
        ) from err
    return wp


def write_samples(traj: Any, out: str, rate: float) -> None:
    """Write the trajectory's samples at ``rate`` Hz as CSV or JSON."""
    count = int(np.floor(traj.duration * rate)) + 1
    if count > MAX_SAMPLES:
        raise ArmtrackError(
            f"--rate: {rate:g} Hz over {traj.duration:.3g} s gives {count} samples "
            "(at most 10 000 000)",
            argument="rate",
        )
    t = np.append(np.arange(count) / rate, traj.duration)[: count + 1]
    t = np.unique(np.clip(t, 0.0, traj.duration))
    q, qd, qdd = traj.sample(t)
    n = q.shape[1]
    try:
        with open(out, "w", encoding="utf-8", newline="") as fh:
            if out.lower().endswith(".csv"):
                names = ["t"] + [
                    f"{p}{i + 1}" for p in ("q", "qd", "qdd") for i in range(n)
                ]
                fh.write(",".join(names) + "\n")
                np.savetxt(
                    fh, np.column_stack([t, q, qd, qdd]), delimiter=",", fmt="%.17g"
                )
            else:
                json.dump(
                    {
                        "duration": traj.duration,
                        "rate_hz": rate,
                        "t": t.tolist(),
                        "q": q.tolist(),
                        "qd": qd.tolist(),
                        "qdd": qdd.tolist(),
                    },
                    fh,
                )
    except (OSError, ValueError) as err:
        raise ArmtrackError(
            f"--out: cannot write {out!r} ({err})", argument="out"
        ) from err
