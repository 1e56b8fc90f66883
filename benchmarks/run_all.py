"""Run every benchmark and print one table of ratios against the baselines.

Each benchmark script times armtrack and its baseline in the same run (pinocchio
raw calls, ruckig, TOPP-RA, Robotics Toolbox's ik_LM, warm-started IK
chains for the Cartesian motions); this runner executes them
one after another, keeps their full output in ``out/bench/*.txt`` and extracts
the key figures with their floors.

    make bench   # installs toppra, roboticstoolbox-python, daqp; then runs this
    python benchmarks/run_all.py [--only NAME ...]
"""

from __future__ import annotations

import argparse
import re
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

HERE = Path(__file__).resolve().parent
Row = tuple[str, str, float, str, bool]  # (benchmark, figure, value, floor, ok)


def _per_call(
    text: str, bench: str, pattern: str, unit: str, limit: float, floor: str
) -> list[Row]:
    """Rows ``(bench, "<robot> <call> <unit>", value, floor, value <= limit)``.

    ``pattern`` matches one line per call with groups (robot, call, value).
    """
    rows = []
    for m in re.finditer(pattern, text, re.M):
        v = float(m[3])
        rows.append((bench, f"{m[1]} {m[2]} {unit}", v, floor, v <= limit))
    return rows


def _dynamics(text: str) -> list[Row]:
    pat = r"^(ur5|panda)\s+(\w+)\s+[\d.]+\s+[\d.]+\s+([\d.]+)$"
    return _per_call(text, "dynamics", pat, "/ pinocchio", 1.5, "<= 1.5x")


def _lagrangian(text: str) -> list[Row]:
    pat = r"^(\w+)\s+(mass_matrix|coriolis|gravity)\s+([\d.]+)"
    return _per_call(text, "lagrangian", pat, "µs/call", 10.0, "<= 10 µs")


def _ik(text: str) -> list[Row]:
    rows = []
    pat = (
        r"^(\w+)\s+(random|near-singular|local)\s+armtrack ik\s+([\d.]+)\s+([\d.]+)"
        r"\s+([\d.]+)\s+\d+\s+(\d+)\s+(\d+)\s+([\d.]+)$"
    )
    floors = {"random": 99.9, "near-singular": 99.7, "local": 100.0}
    for m in re.finditer(pat, text, re.M):
        robot, tset = m[1], m[2]
        succ, ratio = float(m[3]), float(m[8])
        viol, false = int(m[6]), int(m[7])
        rows.append(
            ("ik", f"{robot} {tset} median / RTB ik_LM", ratio, "<= 1.5x", ratio <= 1.5)
        )
        rows.append(
            (
                "ik",
                f"{robot} {tset} success %",
                succ,
                f">= {floors[tset]}",
                succ >= floors[tset],
            )
        )
        rows.append(
            (
                "ik",
                f"{robot} {tset} limit violations + false successes",
                float(viol + false),
                "== 0",
                viol + false == 0,
            )
        )
    return rows


def _trajectories(text: str) -> list[Row]:
    rows = []
    specs = [
        (
            r"through duration / toppra : ([\d.]+) / ([\d.]+)",
            "through duration / TOPP-RA (worst)",
            "<= 1.02",
            lambda v: v <= 1.02,
        ),
        (
            r"  through time / toppra\s+: ([\d.]+) / ([\d.]+)",
            "through (vel+acc) compute time / TOPP-RA (median)",
            "<= 0.15",
            lambda v: v <= 0.15,
            1,
        ),
        (
            r"torque through time / toppra\s+: ([\d.]+) / ([\d.]+)",
            "through (torque) compute time / TOPP-RA+torque (median)",
            "<= 0.3",
            lambda v: v <= 0.3,
            1,
        ),
        (
            r"torque overshoot ours \(10 kHz\)\s+: (\S+) / (\S+)",
            "through torque overshoot (worst, rel.)",
            "<= 1e-6",
            lambda v: v <= 1e-6,
        ),
        (
            r"torque overshoot toppra \(10 kHz\)\s+: (\S+) / (\S+)",
            "TOPP-RA+torque torque overshoot (worst, rel.)",
            "report",
            lambda v: True,
        ),
        (
            r"overshoot ours \(10 kHz\)\s+: (\S+) / (\S+)",
            "through limit overshoot (worst, rel.)",
            "<= 1e-3",
            lambda v: v <= 1e-3,
        ),
        (
            r"jerk-limited / toppra\s+: ([\d.]+) / ([\d.]+)",
            "jerk-limited duration / TOPP-RA (worst)",
            "report",
            lambda v: True,
        ),
    ]
    for pat, label, floor, ok, *group in specs:
        m = re.search(pat, text)
        if m:
            v = float(m[group[0] if group else 2])
            rows.append(("trajectories", label, v, floor, ok(v)))
    m = re.search(r"overhead ([\d.]+)x fresh, ([\d.]+)x reused", text)
    if m:
        v = float(m[1])
        rows.append(
            ("trajectories", "ptp / raw ruckig (fresh objects)", v, "<= 2.0x", v <= 2.0)
        )
        v = float(m[2])
        rows.append(
            ("trajectories", "ptp / raw ruckig (reused objects)", v, "report", True)
        )
    return rows


def _control(text: str) -> list[Row]:
    m = re.search(r"ratio simulate / raw = ([\d.]+)", text)
    if not m:
        return []
    v = float(m[1])
    return [
        (
            "control",
            "simulate + ComputedTorque / raw pinocchio loop",
            v,
            "<= 2.0x",
            v <= 2.0,
        )
    ]


def _tuning(text: str) -> list[Row]:
    rows = []
    m = re.search(r"design_pd = ([\d.]+) ms", text)
    if m:
        v = float(m[1])
        rows.append(("tuning", "design_pd ms/call", v, "<= 50 ms", v <= 50.0))
    m = re.search(r"old / design_pd = ([\d.]+)x", text)
    if m:
        v = float(m[1])
        rows.append(("tuning", "old step_response path / design_pd", v, "report", True))
    return rows


def _cartesian(text: str) -> list[Row]:
    rows = []
    pat = (
        r"^(lin 10 cm|circ|lin damp wrist|pick_and_place)"
        r"\s+([\d.]+)\s+([\d.]+)\s+([\d.]+)"
    )
    floors = {"lin 10 cm": 25.0, "lin damp wrist": 100.0, "pick_and_place": 100.0}
    for m in re.finditer(pat, text, re.M):
        name, ms, ratio = m[1], float(m[2]), float(m[4])
        floor = floors.get(name)
        if floor is None:
            rows.append(("cartesian", f"{name} median ms", ms, "report", True))
        else:
            rows.append(
                ("cartesian", f"{name} median ms", ms, f"<= {floor:g} ms", ms <= floor)
            )
        rows.append(
            ("cartesian", f"{name} / warm-started IK bound", ratio, "report", True)
        )
    return rows


def _planning(text: str) -> list[Row]:
    rows: list[Row] = []
    pat = (
        r"^overall (\w+)\s+success ([\d.]+)% \(\d+/\d+\), in collision on the 1 mm "
        r"re-check (\d+), clearance/crossing violations (\d+)"
    )
    for m in re.finditer(pat, text, re.M):
        who, succ, col, bad = m[1], float(m[2]), int(m[3]), int(m[4])
        if who == "ours":
            rows.append(
                ("planning", "plan success % (5 s)", succ, "== 100", succ == 100)
            )
            rows.append(
                (
                    "planning",
                    "plan trajectories in collision (1 mm)",
                    col,
                    "== 0",
                    col == 0,
                )
            )
            rows.append(
                (
                    "planning",
                    "plan clearance/crossing violations",
                    bad,
                    "== 0",
                    bad == 0,
                )
            )
        else:
            rows.append(
                ("planning", f"{who} paths in collision (1 mm)", col, "report", True)
            )
            rows.append(
                (
                    "planning",
                    f"{who} clearance/crossing violations",
                    bad,
                    "report",
                    True,
                )
            )
    for m in re.finditer(r"^median total time ours / (\w+): ([\d.]+)", text, re.M):
        v = float(m[2])
        if m[1] == "ompl":
            rows.append(
                (
                    "planning",
                    "plan total / OMPL search+simplify",
                    v,
                    "<= 0.5x",
                    v <= 0.5,
                )
            )
        else:
            rows.append(
                ("planning", f"plan total / {m[1]} search+shortcut", v, "report", True)
            )
    return rows


BENCHES: dict[str, tuple[str, Callable[[str], list[Row]]]] = {
    "dynamics": ("bench_dynamics.py", _dynamics),
    "lagrangian": ("bench_lagrangian.py", _lagrangian),
    "ik": ("bench_ik.py", _ik),
    "trajectories": ("bench_trajectories.py", _trajectories),
    "control": ("bench_control.py", _control),
    "tuning": ("bench_tuning.py", _tuning),
    "cartesian": ("bench_cartesian.py", _cartesian),
    "planning": ("bench_planning.py", _planning),
}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--only", nargs="*", choices=list(BENCHES), help="run only these")
    ap.add_argument("--out", default="out/bench", help="where the full outputs go")
    args = ap.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    rows: list[Row] = []
    for name in args.only or list(BENCHES):
        script, parse = BENCHES[name]
        print(f"== {script}", flush=True)
        t0 = time.perf_counter()
        proc = subprocess.run(
            [sys.executable, str(HERE / script)],
            capture_output=True,
            text=True,
            timeout=900,
        )
        text = proc.stdout + proc.stderr
        (out / f"{name}.txt").write_text(text, encoding="utf-8")
        print(text, flush=True)
        got = parse(text)
        if proc.returncode != 0 or not got:
            got.append(
                (
                    name,
                    f"{script} exit code {proc.returncode}",
                    float("nan"),
                    "runs",
                    False,
                )
            )
        rows.extend(got)
        print(f"   ({time.perf_counter() - t0:.1f} s)\n", flush=True)
    width = max(len(r[1]) for r in rows)
    print(f"{'benchmark':<13} {'figure':<{width}} {'value':>10} {'floor':>10}  verdict")
    for bench, label, value, floor, ok in rows:
        print(
            f"{bench:<13} {label:<{width}} {value:>10.4g} {floor:>10}  "
            f"{'ok' if ok else 'MISSED'}"
        )
    missed = sum(not r[4] for r in rows)
    print(
        f"\n{len(rows) - missed} of {len(rows)} figures meet their floor; "
        f"full outputs in {out}/"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
