"""Bad input to planner: this package's part of the bad-input battery.

The harness and the conventions are in ``tests/bad_input_support.py``.
"""

from __future__ import annotations

import math
import time
import zipfile
from pathlib import Path

import numpy as np
import pytest

from planner import (
    Limits,
    Trajectory,
    circ,
    ik,
    ik_step,
    lin,
    pick_and_place,
    ptp,
    through,
)
from planner.errors import InfeasibleTrajectory, PlanningError
from planner.trajectory import TrajectoryFileError
from robots.errors import (
    InvalidArgument,
)
from tests.bad_input_arms import ELBOW, PANDA, Q_R2, Q_UR5, R2, T_UR5, TRAJ_R2, UR5
from tests.bad_input_support import (
    FAIL_FAST_S,
    HUGE_INT,
    INF,
    NAN,
    Battery,
    write,
)

BATTERY = Battery("planner")
case = BATTERY.case

# ------------------------------------------------------------------ fixtures


def _with(T: np.ndarray, fn) -> np.ndarray:
    M = np.array(T, dtype=float)
    fn(M)
    return M


def _scaled(M):
    M[:3, :3] *= 1.5


def _sheared(M):
    M[0, 1] += 0.3


def _last_row(M):
    M[3] = [0.0, 0.0, 1.0, 1.0]


def _mirrored(M):
    M[:3, 0] *= -1.0


def _nan(M):
    M[1, 3] = NAN


T_SCALED = _with(T_UR5, _scaled)
T_SHEARED = _with(T_UR5, _sheared)
T_LAST_ROW = _with(T_UR5, _last_row)
T_MIRROR = _with(T_UR5, _mirrored)
T_NAN = _with(T_UR5, _nan)
T_3X3 = T_UR5[:3, :3].copy()
T_INF = _with(T_UR5, lambda M: M.__setitem__((0, 3), INF))


def _saved_traj(tmp: Path) -> Path:
    p = tmp / "traj.npz"
    TRAJ_R2.save(p)
    return p


def _truncated(tmp: Path) -> Path:
    data = _saved_traj(tmp).read_bytes()
    return write(tmp, "trunc.npz", data[: len(data) // 2])


def _pickled(tmp: Path) -> Path:
    p = tmp / "pickled.npz"
    obj = np.empty(2, dtype=object)
    obj[0] = {"evil": "payload"}
    obj[1] = [1, 2, 3]
    good = np.load(_saved_traj(tmp))
    arrays = {k: good[k] for k in good.files}
    arrays["breaks"] = obj  # the one array load() reads first
    with open(p, "wb") as fh:
        np.savez(fh, allow_pickle=True, **arrays)
    return p


def _rewritten(tmp: Path, **replace_arrays) -> Path:
    good = np.load(_saved_traj(tmp))
    arrays = {k: good[k] for k in good.files}
    for k, v in replace_arrays.items():
        if v is None:
            arrays.pop(k)
        else:
            arrays[k] = v
    p = tmp / "edited.npz"
    with open(p, "wb") as fh:
        np.savez(fh, **arrays)
    return p


# ------------------------------------------------------------------ the table
# ---- ik -----------------------------------------------------------------
case(
    "ik-target-scaled",
    lambda t: ik(UR5, T_SCALED),
    InvalidArgument,
    "target must be a rigid transform",
)
case(
    "ik-target-sheared",
    lambda t: ik(UR5, T_SHEARED),
    InvalidArgument,
    "target must be a rigid transform",
)
case(
    "ik-target-last-row",
    lambda t: ik(UR5, T_LAST_ROW),
    InvalidArgument,
    "target must be a rigid transform.*last row",
)
case(
    "ik-target-mirror",
    lambda t: ik(UR5, T_MIRROR),
    InvalidArgument,
    "target must be a rigid transform",
)
case("ik-target-3x3", lambda t: ik(UR5, T_3X3), InvalidArgument, "target must be")
case(
    "ik-target-nan", lambda t: ik(UR5, T_NAN), InvalidArgument, "target must be finite"
)
case(
    "ik-target-inf", lambda t: ik(UR5, T_INF), InvalidArgument, "target must be finite"
)
case("ik-target-string", lambda t: ik(UR5, "home"), InvalidArgument, "target must be")
case("ik-target-none", lambda t: ik(UR5, None), InvalidArgument, "target must be")
case("ik-target-empty", lambda t: ik(UR5, []), InvalidArgument, "target must be")
case(
    "ik-q0-short",
    lambda t: ik(UR5, T_UR5, np.zeros(5)),
    InvalidArgument,
    "q0 must be a vector of length 6",
)
case(
    "ik-q0-nan",
    lambda t: ik(UR5, T_UR5, np.full(6, NAN)),
    InvalidArgument,
    "q0 must be finite",
)
case("ik-q0-string", lambda t: ik(UR5, T_UR5, "zero"), InvalidArgument, "q0 must be")
#: (id, keyword arguments, match): ``ik(UR5, T_UR5, **kwargs)`` must refuse them
BAD_IK_KWARGS = [
    ("ik-tol_pos-zero", {"tol_pos": 0.0}, "tol_pos must be > 0"),
    ("ik-tol_rot-negative", {"tol_rot": -1e-6}, "tol_rot must be > 0"),
    ("ik-tol_pos-nan", {"tol_pos": NAN}, "tol_pos must be finite"),
    ("ik-max_iter-zero", {"max_iter": 0}, "max_iter must be an integer >= 1"),
    ("ik-max_iter-float", {"max_iter": 2.5}, "max_iter"),
    ("ik-restarts-negative", {"restarts": -1}, "restarts must be an integer >= 0"),
    ("ik-damping-unknown", {"damping": "heavy"}, "damping must be one of"),
    ("ik-max_step-zero", {"max_step": 0.0}, "max_step must be > 0"),
    ("ik-time_budget-negative", {"time_budget": -1.0}, "time_budget must be > 0"),
    ("ik-singular_threshold-nan", {"singular_threshold": NAN}, "singular_threshold"),
    ("ik-lam-negative", {"damping": "fixed", "lam": -0.1}, "lam must be >= 0"),
    ("ik-mask-length", {"mask": [True] * 3}, "mask must be 6 booleans"),
]
for _id, _kwargs, _match in BAD_IK_KWARGS:
    case(_id, lambda t, kw=_kwargs: ik(UR5, T_UR5, **kw), InvalidArgument, _match)
case(
    "ik-2r-target-scaled",
    lambda t: ik(R2, _with(R2.fk(Q_R2), _scaled)),
    InvalidArgument,
    "target must be a rigid transform",
)

# ---- ik_step ------------------------------------------------------------
case(
    "ik_step-q-short",
    lambda t: ik_step(UR5, np.zeros(4), np.zeros(6), 0.01),
    InvalidArgument,
    "q must be a vector of length 6",
)
case(
    "ik_step-twist-nan",
    lambda t: ik_step(UR5, Q_UR5, np.full(6, NAN), 0.01),
    InvalidArgument,
    "twist must be finite",
)
case(
    "ik_step-twist-3",
    lambda t: ik_step(UR5, Q_UR5, np.zeros(3), 0.01),
    InvalidArgument,
    "twist must be a vector of length 6",
)
case(
    "ik_step-dt-zero",
    lambda t: ik_step(UR5, Q_UR5, np.zeros(6), 0.0),
    InvalidArgument,
    "dt must be > 0",
)
case(
    "ik_step-dt-negative",
    lambda t: ik_step(UR5, Q_UR5, np.zeros(6), -0.01),
    InvalidArgument,
    "dt must be > 0",
)
case(
    "ik_step-dt-nan",
    lambda t: ik_step(UR5, Q_UR5, np.zeros(6), NAN),
    InvalidArgument,
    "dt must be finite",
)
case(
    "ik_step-solver",
    lambda t: ik_step(UR5, Q_UR5, np.zeros(6), 0.01, solver="cplex9"),
    InvalidArgument,
    "solver must be one of",
)
case(
    "ik_step-damping-negative",
    lambda t: ik_step(UR5, Q_UR5, np.zeros(6), 0.01, damping=-1.0),
    InvalidArgument,
    "damping must be >= 0",
)
case(
    "ik_step-limits-dict",
    lambda t: ik_step(UR5, Q_UR5, np.zeros(6), 0.01, limits={"velocity": 1}),
    InvalidArgument,
    "limits must be a planner.Limits",
)
case(
    "ik_step-limits-velocity-zero",
    lambda t: ik_step(UR5, Q_UR5, np.zeros(6), 0.01, limits=Limits(velocity=0.0)),
    InvalidArgument,
    r"limits\.velocity must be > 0",
)

# ---- Limits and ptp -----------------------------------------------------
Z6 = np.zeros(6)
G6 = np.full(6, 0.5)
case(
    "ptp-q_start-short",
    lambda t: ptp(UR5, np.zeros(5), G6),
    InvalidArgument,
    "q_start must be a vector of length 6",
)
case(
    "ptp-q_goal-nan",
    lambda t: ptp(UR5, Z6, np.full(6, NAN)),
    InvalidArgument,
    "q_goal must be finite",
)
case(
    "ptp-q_goal-string",
    lambda t: ptp(UR5, Z6, "home"),
    InvalidArgument,
    "q_goal must be",
)
case(
    "ptp-q_goal-outside-qlim",
    lambda t: ptp(UR5, Z6, np.full(6, 7.0)),
    InvalidArgument,
    "q_goal",
)
case(
    "ptp-q_start-outside-qlim",
    lambda t: ptp(R2, [4.0, 0.0], [0.0, 0.0]),
    InvalidArgument,
    "q_start",
)
case(
    "ptp-q_goal-panda-qlim",
    lambda t: ptp(PANDA, PANDA.default_q, np.zeros(7)),
    InvalidArgument,
    "q_goal",
)
case(
    "ptp-velocity-zero",
    lambda t: ptp(UR5, Z6, G6, Limits(velocity=0.0)),
    InvalidArgument,
    r"limits\.velocity must be > 0",
)
case(
    "ptp-velocity-negative",
    lambda t: ptp(UR5, Z6, G6, Limits(velocity=-1.0)),
    InvalidArgument,
    r"limits\.velocity must be > 0",
)
case(
    "ptp-acceleration-zero",
    lambda t: ptp(UR5, Z6, G6, Limits(acceleration=[1, 1, 0, 1, 1, 1])),
    InvalidArgument,
    r"limits\.acceleration must be > 0.*joint 3 \(index 2\)",
)
case(
    "ptp-jerk-negative",
    lambda t: ptp(UR5, Z6, G6, Limits(jerk=-10.0)),
    InvalidArgument,
    r"limits\.jerk must be > 0",
)
case(
    "ptp-velocity-nan",
    lambda t: ptp(UR5, Z6, G6, Limits(velocity=NAN)),
    InvalidArgument,
    r"limits\.velocity must not contain NaN",
)
case(
    "ptp-velocity-length",
    lambda t: ptp(UR5, Z6, G6, Limits(velocity=[1.0, 2.0])),
    InvalidArgument,
    r"limits\.velocity must be a number or a vector of length 6",
)
case(
    "ptp-velocity-string",
    lambda t: ptp(UR5, Z6, G6, Limits(velocity="fast")),
    InvalidArgument,
    r"limits\.velocity must be a number",
)
case(
    "ptp-jerk-none-array",
    lambda t: ptp(UR5, Z6, G6, Limits(jerk=[None] * 6)),
    InvalidArgument,
    r"limits\.jerk",
)
case(
    "ptp-all-infinite",
    lambda t: ptp(UR5, Z6, G6, Limits(velocity=INF, acceleration=INF, jerk=INF)),
    InvalidArgument,
    r"limits\.acceleration must be finite for every joint .* joint 1 \(index 0\)",
)
case(
    "ptp-limits-tuple",
    lambda t: ptp(UR5, Z6, G6, (1.0, 2.0, 3.0)),
    InvalidArgument,
    "limits must be a planner.Limits",
)
case(
    "ptp-v_goal-too-fast",
    lambda t: ptp(UR5, Z6, G6, v_goal=np.full(6, 100.0)),
    InfeasibleTrajectory,
    "limits: ruckig rejected.*target velocity",
)
case(
    "ptp-v_start-nan",
    lambda t: ptp(UR5, Z6, G6, v_start=np.full(6, NAN)),
    InvalidArgument,
    "v_start must be finite",
)

# ---- through ------------------------------------------------------------
W_UR5 = np.array([Z6, G6, -G6])
case(
    "through-width",
    lambda t: through(UR5, np.zeros((3, 5))),
    InvalidArgument,
    r"waypoints must be an array of shape \(m, 6\)",
)
case(
    "through-one-row",
    lambda t: through(UR5, np.zeros((1, 6))),
    InvalidArgument,
    "waypoints must be an array of shape .* m >= 2",
)
case(
    "through-empty",
    lambda t: through(UR5, np.zeros((0, 6))),
    InvalidArgument,
    "waypoints",
)
case(
    "through-1d",
    lambda t: through(UR5, np.zeros(6)),
    InvalidArgument,
    "waypoints must be an array of shape",
)
case(
    "through-nan",
    lambda t: through(UR5, _with(W_UR5, lambda M: M.__setitem__((1, 2), NAN))),
    InvalidArgument,
    "waypoints must be finite",
)
case(
    "through-string",
    lambda t: through(UR5, "a,b,c"),
    InvalidArgument,
    "waypoints must be",
)
case("through-none", lambda t: through(UR5, None), InvalidArgument, "waypoints must be")
case(
    "through-outside-qlim",
    lambda t: through(R2, [[0.0, 0.0], [3.5, 0.0], [0.0, 1.0]]),
    InvalidArgument,
    r"waypoints\[1\]",
)
case(
    "through-panda-outside-qlim",
    lambda t: through(PANDA, [PANDA.default_q, np.zeros(7)]),
    InvalidArgument,
    r"waypoints\[1\]",
)
case(
    "through-all-identical",
    lambda t: through(UR5, [G6, G6, G6]),
    InvalidArgument,
    "waypoints must contain at least two distinct",
)
case(
    "through-torque-below-gravity",
    lambda t: through(UR5, W_UR5, Limits(torque=1e-3)),
    InfeasibleTrajectory,
    r"limits: .*gravity torque on joint 2 \(index 1\) .* above its limit",
)
case(
    "through-torque-below-gravity-2r",
    lambda t: through(R2, [[0.0, 0.0], [0.5, 0.5]], Limits(torque=[0.5, 0.5])),
    InfeasibleTrajectory,
    r"limits: .*gravity torque on joint 1 \(index 0\) .* above its limit 0.5",
)
case(
    "through-torque-zero",
    lambda t: through(UR5, W_UR5, Limits(torque=0.0)),
    InvalidArgument,
    r"limits\.torque must be > 0",
)
case(
    "through-acceleration-negative",
    lambda t: through(UR5, W_UR5, Limits(acceleration=-1.0)),
    InvalidArgument,
    r"limits\.acceleration must be > 0",
)
case(
    "through-n_grid-zero",
    lambda t: through(UR5, W_UR5, n_grid=0),
    InvalidArgument,
    "n_grid must be > 0",
)
case(
    "through-tol-zero",
    lambda t: through(UR5, W_UR5, tol=0.0),
    InvalidArgument,
    "tol must be > 0",
)
case(
    "through-jerk-zero",
    lambda t: through(UR5, W_UR5, Limits(jerk=0.0), jerk_limited=True),
    InvalidArgument,
    r"limits\.jerk must be > 0",
)

# ---- lin / circ / pick_and_place ----------------------------------------
T_ABOVE = UR5.fk(Q_UR5)
T_ABOVE2 = T_ABOVE.copy()
T_ABOVE2[:3, 3] += [0.05, 0.0, 0.0]
T_ABOVE3 = T_ABOVE.copy()
T_ABOVE3[:3, 3] += [0.1, 0.0, 0.0]
case(
    "lin-target-scaled",
    lambda t: lin(UR5, Q_UR5, _with(T_ABOVE2, _scaled)),
    InvalidArgument,
    "target must be a rigid transform",
)
case(
    "lin-target-3x3",
    lambda t: lin(UR5, Q_UR5, T_3X3),
    InvalidArgument,
    "target must be",
)
case(
    "lin-q_start-short",
    lambda t: lin(UR5, Q_UR5[:3], T_ABOVE2),
    InvalidArgument,
    "q_start must be a vector of length 6",
)
case(
    "lin-q_start-nan",
    lambda t: lin(UR5, np.full(6, NAN), T_ABOVE2),
    InvalidArgument,
    "q_start must be finite",
)
case(
    "lin-on_singularity",
    lambda t: lin(UR5, Q_UR5, T_ABOVE2, on_singularity="ignore"),
    InvalidArgument,
    "on_singularity",
)
case(
    "circ-via-sheared",
    lambda t: circ(UR5, Q_UR5, _with(T_ABOVE2, _sheared), T_ABOVE3),
    InvalidArgument,
    "via",
)
case(
    "circ-target-last-row",
    lambda t: circ(UR5, Q_UR5, T_ABOVE2, _with(T_ABOVE3, _last_row)),
    InvalidArgument,
    "target",
)
case(
    "circ-collinear",
    lambda t: circ(UR5, Q_UR5, T_ABOVE2, T_ABOVE3),
    InvalidArgument,
    "collinear",
)
case(
    "pick_and_place-approach-zero",
    lambda t: pick_and_place(UR5, T_ABOVE2, T_ABOVE3, approach=0.0),
    InvalidArgument,
    "approach must be > 0",
)
case(
    "pick_and_place-pick-scaled",
    lambda t: pick_and_place(UR5, T_SCALED, T_ABOVE3),
    InvalidArgument,
    "pick must be a rigid transform",
)
case(
    "pick_and_place-place-nan",
    lambda t: pick_and_place(UR5, T_ABOVE2, T_NAN),
    InvalidArgument,
    "place must be finite",
)
case(
    "pick_and_place-unreachable",
    lambda t: pick_and_place(
        UR5, _with(T_ABOVE2, lambda M: M.__setitem__((0, 3), 5.0)), T_ABOVE3
    ),
    PlanningError,
    "approach",
)
case(
    "pick_and_place-transfer",
    lambda t: pick_and_place(UR5, T_ABOVE2, T_ABOVE3, transfer="teleport"),
    InvalidArgument,
    "transfer",
)
case(
    "pick_and_place-q_start-short",
    lambda t: pick_and_place(UR5, T_ABOVE2, T_ABOVE3, q_start=[0.0]),
    InvalidArgument,
    "q_start",
)

# ---- Trajectory ---------------------------------------------------------
case(
    "traj-sample-nan",
    lambda t: TRAJ_R2.sample(NAN),
    InvalidArgument,
    "t must be finite",
)
case(
    "traj-sample-inf-array",
    lambda t: TRAJ_R2.sample(np.array([0.0, INF])),
    InvalidArgument,
    "t must be a finite",
)
case(
    "traj-sample-2d",
    lambda t: TRAJ_R2.sample(np.zeros((2, 2))),
    InvalidArgument,
    r"t must be a finite scalar or an array of shape \(m,\)",
)
case(
    "traj-sample-string",
    lambda t: TRAJ_R2.sample("start"),
    InvalidArgument,
    "t must be",
)
case("traj-sample-none", lambda t: TRAJ_R2.sample(None), InvalidArgument, "t must be")
case(
    "traj-breaks-short",
    lambda t: Trajectory([0.0], np.zeros((0, 4, 2))),
    InvalidArgument,
    "breaks",
)
case(
    "traj-coeffs-shape",
    lambda t: Trajectory([0.0, 1.0], np.zeros((2, 4))),
    InvalidArgument,
    "coeffs must be an array of shape",
)
case(
    "traj-breaks-decreasing",
    lambda t: Trajectory([0.0, 2.0, 1.0], np.zeros((2, 4, 2))),
    InvalidArgument,
    "breaks must start at 0 and increase",
)
case(
    "traj-coeffs-nan",
    lambda t: Trajectory([0.0, 1.0], np.full((1, 4, 2), NAN)),
    InvalidArgument,
    "coeffs",
)
case(
    "traj-end_state-shape",
    lambda t: Trajectory(
        [0.0, 1.0],
        np.zeros((1, 4, 2)),
        end_state=(np.zeros(3), np.zeros(2), np.zeros(2)),
    ),
    InvalidArgument,
    "end_state",
)
case(
    "traj-segment-unknown",
    lambda t: TRAJ_R2.segment("dance"),
    InvalidArgument,
    "label must be one of",
)
case(
    "traj-save-metadata",
    lambda t: Trajectory(
        [0.0, 1.0], np.zeros((1, 4, 2)), metadata={"f": object()}
    ).save(t / "m.npz"),
    InvalidArgument,
    "metadata must be JSON-serialisable",
)
case(
    "traj-load-missing",
    lambda t: Trajectory.load(t / "nope.npz"),
    TrajectoryFileError,
    "path must name an armtrack trajectory",
)
case(
    "traj-load-random-bytes",
    lambda t: Trajectory.load(
        write(t, "rnd.npz", np.random.default_rng(0).bytes(4096))
    ),
    TrajectoryFileError,
    "path must name an armtrack trajectory",
)
case(
    "traj-load-truncated",
    lambda t: Trajectory.load(_truncated(t)),
    TrajectoryFileError,
    "path must name an armtrack trajectory",
)
case(
    "traj-load-pickled",
    lambda t: Trajectory.load(_pickled(t)),
    TrajectoryFileError,
    "path must name .*allow_pickle=False",
)
case(
    "traj-load-text",
    lambda t: Trajectory.load(write(t, "t.npz", "breaks,coeffs\n1,2\n")),
    TrajectoryFileError,
    "path must name an armtrack trajectory",
)
case(
    "traj-load-empty-file",
    lambda t: Trajectory.load(write(t, "e.npz", b"")),
    TrajectoryFileError,
    "path must name an armtrack trajectory",
)
case(
    "traj-load-missing-key",
    lambda t: Trajectory.load(_rewritten(t, coeffs=None)),
    TrajectoryFileError,
    "path must name an armtrack trajectory",
)
case(
    "traj-load-foreign-format",
    lambda t: Trajectory.load(_rewritten(t, meta=np.array('{"format": "other/9"}'))),
    TrajectoryFileError,
    "path must name an armtrack trajectory file of format",
)
case(
    "traj-load-nan-coeffs",
    lambda t: Trajectory.load(
        _rewritten(t, coeffs=np.full((1, 4, 2), NAN), breaks=np.array([0.0, 1.0]))
    ),
    TrajectoryFileError,
    "path must name a.* armtrack trajectory",
)
case(
    "traj-load-zip-not-npz",
    lambda t: Trajectory.load(_zip_of_text(t)),
    TrajectoryFileError,
    "path must name a.* armtrack trajectory",
)


def _zip_of_text(tmp: Path) -> Path:
    p = tmp / "z.npz"
    with zipfile.ZipFile(p, "w") as z:
        z.writestr("breaks.npy", "not an npy file")
    return p


# ---- issue 15: Limits validate at construction ---------------------------
LIMIT_FIELDS = ("velocity", "acceleration", "jerk", "torque")
BAD_LIMITS = [
    ("zero", 0.0, "must be > 0"),
    ("negative", -1.0, "must be > 0"),
    ("nan", NAN, "must not contain NaN"),
    ("minus-inf", -INF, "must be > 0"),
    ("true", True, "must be a number > 0"),
    ("false", False, "must be a number > 0"),
    ("str-number", "1", "must be a number > 0"),
    ("bytes", b"1", "must be a number > 0"),
    ("huge-int", HUGE_INT, "int too large for a float"),
    ("list-with-str", [1.0, "1"], "must be a number > 0"),
    ("list-with-none", [1.0, None], "must be a number > 0"),
    ("matrix", [[1.0, 2.0], [3.0, 4.0]], r"shape \(2, 2\)"),
    ("empty", [], r"shape \(0,\)"),
    ("vector-zero", [1.0, 0.0, 1.0], r"joint 2 \(index 1\)"),
    ("vector-negative", [1.0, 1.0, -3.0], r"joint 3 \(index 2\)"),
    ("vector-nan", [1.0, NAN], "must not contain NaN"),
    ("bool-array", np.array([True, True]), "must be a number > 0"),
    ("complex", 1.0 + 2.0j, "must be a number > 0"),
    ("dict", {"a": 1.0}, "must be a number > 0"),
]
for _field in LIMIT_FIELDS:
    for _name, _value, _match in BAD_LIMITS:
        case(
            f"Limits-{_field}-{_name}",
            lambda t, f=_field, v=_value: Limits(**{f: v}),
            InvalidArgument,
            rf"limits\.{_field} " + _match
            if _match.startswith("must")
            else rf"limits\.{_field}.*" + _match,
        )

# ---- issue 15: Trajectory construction, sampling, concatenation -----------
_B2 = [0.0, 1.0]
_C2 = np.zeros((1, 2, 2))
_C_HUGE = np.zeros((1, 4, 2))
_C_HUGE[0, 3, 0] = 1e308
_C_BIG_VEL = np.zeros((1, 2, 2))
_C_BIG_VEL[0, 1, 1] = 1e60
TRAJ_JUMP = ptp(R2, [1.3, 0.0], [1.5, -0.3])
_TRAJ_CASES = [
    ("metadata-str", lambda t: Trajectory(_B2, _C2, metadata="abc"), "metadata"),
    ("metadata-int", lambda t: Trajectory(_B2, _C2, metadata=5), "metadata"),
    ("metadata-list", lambda t: Trajectory(_B2, _C2, metadata=[("a", 1)]), "metadata"),
    (
        "metadata-deep",
        lambda t: Trajectory(_B2, _C2, metadata={"a": _nested(500)}),
        "metadata must be nested at most",
    ),
    ("start-state-int", lambda t: Trajectory(_B2, _C2, start_state=5), "start_state"),
    ("start-state-str", lambda t: Trajectory(_B2, _C2, start_state="abc"), "start"),
    ("end-state-short", lambda t: Trajectory(_B2, _C2, end_state=(0, 0)), "end_state"),
    ("coeffs-str", lambda t: Trajectory(_B2, "abc"), "coeffs must be an array"),
    ("coeffs-none", lambda t: Trajectory(_B2, None), "coeffs"),
    ("coeffs-objects", lambda t: Trajectory(_B2, [[{"a": 1}]]), "coeffs"),
    ("coeffs-huge-int", lambda t: Trajectory(_B2, [[[HUGE_INT]]]), "coeffs"),
    ("breaks-str", lambda t: Trajectory("abc", _C2), "breaks must be an array"),
    ("breaks-huge-int", lambda t: Trajectory([0, HUGE_INT], _C2), "breaks"),
    ("coeffs-1e308", lambda t: Trajectory(_B2, _C_HUGE), "coeffs: the position"),
    ("coeffs-1e60-velocity", lambda t: Trajectory(_B2, _C_BIG_VEL), "coeffs: the"),
    (
        "coeffs-long-interval",
        lambda t: Trajectory([0.0, 1e30], np.ones((1, 3, 1))),
        "coeffs: the position",
    ),
    ("sigma-str", lambda t: Trajectory(_B2, _C2, sigma="bogus"), "sigma must be a"),
    ("sigma-array", lambda t: Trajectory(_B2, _C2, sigma=np.ones(3)), "sigma"),
    ("jerk-nan", lambda t: TRAJ_R2.jerk(NAN), "t must be a finite"),
    ("jerk-inf", lambda t: TRAJ_R2.jerk(INF), "t must be a finite"),
    ("jerk-array-nan", lambda t: TRAJ_R2.jerk([0.1, NAN]), "t must be a finite"),
    ("jerk-str", lambda t: TRAJ_R2.jerk("0.1"), "t must be a number"),
    ("jerk-bool", lambda t: TRAJ_R2.jerk(True), "t must be a number"),
    ("jerk-matrix", lambda t: TRAJ_R2.jerk(np.zeros((2, 2))), r"shape \(m,\)"),
    ("jerk-huge-int", lambda t: TRAJ_R2.jerk(HUGE_INT), "t must be"),
    ("sample-huge-int", lambda t: TRAJ_R2.sample(HUGE_INT), "t must be finite"),
    (
        "concat-atol-nan",
        lambda t: Trajectory.concatenate([TRAJ_R2, TRAJ_JUMP], atol=NAN),
        "atol must be finite",
    ),
    (
        "concat-atol-negative",
        lambda t: Trajectory.concatenate([TRAJ_R2, TRAJ_R2], atol=-1.0),
        "atol must be >= 0",
    ),
    (
        "concat-atol-str",
        lambda t: Trajectory.concatenate([TRAJ_R2, TRAJ_R2], atol="1e-6"),
        "atol must be a real number",
    ),
    (
        "concat-atol-inf-jump",
        lambda t: Trajectory.concatenate([TRAJ_R2, TRAJ_JUMP], atol=INF),
        "atol must be finite",
    ),
    (
        "concat-jump",
        lambda t: Trajectory.concatenate([TRAJ_R2, TRAJ_JUMP]),
        "must be continuous",
    ),
]
for _id, _call, _match in _TRAJ_CASES:
    case(f"traj-{_id}", _call, InvalidArgument, _match)


def _nested(depth: int) -> list:
    out: list = []
    for _ in range(depth):
        out = [out]
    return out


# ---- issue 15: hostile trajectory files -----------------------------------
def _bomb(tmp: Path, declared: int = 4_000_000_000) -> Path:
    """A zip whose one member declares ``declared`` inflated bytes (a bomb's header).

    The declared size is what a decompressor trusts; the check must refuse it
    before inflating anything.
    """
    p = tmp / "bomb.npz"
    with zipfile.ZipFile(p, "w", compression=zipfile.ZIP_DEFLATED) as z:
        z.writestr("breaks.npy", bytes(1 << 16))
    data = bytearray(p.read_bytes())
    size = declared.to_bytes(4, "little")
    local = data.find(b"PK\x03\x04")
    central = data.find(b"PK\x01\x02")
    data[local + 22 : local + 26] = size
    data[central + 24 : central + 28] = size
    p.write_bytes(bytes(data))
    return p


def _deep_meta(tmp: Path) -> Path:
    import json

    meta = {"format": "armtrack.trajectory/1", "segments": [], "events": []}
    text = json.dumps(meta)[:-1] + ', "metadata": {"a": ' + "[" * 100_000
    return _rewritten(tmp, meta=np.array(text + "]" * 100_000 + "}}"))


def _extra_member(tmp: Path) -> Path:
    p = _saved_traj(tmp)
    with zipfile.ZipFile(p, "a") as z:
        z.writestr("evil.py", "print('hi')")
    return p


def _shallow_deep_meta(tmp: Path) -> Path:
    import json

    meta = {
        "format": "armtrack.trajectory/1",
        "segments": [],
        "events": [],
        "metadata": {"a": _nested(200)},
    }
    return _rewritten(tmp, meta=np.array(json.dumps(meta)))


_FILE_CASES = [
    ("load-bomb", lambda t: Trajectory.load(_bomb(t)), "declares 4000000000 bytes"),
    ("load-deep-json", lambda t: Trajectory.load(_deep_meta(t)), "path"),
    ("load-deep-metadata", lambda t: Trajectory.load(_shallow_deep_meta(t)), "path"),
    ("load-extra-member", lambda t: Trajectory.load(_extra_member(t)), "evil.py"),
    ("load-directory", lambda t: Trajectory.load(t), "path must name"),
    ("load-int", lambda t: Trajectory.load(5), "path must name"),
]
for _id, _call, _match in _FILE_CASES:
    case(f"traj-{_id}", _call, TrajectoryFileError, _match)


BATTERY.writer_cases("traj-save", TRAJ_R2.save, InvalidArgument)

(
    test_bad_input_is_rejected_with_a_named_armtrack_error,
    test_battery_is_large_and_ids_are_unique,
) = BATTERY.tests(minimum=220)


# ------------------------------------------------ expected outcomes are data
def _far(robot, q, distance):
    T = robot.fk(q).copy()
    T[:3, 3] = T[:3, 3] / np.linalg.norm(T[:3, 3]) * distance
    return T


OUTCOMES = [
    ("ur5-far", UR5, _far(UR5, Q_UR5, 3.0)),
    ("elbow-far", ELBOW, _far(ELBOW, np.full(6, 0.3), 5.0)),
    ("panda-far", PANDA, _far(PANDA, PANDA.default_q, 4.0)),
    (
        "planar_2r-far",
        R2,
        _with(R2.fk(Q_R2), lambda M: M.__setitem__((slice(0, 3), 3), [2.5, 1.0, 0.0])),
    ),
]


@pytest.mark.parametrize(
    ("robot", "target"), [pytest.param(r, T, id=i) for i, r, T in OUTCOMES]
)
def test_unreachable_ik_target_is_a_result_not_an_exception(robot, target):
    start = time.perf_counter()
    res = ik(robot, target, seed=0)
    elapsed = time.perf_counter() - start
    assert res.success is False
    assert "reach" in res.message, res.message
    assert np.isfinite(res.q).all()
    assert np.all(res.q >= robot.qlim[:, 0]) and np.all(res.q <= robot.qlim[:, 1])
    assert math.isfinite(res.pos_error) and res.pos_error > 0.1
    assert elapsed < FAIL_FAST_S


def test_pickled_trajectory_file_is_never_unpickled(tmp_path, monkeypatch):
    import pickle

    calls = []
    real = pickle.loads
    monkeypatch.setattr(
        pickle, "loads", lambda *a, **k: calls.append(a) or real(*a, **k)
    )
    with pytest.raises(TrajectoryFileError, match="path"):
        Trajectory.load(_pickled(tmp_path))
    assert calls == []
