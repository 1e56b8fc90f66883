r"""The IK problem: joint-limit data of a robot and the pose error of one target.

**Pose error.** With the tool pose ``M = (R, p)`` and the target ``T_d = (R_d, p_d)``:

* all six rows: ``e = log6(M⁻¹ T_d) = [ρ; ω]`` in the tool frame, with the
  tool-frame (``LOCAL``) Jacobian. ``ω`` is the rotation vector of ``Rᵀ R_d``
  (its norm the geodesic angle); ``ρ = V(ω)⁻¹ t`` differs from the position
  error ``t = Rᵀ (p_d − p)``, so convergence is declared only once ``‖t‖`` itself
  is within the tolerance.
* a subset of rows (``mask``, ``position_only``, ``robot.task_rows``):
  ``e = [p_d − p; log3(R_d Rᵀ)]`` in the base frame, with the base-frame
  (``LOCAL_WORLD_ALIGNED``) Jacobian, both restricted to the rows: ``ė = −J q̇``
  to first order.

**Limits.** Limited joints are clipped on every iterate; revolute joints whose
range spans 2π or more are *wrapped* (shifted by whole turns, the same pose)
instead; unlimited revolute joints are kept in [−π, π].
"""

from __future__ import annotations

import math
import weakref
from dataclasses import dataclass
from operator import sub
from typing import Any, NamedTuple

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from .damping import unit
from .nearest import near_constants

Array = NDArray[np.float64]

TWO_PI = 2.0 * math.pi
#: a limited revolute joint whose range leaves a gap below this [rad] to a full
#: turn may jump across that gap once per stalled attempt (see attempt.py)
JUMP_GAP = 1.0
FULL_ROWS = (0, 1, 2, 3, 4, 5)
_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
_LOCAL = pin.ReferenceFrame.LOCAL


def as_matrix(J: Array) -> Array:
    """Return a pinocchio Jacobian as (6, n): pinocchio returns (6,) for n = 1."""
    return J if J.ndim == 2 else J.reshape(6, 1)


def _frozen(a: Array) -> Array:
    a = np.array(a, dtype=float)
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class Joints:
    """Joint-limit data of one robot's Newton loop (read-only).

    Attributes:
        n: number of joints.
        lo, hi: (n,) projection bounds (``qlim``; ±π on unlimited revolute joints).
        wrap: (n,) True on revolute joints whose range spans ≥ 2π (wrapped).
        lo_l, hi_l: ``lo``, ``hi`` as lists of floats.
        clip_j: indices of the joints clipped inside the loop (limited, not wrapped).
        clo, chi: (n,) clip bounds (±inf on joints not clipped).
        clo_l, chi_l: ``clo``, ``chi`` as lists of floats.
        jump_j: clipped revolute joints whose range is within ``JUMP_GAP`` of 2π.
        bounce_j: clipped joints with both bounds finite (a stall may bounce
            them off a bound, see attempt.py).
        wrap_j: indices of the wrapped joints.
        has_wrap: any joint wrapped.
        s_lo, s_span: (n,) ``robot.sampling_bounds()`` as low end and width.
        default_q: (n,) the robot's default configuration.
        form: (identity of the damped Gram matrix, square Jacobian without
            clipped joints, one joint, joint-space Gram ``JᵀJ`` (n ≤ 6)): the
            kernel's per-robot constants.
    """

    n: int
    lo: Array
    hi: Array
    wrap: Array
    lo_l: list[float]
    hi_l: list[float]
    clip_j: tuple[int, ...]
    clo: Array
    chi: Array
    clo_l: list[float]
    chi_l: list[float]
    jump_j: tuple[int, ...]
    bounce_j: tuple[int, ...]
    wrap_j: tuple[int, ...]
    has_wrap: bool
    s_lo: Array
    s_span: Array
    default_q: Array
    form: tuple[Array, bool, bool, bool]

    @classmethod
    def of(cls, robot: Any) -> Joints:
        """Build the joint data of ``robot`` from its model's current limits."""
        model = robot.model
        lo = np.array(model.lowerPositionLimit, dtype=float)
        hi = np.array(model.upperPositionLimit, dtype=float)
        revolute = np.array([t == "revolute" for t in robot.joint_types], dtype=bool)
        unl = revolute & ~np.isfinite(hi - lo)
        lo = np.where(unl, -math.pi, lo)
        hi = np.where(unl, math.pi, hi)
        wrap = revolute & (hi - lo >= TWO_PI - 1e-12)
        limited = ~wrap & (np.isfinite(lo) | np.isfinite(hi))
        clip_j = tuple(int(j) for j in np.flatnonzero(limited))
        clo = np.where(limited, lo, -math.inf)
        chi = np.where(limited, hi, math.inf)
        span = hi - lo
        jump_j = tuple(
            j for j in clip_j if revolute[j] and span[j] >= TWO_PI - JUMP_GAP
        )
        s_lo, s_hi = robot.sampling_bounds()
        n = int(robot.n)
        return cls(
            n=n,
            lo=_frozen(lo),
            hi=_frozen(hi),
            wrap=_frozen(wrap).astype(bool),
            lo_l=lo.tolist(),
            hi_l=hi.tolist(),
            clip_j=clip_j,
            clo=_frozen(clo),
            chi=_frozen(chi),
            clo_l=clo.tolist(),
            chi_l=chi.tolist(),
            jump_j=jump_j,
            bounce_j=tuple(j for j in clip_j if math.isfinite(span[j])),
            wrap_j=tuple(int(j) for j in np.flatnonzero(wrap)),
            has_wrap=bool(wrap.any()),
            s_lo=_frozen(s_lo),
            s_span=_frozen(s_hi - s_lo),
            default_q=_frozen(robot.default_q),
            form=(unit(min(n, 6)), n == 6 and not clip_j, n == 1, n <= 6),
        )

    def project(self, q: Array) -> bool:
        """Project q in place onto the limits; return True when it changed.

        Joints whose range spans 2π or more are shifted by whole turns; the
        others are clipped.
        """
        ql = q.tolist()
        # (one C-level pass over the bounds: the usual case, q inside)
        if min(map(sub, ql, self.lo_l)) >= 0.0 and max(map(sub, ql, self.hi_l)) <= 0.0:
            return False
        lo, hi = self.lo, self.hi
        w = ((q < lo) | (q > hi)) & self.wrap
        if w.any():
            turns = np.where(
                q > hi, -np.ceil((q - hi) / TWO_PI), np.ceil((lo - q) / TWO_PI)
            )
            q[w] += TWO_PI * turns[w]
        np.minimum(np.maximum(q, lo, out=q), hi, out=q)
        return True

    def nearest_turns(self, q: Array, ref: Array) -> bool:
        """Shift the wrapped joints of q (in place) to the turn nearest ``ref``.

        Each wrapped joint becomes the representative ``q_i + 2πk`` (k integer)
        inside ``[lo_i, hi_i]`` nearest ``ref_i``. Returns True when q changed.
        """
        moved = False
        if not self.has_wrap:
            return moved
        ql, rl = q.tolist(), ref.tolist()
        for j in self.wrap_j:
            x, r = ql[j], rl[j]
            if abs(x - r) <= math.pi:
                continue
            x += TWO_PI * round((r - x) / TWO_PI)
            if x > self.hi_l[j]:
                x -= TWO_PI
            elif x < self.lo_l[j]:
                x += TWO_PI
            if self.lo_l[j] <= x <= self.hi_l[j] and abs(x - r) < abs(ql[j] - r):
                q[j] = x
                moved = True
        return moved


# Joint data per robot, rebuilt when the model or its limits change (weak keys:
# nothing is kept alive; the values are read-only, so threads may share them).
_CACHE: weakref.WeakKeyDictionary[Any, tuple[Any, Any, bytes, Joints, Any]] = (
    weakref.WeakKeyDictionary()
)


def joints_of(robot: Any) -> tuple[Joints, Any]:
    """Return the (cached) :class:`Joints` of ``robot`` and its closed-form data.

    The second item is :func:`planner.ik.nearest.near_constants` of the robot
    (None without such a structure). Both are rebuilt when the model, its
    limits or the DH table (``robot.links``) change.
    """
    model = robot.model
    links = getattr(robot, "links", None)
    key = model.lowerPositionLimit.tobytes() + model.upperPositionLimit.tobytes()
    try:
        hit = _CACHE.get(robot)
    except TypeError:  # not weakly referenceable or not hashable: no cache
        return Joints.of(robot), near_constants(robot)
    if hit is not None and hit[0] is model and hit[1] is links and hit[2] == key:
        return hit[3], hit[4]
    info, near = Joints.of(robot), near_constants(robot)
    _CACHE[robot] = (model, links, key, info, near)
    return info, near


class Evaluation(NamedTuple):
    """Task error and Jacobian at one iterate.

    Attributes:
        e: (m,) task error.
        J: (m, n) task Jacobian.
        pe2: squared position-row norm of e.
        re2: squared rotation-row norm of e.
        t2: squared position error itself (``‖t‖²``; equals pe2 on masked rows).
    """

    e: Array
    J: Array
    pe2: float
    re2: float
    t2: float


_FULL_INDEX = (np.arange(6), [0, 1, 2], [3, 4, 5])


def _row_index(rows: tuple[int, ...]) -> tuple[Array, list[int], list[int]]:
    """Return (rows as an index array, positions of the linear rows, of the angular)."""
    pos = [i for i, r in enumerate(rows) if r < 3]
    rot = [i for i, r in enumerate(rows) if r >= 3]
    return np.array(rows, dtype=np.intp), pos, rot


class Problem:
    """One IK call's target, pinocchio model/data, task rows and joint data.

    Args:
        robot: the :class:`robots.Robot`.
        data: the pinocchio Data to use (``robot.data``, taken once per call).
        T: (4, 4) validated target ``T_world_tool``.
        rows: task rows (indices into ``[x, y, z, rx, ry, rz]``).
        joints: the robot's :class:`Joints`.
    """

    __slots__ = (
        "model",
        "data",
        "fid",
        "T",
        "p_t",
        "R_t",
        "_Td",
        "rows",
        "pos_rows",
        "rot_rows",
        "full",
        "joints",
    )

    def __init__(
        self, robot: Any, data: Any, T: Array, rows: tuple[int, ...], joints: Joints
    ) -> None:
        self.model = robot.model
        self.data = data
        self.fid = robot.tool_frame_id
        self.T = T
        self._Td = None
        self.full = len(rows) == 6
        if self.full:
            self.rows, self.pos_rows, self.rot_rows = _FULL_INDEX
            self.p_t = self.R_t = None  # (made on first use: _target_parts)
        else:
            self.rows, self.pos_rows, self.rot_rows = _row_index(rows)
            self.p_t, self.R_t = T[:3, 3], T[:3, :3]
        self.joints = joints

    def _target_parts(self) -> tuple[Array, Array]:
        """Return the target's (3,) position and (3, 3) rotation (views of T)."""
        if self.p_t is None:
            self.p_t, self.R_t = self.T[:3, 3], self.T[:3, :3]
        return self.p_t, self.R_t

    def target_se3(self) -> Any:
        """Return the target as a pinocchio SE3 (made on first use)."""
        if self._Td is None:
            self._Td = pin.SE3(self.T)
        return self._Td

    def evaluate(self, q: Array) -> Evaluation:
        """Return the task error and Jacobian at q (module docstring)."""
        model, data, fid = self.model, self.data, self.fid
        if self.full:
            pin.computeJointJacobians(model, data, q)
            X = pin.updateFramePlacement(model, data, fid).actInv(self.target_se3())
            J = as_matrix(pin.getFrameJacobian(model, data, fid, _LOCAL))
            e = pin.log6(X).vector
            pe2 = float(e[:3] @ e[:3])
            t = X.translation
            return Evaluation(e, J, pe2, float(e[3:] @ e[3:]), float(t @ t))
        J = as_matrix(pin.computeFrameJacobian(model, data, q, fid, _LWA))
        e, pe2, re2 = self._world_error(pin.updateFramePlacement(model, data, fid))
        return Evaluation(e, J[self.rows], pe2, re2, pe2)

    def _world_error(self, M: Any) -> tuple[Array, float, float]:
        """Return the base-frame task error rows of the tool pose M and its norms²."""
        p_t, R_t = self._target_parts()
        e6 = np.concatenate([p_t - M.translation, pin.log3(R_t @ M.rotation.T)])
        e = e6[self.rows]
        ep, er = e[self.pos_rows], e[self.rot_rows]
        return e, float(ep @ ep), float(er @ er)

    def fk_errors(self, q: Array) -> tuple[float, float, Array]:
        """Return (position error [m], rotation error [rad], task J) of fk(q).

        The errors are the base-frame ``‖p_d − p‖`` and ``‖log3(R_d Rᵀ)‖`` over
        the task rows; J is the base-frame task Jacobian (its σ_min is the tool
        frame's: the two differ by a rotation).
        """
        J = as_matrix(
            pin.computeFrameJacobian(self.model, self.data, q, self.fid, _LWA)
        )
        M = pin.updateFramePlacement(self.model, self.data, self.fid)
        _, pe2, re2 = self._world_error(M)
        return math.sqrt(pe2), math.sqrt(re2), J[self.rows]

    def score(self, q: Array, w_rot: float) -> float:
        """Return the start score ``‖e_p‖² + w_rot θ²`` of q (one FK, no Jacobian).

        θ is the rotation angle between the tool and the target, from the trace
        ``tr(R_dᵀ R) = 1 + 2 cos θ`` (cheaper than the logarithm); on masked rows
        the task-row error is used instead.
        """
        pin.forwardKinematics(self.model, self.data, q)
        M = pin.updateFramePlacement(self.model, self.data, self.fid)
        if not self.full:
            _, pe2, re2 = self._world_error(M)
            return pe2 + w_rot * re2
        p_t, R_t = self._target_parts()
        dp = p_t - M.translation
        ct = 0.5 * (float(np.vdot(R_t, M.rotation)) - 1.0)
        th = math.acos(1.0 if ct > 1.0 else -1.0 if ct < -1.0 else ct)
        return float(dp @ dp) + w_rot * th * th
