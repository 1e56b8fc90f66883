r"""Inverse kinematics: damped least squares on the pose error, with singularity checks.

:func:`ik` solves ``fk(q) = target`` for a :class:`robots.Robot` by Newton steps
on the pose error, damped near singularities, with joint limits enforced on every
iterate and seeded random restarts. :func:`ik_step` is one QP differential-IK step
(tool twist tracking under hard joint position and velocity limits).

Conventions: SI units and radians; poses are 4x4 ``T_world_tool``; Jacobians are
the robot's 6xn geometric Jacobian ``[linear; angular]`` in the world/base frame at
the tool point.

**Pose error.** With the current tool pose ``(R, p)`` and the target ``(R_d, p_d)``
the error is ``e = [p_d − p; log3(R_d Rᵀ)]`` (6,) in the base frame: the position
difference [m] and the rotation vector [rad] of the rotation ``R_d Rᵀ`` that takes
the tool orientation to the target's (pinocchio's SO(3) logarithm ``pin.log3``).
It is the log of the pose error on ℝ³ × SO(3), which matches the base-frame
``[v; ω]`` Jacobian rows: ``ė = −J q̇`` to first order. ``pos_error = ‖e_p‖`` and
``rot_error = ‖e_ω‖`` (the geodesic angle) over the task rows.

**Damping policies** (``damping=``), each a step ``Δq = Jᵀ (J Jᵀ + λ² I)⁻¹ e``
(or the equivalent ``(JᵀJ + λ² I)⁻¹ Jᵀ e`` when n ≤ rows):

* ``"error"`` (default; Sugihara 2011, Levenberg–Marquardt): ``λ² = c eᵀe + w``
  with ``c = error_gain`` (0.05; Sugihara's ``½`` damps the first steps from a
  far start more than needed: ``benchmarks/bench_ik.py`` needs a third fewer
  iterations with 0.05, at the same or higher success) and a small ``w``
  (``min_damping``): large errors get short steps, small errors Gauss–Newton
  steps; it is also never singular since ``λ² ≥ w > 0``.
* ``"adaptive"`` (Nakamura–Hanafusa 1986, Chiaverini 1997):
  ``λ² = λ_max² (1 − (σ_min/ε)²)`` for ``σ_min < ε`` and 0 otherwise — undamped
  Newton away from singularities, damping growing smoothly as σ_min falls.
* ``"fixed"``: constant ``λ = lam``.
* ``"selective"`` (Buss & Kim 2005, SDLS): per-singular-direction clamping of the
  joint change, from a full SVD each iteration.

Every step is capped to ``max_step`` rad (∞-norm), and every iterate is projected
onto the joint limits (clipped; revolute joints whose range spans at least 2π are
wrapped by multiples of 2π instead). ``benchmarks/bench_ik.py`` compares the
policies; ``"error"`` is the default because it earns it there (highest success,
fastest) — ``"adaptive"`` is a close second away from singularities.
"""

from __future__ import annotations

import math
import time
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from operator import sub as _sub
from typing import Any, Literal

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray
from scipy.linalg import lapack

from robots.errors import InvalidArgument
from robots.validation import as_scalar, as_transform, as_vector

from ._analytic import nearest_branch as _nearest_branch
from ._analytic import seed_rows as _seed_rows
from .errors import PlanningError

Array = NDArray[np.float64]
Damping = Literal["error", "adaptive", "fixed", "selective"]

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
_LOCAL = pin.ReferenceFrame.LOCAL
_SE3 = pin.SE3
_log6 = pin.log6
_computeJointJacobians = pin.computeJointJacobians
_getFrameJacobian = pin.getFrameJacobian
_TWO_PI = 2.0 * math.pi
_POLICIES = ("error", "adaptive", "fixed", "selective")
_dposv = lapack.dposv
_dsyev = lapack.dsyev
_dgesv = lapack.dgesv
_computeFrameJacobian = pin.computeFrameJacobian
_updateFramePlacement = pin.updateFramePlacement
_fk = pin.forwardKinematics
_log3 = pin.log3
_vdot = np.vdot
_ndarray = np.ndarray
_f64 = np.dtype(np.float64)
_LAST_ROW = np.array([0.0, 0.0, 0.0, 1.0])
_new = object.__new__


@dataclass(frozen=True)
class IKResult:
    """Outcome of :func:`ik`.

    Attributes:
        q: (n,) joint configuration [rad or m]; always within ``robot.qlim``. On
            failure, the best configuration found (smallest weighted error).
        success: True only if the pose error of ``fk(q)`` (recomputed for the
            returned ``q``) is within ``tol_pos`` and ``tol_rot``.
        iterations: Newton iterations over all attempts.
        pos_error: ``‖p_d − p(q)‖`` over the task's linear rows [m].
        rot_error: rotation angle between target and ``fk(q)`` over the task's
            angular rows [rad].
        sigma_min: smallest σ_min of the task Jacobian met along the attempt that
            produced ``q`` (units mix m and rad, like J's). On the default path
            (six rows, ``"error"`` damping) it is the smaller of σ_min at the
            attempt's start and at the returned ``q`` (an eigenvalue solve per
            iterate would cost a third of each step), and it is *lazy*: the
            solver keeps those (at most two) Jacobians and the value is computed
            on the first access of ``sigma_min`` (then stored; it is the same
            number an eager computation gives, the smallest eigenvalue of the
            Gram matrix ``J Jᵀ`` or ``Jᵀ J``, square-rooted). The other policies
            track every iterate (eagerly).
        message: what happened ("converged ...", or why it failed, e.g. the
            distance beyond the arm's reach).
        attempts: number of starts used (1 + restarts used).
        elapsed: wall time of the call [s].
    """

    q: Array
    success: bool
    iterations: int
    pos_error: float
    rot_error: float
    sigma_min: float
    message: str
    attempts: int = 1
    elapsed: float = 0.0

    def __getattr__(self, name: str) -> Any:
        # only reached when ``name`` is not in the instance dict: the lazy
        # sigma_min of the fast path (the Jacobians it is the minimum over)
        if name == "sigma_min":
            d = self.__dict__
            src = d.get("_sigma_src")
            if src is not None:
                value = _sigma_min_of(src[1], src[0])
                d["sigma_min"] = value
                d["_sigma_src"] = None
                return value
        raise AttributeError(
            f"{type(self).__name__!r} object has no attribute {name!r}"
        )


# --------------------------------------------------------------- pure helpers
def dls_step(J: Any, e: Any, lam: float) -> Array:
    r"""Return the damped-least-squares step ``Jᵀ (J Jᵀ + λ² I)⁻¹ e``.

    .. math:: \Delta q = \arg\min_x \|J x - e\|^2 + \lambda^2 \|x\|^2

    Its norm is at most ``‖e‖ / (2λ)`` for ``λ > 0`` whatever the rank of J, so it
    is bounded and finite at a singularity. With ``λ = 0`` it is the minimum-norm
    least-squares step ``J⁺ e`` (pseudo-inverse).

    Args:
        J: (m, n) Jacobian (rows are task coordinates, e.g. ``[v; ω]``).
        e: (m,) task error (same rows as J).
        lam: damping factor λ ≥ 0 (same units as J's singular values).

    Returns:
        (n,) joint step.

    Raises:
        InvalidArgument: J not 2-D, e of the wrong length, NaN/inf, or λ < 0.
    """
    J = np.asarray(J, dtype=float)
    if J.ndim != 2 or not np.isfinite(J).all():
        raise InvalidArgument(
            f"J must be a finite 2-D array (m, n), got shape {J.shape}", argument="J"
        )
    e = as_vector(e, J.shape[0], "e")
    lam = as_scalar(lam, "lam", nonnegative=True)
    if lam == 0.0:
        return np.linalg.pinv(J) @ e
    m, n = J.shape
    if n <= m:
        A = J.T @ J + lam * lam * np.eye(n)
        return np.linalg.solve(A, J.T @ e)
    A = J @ J.T + lam * lam * np.eye(m)
    return J.T @ np.linalg.solve(A, e)


def adaptive_damping(
    sigma: float, threshold: float = 0.05, lam_max: float = 0.1
) -> float:
    r"""Return the damping λ of Nakamura–Hanafusa / Chiaverini for a given σ_min.

    .. math::
        \lambda^2 = \begin{cases} 0 & \sigma \ge \varepsilon \\
        \lambda_{max}^2 \left(1 - (\sigma/\varepsilon)^2\right) & \sigma < \varepsilon
        \end{cases}

    λ is continuous in σ, zero far from singularities and ``lam_max`` at one.

    Args:
        sigma: smallest singular value of the Jacobian (≥ 0).
        threshold: ε, the σ_min below which damping starts (> 0).
        lam_max: λ at σ = 0 (≥ 0).

    Returns:
        λ (≥ 0).

    Raises:
        InvalidArgument: negative or non-finite arguments.
    """
    sigma = as_scalar(sigma, "sigma", nonnegative=True)
    threshold = as_scalar(threshold, "threshold", positive=True)
    lam_max = as_scalar(lam_max, "lam_max", nonnegative=True)
    if sigma >= threshold:
        return 0.0
    r = sigma / threshold
    return lam_max * math.sqrt(1.0 - r * r)


def sdls_step(J: Any, e: Any, gamma_max: float = math.pi / 4) -> Array:
    """Return the selectively damped least-squares step of Buss & Kim (2005).

    Each singular direction's joint change is clamped to
    ``γ_i = min(1, N_i / M_i) γ_max`` (∞-norm), where ``N_i`` is the size of the
    left singular vector's position and orientation blocks and ``M_i`` the joint
    motion it needs per unit of that; the sum is clamped to ``γ_max``.

    Args:
        J: (6, n) Jacobian ``[linear; angular]`` (or (m, n) for masked tasks:
            then each row counts as its own block).
        e: (m,) task error.
        gamma_max: largest joint change per step [rad].

    Returns:
        (n,) joint step with ``max |Δq_j| ≤ gamma_max``.
    """
    J = np.asarray(J, dtype=float)
    e = np.asarray(e, dtype=float)
    U, s, Vt = np.linalg.svd(J, full_matrices=False)
    if J.shape[0] == 6:
        col = np.linalg.norm(J[:3], axis=0) + np.linalg.norm(J[3:], axis=0)
        Nrow = np.linalg.norm(U[:3], axis=0) + np.linalg.norm(U[3:], axis=0)
    else:
        col = np.abs(J).sum(axis=0)
        Nrow = np.abs(U).sum(axis=0)
    dq = np.zeros(J.shape[1])
    tiny = 1e-12 * max(1.0, float(s[0]) if s.size else 1.0)
    for i in range(s.size):
        if s[i] <= tiny:
            continue
        v = Vt[i]
        alpha = float(U[:, i] @ e)
        Mi = float(np.abs(v) @ col) / s[i]
        gamma = min(1.0, Nrow[i] / Mi) * gamma_max if Mi > 0 else gamma_max
        phi = (alpha / s[i]) * v
        big = float(np.abs(phi).max())
        if big > gamma:
            phi *= gamma / big
        dq += phi
    big = float(np.abs(dq).max()) if dq.size else 0.0
    if big > gamma_max:
        dq *= gamma_max / big
    return dq


# ---------------------------------------------------------------- internals
def _fast_transform(T: Any, name: str) -> Array:
    """Return T when it is a valid float64 4x4 rigid transform (cheap check).

    Anything else goes through :func:`robots.validation.as_transform`, which
    raises the documented error (or accepts it, e.g. a nested list). The checks
    are the same: last row (0, 0, 0, 1), rotation orthonormal with det +1 (1e-6).
    """
    if type(T) is _ndarray and T.dtype is _f64 and T.shape == (4, 4):
        (a, b, c, x), (d, e, f, y), (g, h, i, z), last = T.tolist()
        tol = 1e-6
        if (
            math.isfinite(a + b + c + d + e + f + g + h + i + x + y + z)
            and abs(last[0]) <= tol
            and abs(last[1]) <= tol
            and abs(last[2]) <= tol
            and abs(last[3] - 1.0) <= tol
            and abs(a * a + d * d + g * g - 1.0) <= tol
            and abs(b * b + e * e + h * h - 1.0) <= tol
            and abs(c * c + f * f + i * i - 1.0) <= tol
            and abs(a * b + d * e + g * h) <= tol
            and abs(a * c + d * f + g * i) <= tol
            and abs(b * c + e * f + h * i) <= tol
            and a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g) > 0
        ):
            return T
    return as_transform(T, name)


class _Joints:
    """Per-robot joint data of the Newton loop, cached while the limits hold."""

    __slots__ = ("lo", "hi", "wrap", "clip_idx", "key")

    def __init__(self, robot: Any, lo: Array, hi: Array) -> None:
        self.key = (lo.tobytes(), hi.tobytes())
        revolute = np.array([t == "revolute" for t in robot.joint_types])
        span = hi - lo
        # unlimited revolute joints are kept in [-π, π]
        unl = revolute & ~np.isfinite(span)
        self.lo = np.where(unl, -math.pi, lo)
        self.hi = np.where(unl, math.pi, hi)
        self.wrap = revolute & (self.hi - self.lo >= _TWO_PI - 1e-12)
        limited = ~self.wrap & (np.isfinite(self.lo) | np.isfinite(self.hi))
        self.clip_idx = np.flatnonzero(limited) if limited.any() else None


_JOINT_CACHE: dict[int, tuple[Any, _Joints]] = {}


def _joints(robot: Any) -> _Joints:
    model = robot.model
    lo = model.lowerPositionLimit
    hi = model.upperPositionLimit
    hit = _JOINT_CACHE.get(id(model))
    if hit is not None and hit[0] is model:
        info = hit[1]
        if info.key == (lo.tobytes(), hi.tobytes()):
            return info
    info = _Joints(robot, np.array(lo, dtype=float), np.array(hi, dtype=float))
    if len(_JOINT_CACHE) > 64:
        _JOINT_CACHE.clear()
    _JOINT_CACHE[id(model)] = (model, info)
    return info


class _Problem:
    """Everything the Newton loop needs, validated once (internal)."""

    __slots__ = (
        "model",
        "data",
        "fid",
        "n",
        "p_t",
        "R_t",
        "rows",
        "pos_rows",
        "rot_rows",
        "k",
        "lo",
        "hi",
        "wrap",
        "clip_idx",
        "clip_lo",
        "clip_hi",
        "joint_form",
        "eye",
    )

    def __init__(self, robot: Any, T: Array, rows: tuple[int, ...]) -> None:
        self.model = robot.model
        self.data = robot.data
        self.fid = robot.tool_frame_id
        self.n = n = robot.n
        self.p_t = np.ascontiguousarray(T[:3, 3])
        self.R_t = np.ascontiguousarray(T[:3, :3])
        if len(rows) == 6:
            self.rows = None
            self.pos_rows = self.rot_rows = None
        else:
            self.rows = np.array(rows, dtype=np.intp)
            self.pos_rows = [i for i, r in enumerate(rows) if r < 3]
            self.rot_rows = [i for i, r in enumerate(rows) if r >= 3]
        self.k = k = len(rows)
        info = _joints(robot)
        self.lo, self.hi, self.wrap = info.lo, info.hi, info.wrap
        self.clip_idx = info.clip_idx
        if info.clip_idx is not None:
            self.clip_lo = info.lo[info.clip_idx]
            self.clip_hi = info.hi[info.clip_idx]
        self.joint_form = n <= k
        self.eye = _EYE[n] if self.joint_form else _EYE[k]

    def clip(self, q: Array) -> None:
        """Clip the limited joints of q in place (inside the loop)."""
        idx = self.clip_idx
        if idx is not None:
            q[idx] = np.minimum(np.maximum(q[idx], self.clip_lo), self.clip_hi)

    def project(self, q: Array) -> bool:
        """Project q in place onto the limits (wrap full-turn joints, clip others).

        Joints whose range spans 2π or more are shifted by whole turns (the same
        pose); the others are clipped. Returns True when q was changed.
        """
        lo, hi = self.lo, self.hi
        over = np.maximum(lo - q, q - hi)
        if not over.max() > 0.0:
            return False
        w = (over > 0.0) & self.wrap
        if w.any():
            turns = np.where(
                q > hi, -np.ceil((q - hi) / _TWO_PI), np.ceil((lo - q) / _TWO_PI)
            )
            q[w] += _TWO_PI * turns[w]
        np.minimum(np.maximum(q, lo, out=q), hi, out=q)
        return True

    def error(self, q: Array) -> tuple[Array, Array]:
        """Return (task error (k,), task Jacobian (k, n)) at q."""
        J = _computeFrameJacobian(self.model, self.data, q, self.fid, _LWA)
        M = _updateFramePlacement(self.model, self.data, self.fid)
        e = np.empty(6)
        e[:3] = self.p_t - M.translation
        e[3:] = _log3(self.R_t @ M.rotation.T)
        if self.rows is not None:
            return e[self.rows], J[self.rows]
        return e, J

    def norms(self, e: Array) -> tuple[float, float]:
        """Return (position error [m], rotation error [rad]) of a task error."""
        if self.rows is None:
            return math.sqrt(e[:3].dot(e[:3])), math.sqrt(e[3:].dot(e[3:]))
        ep = e[self.pos_rows]
        er = e[self.rot_rows]
        return math.sqrt(ep.dot(ep)), math.sqrt(er.dot(er))


_EYE = [np.eye(i) for i in range(64)]


def _sigma_min_gram(G: Array) -> float:
    w = _dsyev(G, compute_v=0)[0]
    s2 = float(w[0])
    return math.sqrt(s2) if s2 > 0.0 else 0.0


def _newton(
    P: _Problem,
    q: Array,
    max_iter: int,
    tol_pos: float,
    tol_rot: float,
    policy: str,
    lam: float,
    threshold: float,
    min_damping: float,
    max_step: float,
    deadline: float,
    error_gain: float = 0.5,
) -> tuple[Array, int, float, float, float, bool, bool]:
    """Run one Newton attempt from q. Returns (q, it, pe, re, smin, ok, moved).

    ``moved`` says whether q was changed after its last FK evaluation (then the
    errors must be recomputed for the returned q).

    Inside the loop only the limited joints are clipped; full-turn joints are
    wrapped by the caller's final projection (FK is 2π-periodic in them).
    """
    q = q.copy()
    P.project(q)
    # with "error" damping ‖Δq‖ ≤ ‖e‖ / (2λ) ≤ 1 / (2√c): no cap needed below it
    check_step = policy != "error" or max_step < 0.5 / math.sqrt(error_gain)
    tp2 = tol_pos * tol_pos
    tr2 = tol_rot * tol_rot
    joint_form = P.joint_form
    eye = P.eye
    smin_seen = math.inf
    full = P.rows is None
    lam2_fixed = lam * lam
    it = 0
    prev = math.inf
    stall = 0
    while True:
        e, J = P.error(q)
        if full:
            pe2 = e[0] * e[0] + e[1] * e[1] + e[2] * e[2]
            re2 = e[3] * e[3] + e[4] * e[4] + e[5] * e[5]
        else:
            pe, re = P.norms(e)
            pe2, re2 = pe * pe, re * re
        G = J.T @ J if joint_form else J @ J.T
        smin = _sigma_min_gram(G)
        if smin < smin_seen:
            smin_seen = smin
        if pe2 <= tp2 and re2 <= tr2:
            moved = P.project(q)
            return q, it, math.sqrt(pe2), math.sqrt(re2), smin_seen, True, moved
        if it >= max_iter or (it & 7 == 7 and time.perf_counter() > deadline):
            break
        E = pe2 + re2
        # give up early on an attempt that has stopped improving (local minimum
        # or pinned at a limit): a restart is cheaper than more iterations
        if E > 0.999 * prev:
            stall += 1
            if stall >= 4:
                break
        else:
            stall = 0
        prev = E
        it += 1
        if policy == "selective":
            dq = sdls_step(J, e, max_step)
        else:
            if policy == "error":
                lam2 = error_gain * E + min_damping
            elif policy == "adaptive":
                if smin >= threshold:
                    lam2 = 0.0
                else:
                    r = smin / threshold
                    lam2 = lam2_fixed * (1.0 - r * r)
                lam2 += 1e-12
            else:
                lam2 = lam2_fixed + 1e-12
            A = G + lam2 * eye
            if joint_form:
                _, dq, info = _dposv(A, J.T @ e)
            else:
                _, x, info = _dposv(A, e)
                dq = J.T @ x
            if info != 0:  # numerically not PD: fall back to the pseudo-inverse
                dq = np.linalg.lstsq(J, e, rcond=1e-10)[0]
            # with "error" damping ‖Δq‖ ≤ ‖e‖ / (2λ) ≤ 1/√2: no cap needed
            if check_step:
                big = float(np.abs(dq).max())
                if big > max_step:
                    dq *= max_step / big
            if not math.isfinite(dq.dot(dq)):
                break
        q += dq
        P.clip(q)
    pe, re = P.norms(e)
    return q, it, pe, re, smin_seen, False, True


class _Fast:
    """Per-robot data of the fast path (six task rows, ``"error"`` damping).

    Cached per robot while its joint limits are unchanged: the model, the
    projection bounds of :class:`_Problem` (``lo``, ``hi``, ``wrap``), the clip
    bounds of the Newton loop (±inf on full-turn joints, which are wrapped at
    the end instead), and a preallocated Gram matrix.
    """

    __slots__ = (
        "model",
        "data",
        "fid",
        "n",
        "shape",
        "lo",
        "hi",
        "wrap",
        "lo_l",
        "hi_l",
        "clo",
        "chi",
        "clo_l",
        "chi_l",
        "clip_j",
        "A",
        "diag",
        "joint_form",
        "analytic",
        "has_wrap",
        "s_lo",
        "s_span",
        "jump_j",
        "e",
        "ep",
        "er",
        "key",
    )

    def __init__(self, robot: Any, key: bytes) -> None:
        self.key = key
        self.model = robot.model
        self.data = robot.data
        self.fid = robot.tool_frame_id
        self.n = n = robot.n
        self.shape = (n,)
        info = _joints(robot)
        self.lo, self.hi, self.wrap = info.lo, info.hi, info.wrap
        self.lo_l, self.hi_l = info.lo.tolist(), info.hi.tolist()
        self.clip_j = [] if info.clip_idx is None else info.clip_idx.tolist()
        limited = np.zeros(n, dtype=bool)
        limited[self.clip_j] = True
        self.clo = np.where(limited, info.lo, -math.inf)
        self.chi = np.where(limited, info.hi, math.inf)
        self.clo_l, self.chi_l = self.clo.tolist(), self.chi.tolist()
        self.joint_form = n <= 6
        m = min(n, 6)
        self.A = np.empty((m, m))
        self.diag = self.A.reshape(-1)[:: m + 1]
        self.analytic = robot.structure in ("elbow_spherical_wrist", "ur")
        self.has_wrap = bool(self.wrap.any())
        slo, shi = robot.sampling_bounds()
        self.s_lo, self.s_span = slo, shi - slo
        span = info.hi - info.lo
        self.jump_j = [
            j
            for j in self.clip_j
            if robot.joint_types[j] == "revolute" and span[j] >= _TWO_PI - _JUMP_GAP
        ]
        self.e = np.empty(6)
        self.ep = self.e[:3]
        self.er = self.e[3:]

    def project(self, q: Array) -> bool:
        """Project q in place onto the limits (as :meth:`_Problem.project`)."""
        for x, a, b in zip(q.tolist(), self.lo_l, self.hi_l, strict=True):
            if x < a or x > b:
                break
        else:
            return False
        lo, hi = self.lo, self.hi
        over = np.maximum(lo - q, q - hi)
        w = (over > 0.0) & self.wrap
        if w.any():
            turns = np.where(
                q > hi, -np.ceil((q - hi) / _TWO_PI), np.ceil((lo - q) / _TWO_PI)
            )
            q[w] += _TWO_PI * turns[w]
        np.minimum(np.maximum(q, lo, out=q), hi, out=q)
        return True

    def error(self, q: Array, p_t: Array, R_t: Array) -> tuple[float, float, Array]:
        """Return (position error [m], rotation error [rad], J (6, n)) at q."""
        J = _computeFrameJacobian(self.model, self.data, q, self.fid, _LWA)
        M = _updateFramePlacement(self.model, self.data, self.fid)
        ep = p_t - M.translation
        er = _log3(R_t.dot(M.rotation.T))
        return math.sqrt(ep.dot(ep)), math.sqrt(er.dot(er)), J


_FAST_CACHE: dict[int, tuple[Any, _Fast]] = {}


def _fast(robot: Any) -> _Fast:
    model = robot.model
    key = model.lowerPositionLimit.tobytes() + model.upperPositionLimit.tobytes()
    hit = _FAST_CACHE.get(id(robot))
    if hit is not None and hit[0] is robot and hit[1].key == key:
        F = hit[1]
        if F.model is model:
            return F
    F = _Fast(robot, key)
    if len(_FAST_CACHE) > 64:
        _FAST_CACHE.clear()
    _FAST_CACHE[id(robot)] = (robot, F)
    return F


def _lm(
    F: _Fast,
    p_t: Array,
    R_t: Array,
    q: Array,
    max_iter: int,
    tp2: float,
    tr2: float,
    w: float,
    max_step: float,
    deadline: float,
    probe: float = math.inf,
    c_err: float = 0.05,
) -> tuple[Array, int, float, float, bool, float]:
    """Run one Levenberg–Marquardt attempt on all six rows (fast path).

    The iteration of :func:`_newton` with ``"error"`` damping
    (``λ² = c ‖e‖² + w``) and fewer array operations per step (preallocated
    Gram matrix, LAPACK ``dposv``/``dgesv`` called directly).
    Once ``‖e‖² < 1e-4`` a square Jacobian (no clipped joints) takes the
    Gauss–Newton step
    ``J⁻¹ e`` (the damping is negligible there), falling back to the damped
    step when it is not finite or longer than ``max_step``.

    Joint limits are an *active set*: a limited joint that sits at a bound and
    that the step pushes outward is frozen (its Jacobian column zeroed) and the
    step is re-solved on the free joints, so the attempt slides along the
    limits instead of stalling there.

    An attempt that stalls with a limited revolute joint of nearly a full turn
    (range > 2π − ``_JUMP_GAP``, e.g. the panda's joints 1, 3, 5, 7) pinned at
    a bound has most often been pulled there by the rotation error going the
    short way round, through the gap between the bounds, while the solution
    lies just beyond the gap. Once per attempt the highest such pinned joint
    then jumps to its other bound (counted as an iteration) and the attempt
    goes on; on fresh random panda targets this cut the failures with 10
    restarts from 16–21 to 4–7 per 10 000.

    Args:
        F: the per-robot model, buffers and clip bounds.
        p_t: (3,) target position [m].
        R_t: (3, 3) target rotation.
        q: (n,) start, inside the limits; updated in place.
        max_iter: iteration cap.
        tp2: squared position tolerance [m²].
        tr2: squared rotation tolerance [rad²].
        w: the constant of the damping (``min_damping``).
        max_step: cap of one joint step (∞-norm).
        deadline: ``time.perf_counter()`` value at which to stop.
        probe: give up at once (0 iterations) if the initial ``‖e‖²`` exceeds it.
        c_err: the factor ``c`` of the damping.

    Returns:
        (q, iterations, pos error, rot error, converged, Js): Js are the
        Jacobians whose smallest σ_min is the attempt's ``sigma_min`` — at the
        start and (if converged after some steps) at the end; empty for a
        rejected probe. q is inside the clip limits (full-turn joints are
        wrapped by the caller).
    """
    model, data, fid = F.model, F.data, F.fid
    n = F.n
    square = n == 6
    joint_form = n <= 6
    A, diag = F.A, F.diag
    clip_j = F.clip_j
    lo_l, hi_l = F.clo_l, F.chi_l
    ms2 = max_step * max_step
    it = 0
    prev = math.inf
    stall = 0
    jumped = False
    J0 = None
    Td = _SE3(R_t, p_t)
    while True:
        # tool-frame Jacobian and the error e = log6(M⁻¹ T_d) = [ρ; ω] in the
        # tool frame (ω is log3 of the rotation error; ρ = V(ω)⁻¹ t differs from
        # the position error t = Rᵀ(p_d − p), so success is declared only
        # after ‖t‖ itself is checked against the tolerance)
        _computeJointJacobians(model, data, q)
        X = _updateFramePlacement(model, data, fid).actInv(Td)
        J = _getFrameJacobian(model, data, fid, _LOCAL)
        if J0 is None:
            J0 = J
        e = _log6(X).vector
        a, b, c, x, y, z = e.tolist()
        pe2 = a * a + b * b + c * c
        re2 = x * x + y * y + z * z
        if pe2 <= tp2 and re2 <= tr2:
            # ρ = V(ω)⁻¹ t: the position error itself is ‖t‖ = ‖Rᵀ(p_d − p)‖
            a, b, c = X.translation.tolist()
            pe2 = a * a + b * b + c * c
            if pe2 <= tp2:
                Js = (J0,) if J is J0 else (J0, J)
                return q, it, math.sqrt(pe2), math.sqrt(re2), True, Js
        E = pe2 + re2
        if it == 0 and E > probe:
            return q, 0, math.sqrt(pe2), math.sqrt(re2), False, ()
        if it >= max_iter or (it & 7 == 7 and time.perf_counter() > deadline):
            break
        # an attempt that has stopped improving (a local minimum) ends early:
        # a restart is cheaper than more iterations
        if E > _STALL_RATIO * prev:
            stall += 1
            if stall >= _STALL_N:
                # a stall with a near-full-turn joint pinned at a bound is most
                # often the rotation error pulling that joint the short way
                # round, through the gap between its bounds: once per attempt,
                # the highest such joint jumps across the gap to its other
                # bound (a tool rotation of only the gap, 2π − range) and the
                # attempt goes on from there
                if jumped or not F.jump_j:
                    break
                jumped = True
                ql = q.tolist()
                for j in reversed(F.jump_j):
                    if ql[j] <= lo_l[j]:
                        x = hi_l[j]
                        break
                    if ql[j] >= hi_l[j]:
                        x = lo_l[j]
                        break
                else:
                    break
                q = q.copy()
                q[j] = x
                stall = 0
                prev = math.inf
                it += 1
                continue
        else:
            stall = 0
        prev = E
        lam2 = c_err * E + w
        frozen: list[int] = []
        dq = None
        if square and not clip_j and E < _GN_E and it:
            _, _, dq, info = _dgesv(J, e)
            if info != 0 or not float(dq.dot(dq)) <= ms2:
                dq = None
        if dq is None:
            for _ in range(3):
                if joint_form:
                    np.dot(J.T, J, out=A)
                    diag += lam2
                    _, dq, info = _dposv(A, J.T.dot(e))
                else:
                    np.dot(J, J.T, out=A)
                    diag += lam2
                    _, xs, info = _dposv(A, e)
                    dq = J.T.dot(xs)
                if info != 0:  # numerically not PD: fall back to the pseudo-inverse
                    dq = np.linalg.lstsq(J, e, rcond=1e-10)[0]
                s2 = float(dq.dot(dq))
                if not s2 <= ms2:
                    if not math.isfinite(s2):
                        dq = None
                        break
                    big = max(map(abs, dq.tolist()))
                    if big > max_step:
                        dq *= max_step / big
                if not clip_j:
                    break
                qn = q + dq
                nl = qn.tolist()
                # one pass over the bounds (C-level map): the usual case, a
                # step that stays inside the limits, needs no active-set work
                if min(map(_sub, nl, lo_l)) >= 0.0 and max(map(_sub, nl, hi_l)) <= 0.0:
                    break
                qn = None
                # clip in plain floats; a joint at a bound that the step
                # pushes outward joins the frozen set and the step is re-solved
                ql = q.tolist()
                push = []
                for j in clip_j:
                    x = nl[j]
                    if x < lo_l[j]:
                        if ql[j] <= lo_l[j]:
                            push.append(j)
                        nl[j] = lo_l[j]
                    elif x > hi_l[j]:
                        if ql[j] >= hi_l[j]:
                            push.append(j)
                        nl[j] = hi_l[j]
                if not push or len(frozen) + len(push) >= n:
                    break
                if not frozen:
                    J = J.copy()  # (the Jacobian itself is kept for σ_min)
                frozen += push
                for j in push:
                    J[:, j] = 0.0
            if dq is None:
                break
        it += 1
        if not clip_j:
            q += dq
        elif qn is not None:
            q = qn
        else:
            q = np.array(nl)
    return q, it, math.sqrt(pe2), math.sqrt(re2), False, (J0,)


def _sigma_min_of(Js: Sequence[Array], joint_form: bool) -> float:
    """Return the smallest σ_min over the Jacobians (from their Gram matrices).

    ``joint_form``: the Gram matrix is ``Jᵀ J`` (n ≤ rows) instead of ``J Jᵀ``;
    either way its smallest eigenvalue is σ_min² (the min(rows, n)-th).
    """
    # (an SVD of J, not the Gram matrix: σ_min stays accurate below √eps·σ_max;
    # this runs only on access or on failure)
    smin = math.inf
    for J in Js:
        s = float(np.linalg.svd(J, compute_uv=False)[-1])
        if s < smin:
            smin = s
    return smin


def _reach(robot: Any) -> float:
    """Return an upper bound of the tool's distance from the first joint [m]."""
    model = robot.model
    total = 0.0
    for j in range(2, model.njoints):
        total += float(np.linalg.norm(model.jointPlacements[j].translation))
    lo, hi = robot.sampling_bounds()
    for j, kind in enumerate(robot.joint_types):
        if kind == "prismatic":
            total += max(abs(lo[j]), abs(hi[j]))
    tool = model.frames[robot.tool_frame_id].placement
    total += float(np.linalg.norm(tool.translation))
    return total


def _rows_of(robot: Any, mask: Any, position_only: bool) -> tuple[int, ...]:
    rows = robot.task_rows if robot.task_rows is not None else (0, 1, 2, 3, 4, 5)
    rows = tuple(int(r) for r in rows)
    if mask is not None:
        m = np.asarray(mask)
        if m.shape != (6,) or not np.isin(m, (0, 1, True, False)).all():
            raise InvalidArgument(
                "mask must be 6 booleans (or 0/1) selecting [x, y, z, rx, ry, rz], got "
                f"{mask!r}",
                argument="mask",
            )
        rows = tuple(r for r in rows if m[r])
    if position_only:
        rows = tuple(r for r in rows if r < 3)
    if not rows:
        raise InvalidArgument(
            "mask/position_only leave no task rows to solve for; keep at least one of "
            "[x, y, z, rx, ry, rz]",
            argument="mask",
        )
    return rows


def ik(
    robot: Any,
    target: Any,
    q0: Any = None,
    *,
    tol_pos: float = 1e-6,
    tol_rot: float = 1e-6,
    max_iter: int = 30,
    restarts: int = 10,
    seed: int | np.random.Generator | None = None,
    singular_threshold: float = 0.01,
    damping: Damping = "error",
    lam: float = 0.02,
    min_damping: float = 1e-9,
    error_gain: float = 0.05,
    max_step: float = 1.0,
    mask: Sequence[bool] | None = None,
    position_only: bool = False,
    time_budget: float | None = None,
    analytic_seed: bool = True,
) -> IKResult:
    """Solve ``robot.fk(q) = target`` by damped Newton steps with restarts.

    Args:
        robot: a :class:`robots.Robot`.
        target: 4x4 rigid transform ``T_world_tool`` (world = robot base frame).
        q0: (n,) initial guess [rad or m]; default: an analytic solution nearest
            ``robot.default_q`` where the structure has one, else ``default_q``.
        tol_pos: position tolerance [m] (> 0).
        tol_rot: rotation tolerance [rad] (> 0).
        max_iter: Newton iterations per attempt (≥ 1).
        restarts: extra attempts from random configurations (≥ 0): uniform in
            ``robot.sampling_bounds()``; with all six rows and ``"error"``
            damping each restart starts from the best of 6 uniform samples
            by the initial error ``‖e_p‖² + 0.1 ‖e_ω‖²``.
        seed: seed (or Generator) of the restart configurations.
        singular_threshold: ε of the adaptive damping, the σ_min below which the
            ``"adaptive"`` policy damps; also reported in failure messages.
        damping: ``"error"`` (default, Sugihara LM), ``"adaptive"``
            (Nakamura–Hanafusa/Chiaverini), ``"fixed"`` or ``"selective"`` (SDLS).
        lam: λ of ``"fixed"`` and λ_max of ``"adaptive"``.
        min_damping: the constant ``w`` of ``"error"`` damping (λ² = c‖e‖² + w).
        error_gain: the factor ``c`` of ``"error"`` damping (> 0).
        max_step: cap of one joint step (∞-norm) [rad or m].
        mask: 6 booleans selecting the task rows ``[x, y, z, rx, ry, rz]`` to
            solve for (intersected with ``robot.task_rows``).
        position_only: solve for the tool position only.
        time_budget: wall-time budget of the call [s] (None = unlimited); checked
            every few iterations.
        analytic_seed: use the closed-form solutions of known structures
            (``"elbow_spherical_wrist"``, ``"planar"`` 2R) as the first guesses.

    Returns:
        :class:`IKResult`. An unreachable target is not an error: ``success`` is
        False and ``message`` says why.

    Raises:
        InvalidArgument: target not a 4x4 rigid transform, q0 of the wrong shape or
            not finite, an unknown damping policy, or bad tolerances/counts.
    """
    t_start = time.perf_counter()
    T = _fast_transform(target, "target")
    n = robot.n
    if type(tol_pos) is not float or not 0.0 < tol_pos < math.inf:
        tol_pos = as_scalar(tol_pos, "tol_pos", positive=True)
    if type(tol_rot) is not float or not 0.0 < tol_rot < math.inf:
        tol_rot = as_scalar(tol_rot, "tol_rot", positive=True)
    if damping not in _POLICIES:
        raise InvalidArgument(
            f"damping must be one of {_POLICIES}, got {damping!r}", argument="damping"
        )
    if type(max_iter) is not int or max_iter < 1:
        raise InvalidArgument(
            f"max_iter must be an integer >= 1, got {max_iter!r}", argument="max_iter"
        )
    if type(restarts) is not int or restarts < 0:
        raise InvalidArgument(
            f"restarts must be an integer >= 0, got {restarts!r}", argument="restarts"
        )
    d = _DEFAULT_OBJS
    if not (
        lam is d[0]
        and min_damping is d[1]
        and error_gain is d[2]
        and max_step is d[3]
        and singular_threshold is d[4]
    ):
        # (arguments left at their defaults are the default objects: valid)
        for value, name in ((lam, "lam"), (min_damping, "min_damping")):
            if type(value) is not float or not 0.0 <= value < math.inf:
                as_scalar(value, name, nonnegative=True)
        lam = float(lam)
        min_damping = float(min_damping)
        if type(error_gain) is not float or not 0.0 < error_gain < math.inf:
            error_gain = as_scalar(error_gain, "error_gain", positive=True)
        if type(max_step) is not float or not 0.0 < max_step < math.inf:
            max_step = as_scalar(max_step, "max_step", positive=True)
        if (
            type(singular_threshold) is not float
            or not 0.0 < singular_threshold < math.inf
        ):
            singular_threshold = as_scalar(
                singular_threshold, "singular_threshold", positive=True
            )
    if time_budget is None:
        deadline = math.inf
    else:
        deadline = t_start + as_scalar(time_budget, "time_budget", positive=True)
    if mask is None and not position_only and robot.task_rows is None:
        rows: tuple[int, ...] = (0, 1, 2, 3, 4, 5)
    else:
        rows = _rows_of(robot, mask, position_only)
    if len(rows) == 6 and damping == "error":
        F = _fast(robot)
        if q0 is None:
            seeds = []
        elif (
            type(q0) is _ndarray
            and q0.dtype is _f64
            and q0.shape == F.shape
            and math.isfinite(sum(q0.tolist()))
        ):
            seeds = [q0]
        else:
            seeds = [as_vector(q0, n, "q0")]
        return _ik_fast(
            robot,
            T,
            F,
            seeds,
            t_start,
            tol_pos,
            tol_rot,
            max_iter,
            restarts,
            seed,
            singular_threshold,
            min_damping,
            max_step,
            deadline,
            analytic_seed,
            rows,
            error_gain,
        )
    P = _Problem(robot, T, rows)
    seeds = []
    if q0 is not None:
        seeds.append(as_vector(q0, n, "q0").copy())
    if analytic_seed and robot.structure in ("elbow_spherical_wrist", "planar", "ur"):
        from ._analytic import analytic_seeds

        ref = seeds[0] if seeds else robot.default_q
        seeds = analytic_seeds(robot, T, ref, P.lo, P.hi) + seeds
    if not seeds:
        seeds.append(np.array(robot.default_q, dtype=float))

    rng: np.random.Generator | None = None
    total_it = 0
    best: tuple[float, Array, float, float, float, bool] | None = None
    attempts = 0
    n_seeds = len(seeds)
    for attempt in range(n_seeds + restarts):
        if attempt < n_seeds:
            q = seeds[attempt]
        else:
            if rng is None:
                rng = np.random.default_rng(seed)
                slo, shi = robot.sampling_bounds()
            q = rng.uniform(slo, shi)
        attempts += 1
        q, it, pe, re, smin, ok, moved = _newton(
            P,
            q,
            max_iter,
            tol_pos,
            tol_rot,
            damping,
            lam,
            singular_threshold,
            min_damping,
            max_step,
            deadline,
            error_gain,
        )
        total_it += it
        score = pe / tol_pos + re / tol_rot
        if best is None or score < best[0]:
            best = (score, q, pe, re, smin, moved)
        if ok:
            break
        if time.perf_counter() > deadline:
            break
    assert best is not None
    _, q, pe, re, smin, moved = best
    if moved:
        # FK check of the returned configuration (wrapped/clipped after its
        # last evaluation); otherwise pe, re are already FK errors of this q
        P.project(q)
        e, _ = P.error(q)
        pe, re = P.norms(e)
    return _result(
        robot,
        T,
        q,
        pe,
        re,
        smin,
        tol_pos,
        tol_rot,
        singular_threshold,
        attempts,
        total_it,
        deadline,
        rows,
        t_start,
    )


# the default objects of ik()'s float options (identity: not passed by the caller)
_DEFAULT_OBJS = tuple(
    ik.__kwdefaults__[k]
    for k in ("lam", "min_damping", "error_gain", "max_step", "singular_threshold")
)

# the initial error ‖e‖² below which q0 is tried before the analytic branches
# (about 0.2 m or 0.3 rad away: a local start, a few Newton steps)
_PROBE = 0.5
_GN_E = 1e-4
# an attempt ends after _STALL_N steps in a row that cut ‖e‖² by less than
# 1 − _STALL_RATIO (a local minimum, often pinned at limits)
_STALL_RATIO = 0.95
_STALL_N = 3
# restarts: best of _BEST_OF uniform samples by ‖e_p‖² + _BEST_W ‖e_ω‖² [m², rad²]
_BEST_OF = 6
_BEST_W = 0.1
# a limited revolute joint whose range leaves a gap below _JUMP_GAP [rad] to a
# full turn may jump across that gap once per stalled attempt (see _lm)
_JUMP_GAP = 1.0


def _ik_fast(
    robot: Any,
    T: Array,
    F: _Fast,
    seeds: list[Array],
    t_start: float,
    tol_pos: float,
    tol_rot: float,
    max_iter: int,
    restarts: int,
    seed: Any,
    singular_threshold: float,
    min_damping: float,
    max_step: float,
    deadline: float,
    analytic_seed: bool,
    rows: tuple[int, ...],
    error_gain: float,
) -> IKResult:
    """The attempts of :func:`ik` on the fast path (six rows, ``"error"``).

    Attempt order: for a known structure, one closed-form branch near q0 (or
    ``default_q``, see :func:`._analytic.nearest_branch`: exact, so usually the
    answer after one FK check); q0 when it is close to the target (initial
    ``‖e‖²`` below ``_PROBE``: a local start converges in a few steps, cheaper
    than all branches); all analytic branches, nearest q0 first; q0 when it was
    not tried; then ``restarts`` random configurations.
    """
    p_t = T[:3, 3]
    R_t = T[:3, :3]
    tp2, tr2 = tol_pos * tol_pos, tol_rot * tol_rot
    total_it = 0
    attempts = 0
    best: tuple[float, Array, float, float, float, bool] | None = None
    rng: np.random.Generator | None = None
    analytic = analytic_seed and F.analytic
    queue: list[tuple[Array, float]] = []
    if analytic:
        ref = seeds[0] if seeds else robot.default_q
        near = _nearest_branch(robot, T, ref.tolist(), F.lo_l, F.hi_l)
        if near is not None:
            # inside the limits by construction: no projection needed
            queue.append((near, -1.0))
    if seeds:
        queue.append((seeds[0], _PROBE if analytic else math.inf))
    probe_rejected = False
    k = 0
    extra = 0
    while True:
        if k < len(queue):
            q, probe = queue[k]
            k += 1
        elif analytic:
            analytic = False
            ref = seeds[0] if seeds else robot.default_q
            queue.extend((s, math.inf) for s in _seed_rows(robot, T, ref, F.lo, F.hi))
            if seeds and probe_rejected:
                queue.append((seeds[0], math.inf))
            continue
        elif not seeds and attempts == 0:
            q, probe = robot.default_q, math.inf
        elif extra < restarts:
            # each restart: the best of _BEST_OF uniform samples of
            # robot.sampling_bounds() by the initial error ‖e_p‖² + w ‖e_ω‖²
            # (one FK each; a start nearer the target is more often in the
            # basin of a solution inside the limits), drawn in blocks (one
            # Generator call per block instead of one per sample)
            if rng is None:
                rng = np.random.default_rng(seed)
            b = extra % 16
            if b == 0:
                U = rng.random((min(16, restarts - extra) * _BEST_OF, F.n))
                U *= F.s_span
                U += F.s_lo
            extra += 1
            bestE = math.inf
            for cq in U[b * _BEST_OF : (b + 1) * _BEST_OF]:
                _fk(F.model, F.data, cq)
                M = _updateFramePlacement(F.model, F.data, F.fid)
                dp = p_t - M.translation
                # the rotation angle θ = ‖log3(R_t Rᵀ)‖ from the trace:
                # tr(R_tᵀ R) = 1 + 2 cos θ (cheaper than the logarithm)
                ct = 0.5 * (_vdot(R_t, M.rotation) - 1.0)
                th = math.acos(1.0 if ct > 1.0 else -1.0 if ct < -1.0 else ct)
                Ec = dp.dot(dp) + _BEST_W * th * th
                if Ec < bestE:
                    bestE, q = Ec, cq
            probe = math.inf
        else:
            break
        q = np.array(q, dtype=float)
        if probe < 0.0:
            probe = math.inf
        else:
            F.project(q)
        q, it, pe, re, ok, smin = _lm(
            F,
            p_t,
            R_t,
            q,
            max_iter,
            tp2,
            tr2,
            min_damping,
            max_step,
            deadline,
            probe,
            error_gain,
        )
        probe_rejected = not ok and it == 0 and probe < math.inf
        if probe_rejected:
            continue  # not an attempt: only its first error was evaluated
        attempts += 1
        total_it += it
        score = pe / tol_pos + re / tol_rot
        if best is None or score < best[0]:
            best = (score, q, pe, re, smin, ok)
        if ok or time.perf_counter() > deadline:
            break
    if best is None:  # only a rejected probe (no closed-form branch, no restarts)
        q = np.array(seeds[0], dtype=float)
        F.project(q)
        q, it, pe, re, ok, smin = _lm(
            F,
            p_t,
            R_t,
            q,
            max_iter,
            tp2,
            tr2,
            min_damping,
            max_step,
            deadline,
            math.inf,
            error_gain,
        )
        attempts, total_it = 1, it
        best = (0.0, q, pe, re, smin, ok)
    _, q, pe, re, smin, ok = best
    # a converged attempt's q is inside the clip bounds; only full-turn joints
    # may have drifted out of their range
    moved = (not ok or F.has_wrap) and F.project(q)
    if moved or not ok:
        # FK check of the returned configuration (wrapped/clipped after its
        # last evaluation), and σ_min there
        pe, re, J = F.error(q, p_t, R_t)
        if not ok:
            smin = (*smin, J)
    return _result(
        robot,
        T,
        q,
        pe,
        re,
        smin,
        tol_pos,
        tol_rot,
        singular_threshold,
        attempts,
        total_it,
        deadline,
        rows,
        t_start,
    )


def _result(
    robot: Any,
    T: Array,
    q: Array,
    pe: float,
    re: float,
    smin: float | tuple[Array, ...],
    tol_pos: float,
    tol_rot: float,
    singular_threshold: float,
    attempts: int,
    total_it: int,
    deadline: float,
    rows: tuple[int, ...],
    t_start: float,
) -> IKResult:
    success = pe <= tol_pos and re <= tol_rot
    src = None
    if type(smin) is tuple:  # the fast path's Jacobians: lazy unless needed now
        src = (len(rows) >= robot.n, smin)
        if success:
            smin = None
        else:
            smin = _sigma_min_of(smin, src[0])
            src = None
    if success:
        msg = f"converged in {total_it} iterations ({attempts} attempt(s))"
    else:
        msg = _failure_message(
            robot,
            T,
            pe,
            re,
            tol_pos,
            tol_rot,
            smin,
            singular_threshold,
            attempts,
            total_it,
            time.perf_counter() > deadline,
            rows,
        )
    # the frozen dataclass's __init__ sets each field through
    # object.__setattr__ (~2 µs); filling __dict__ makes the same instance
    res = _new(IKResult)
    d = res.__dict__
    d.update(
        q=q,
        success=success,
        iterations=total_it,
        pos_error=pe,
        rot_error=re,
        message=msg,
        attempts=attempts,
        elapsed=time.perf_counter() - t_start,
    )
    if src is None:
        d["sigma_min"] = smin
    else:
        d["_sigma_src"] = src
    return res


def _failure_message(
    robot: Any,
    T: Array,
    pe: float,
    re: float,
    tol_pos: float,
    tol_rot: float,
    smin: float,
    threshold: float,
    attempts: int,
    iters: int,
    timed_out: bool,
    rows: tuple[int, ...],
) -> str:
    base = np.asarray(robot.model.jointPlacements[1].translation)
    T0 = np.asarray(getattr(robot, "base", np.eye(4)))
    origin = T0[:3, :3] @ base + T0[:3, 3]
    dist = float(np.linalg.norm(T[:3, 3] - origin))
    reach = _reach(robot)
    if any(r < 3 for r in rows) and dist > reach + tol_pos:
        return (
            f"target unreachable: it is {dist:.4f} m from the first joint, "
            f"{dist - reach:.4f} m beyond the arm's reach bound of {reach:.4f} m"
        )
    why = "time budget exhausted" if timed_out else "no attempt converged"
    text = (
        f"{why} after {attempts} attempt(s), {iters} iterations: best pose error "
        f"{pe:.3e} m (tol {tol_pos:.1e}), {re:.3e} rad (tol {tol_rot:.1e})"
    )
    if smin < threshold:
        text += f"; met sigma_min {smin:.2e} < {threshold:.2e} (near a singularity)"
    text += "; the target may be outside the workspace or the joint limits"
    return text


# ------------------------------------------------------------ QP IK step
class QPStepFailure(PlanningError):
    """The differential-IK QP could not be solved; ``problem`` holds the QP."""


@dataclass(frozen=True)
class IKStepResult:
    """Outcome of :func:`ik_step`.

    Attributes:
        dq: (n,) joint step [rad or m]; ``q + dq`` within ``qlim`` and
            ``|dq| ≤ vlim · dt`` (verified after the solve).
        q_next: (n,) ``q + dq``.
        twist: (6,) achieved tool twist ``J dq / dt`` ``[v; ω]`` in the base frame
            [m/s, rad/s].
        sigma_min: σ_min of the task Jacobian at q.
        clipped: True if the solver's step had to be clipped to the bounds
            (solver tolerance), False if it satisfied them as returned.
        status: solver name and outcome, e.g. ``"osqp: solved"``.
    """

    dq: Array
    q_next: Array
    twist: Array
    sigma_min: float
    clipped: bool
    status: str


def _manipulability_gradient(robot: Any, q: Array, rows: Any, h: float = 1e-6) -> Array:
    """Central-difference gradient of ``sqrt(det(J Jᵀ))`` (task rows) [per rad]."""
    n = robot.n
    g = np.empty(n)
    m, d, fid = robot.model, robot.data, robot.tool_frame_id
    for i in range(n):
        vals = []
        for s in (h, -h):
            qq = q.copy()
            qq[i] += s
            J = _computeFrameJacobian(m, d, qq, fid, _LWA)[rows]
            vals.append(math.sqrt(max(0.0, float(np.linalg.det(J @ J.T)))))
        g[i] = (vals[0] - vals[1]) / (2 * h)
    return g


def ik_step(
    robot: Any,
    q: Any,
    twist: Any,
    dt: float,
    limits: Any = None,
    *,
    damping: float = 1e-3,
    secondary_gain: float = 1.0,
    solver: str = "osqp",
) -> IKStepResult:
    r"""Return one QP differential-IK step tracking a tool twist under joint limits.

    Solves

    .. math::
        \min_{\Delta q} \tfrac12 \|J \Delta q - \xi\,dt\|^2
        + \tfrac12 \lambda^2 \|\Delta q - N s\|^2
        \quad \text{s.t.}\quad q_{lo} \le q + \Delta q \le q_{hi},\;
        |\Delta q| \le \dot q_{max}\, dt

    with ``J`` the task rows of the base-frame Jacobian, ξ the twist, and — for
    redundant arms (n > task rows) — ``s`` a secondary motion (gradient of the
    manipulability ``sqrt(det(J Jᵀ))`` plus a pull toward mid-range of the joint
    limits, times ``secondary_gain · dt``) projected on the null space by
    ``N = I − J⁺J``, so it does not disturb the tracking. Without active limits
    and with λ → 0 the step is the pseudo-inverse step ``J⁺ ξ dt``.

    Args:
        robot: a :class:`robots.Robot`.
        q: (n,) current configuration [rad or m].
        twist: (6,) desired tool twist ``[v; ω]`` in the base frame [m/s, rad/s]
            (rows outside ``robot.task_rows`` are ignored).
        dt: step duration [s] (> 0).
        limits: :class:`planner.Limits` (its ``velocity``) or None for the
            robot's ``vlim``.
        damping: λ (≥ 0) of the regularization.
        secondary_gain: gain of the null-space objective (0 disables it).
        solver: qpsolvers solver name: ``"osqp"`` (default), ``"daqp"``,
            ``"proxqp"`` where installed.

    Returns:
        :class:`IKStepResult`.

    Raises:
        InvalidArgument: bad shapes, NaN, dt ≤ 0, an unknown solver.
        QPStepFailure: the solver found no solution (``.problem`` attached).
    """
    import qpsolvers

    from .limits import resolve

    n = robot.n
    q = as_vector(q, n, "q")
    xi = as_vector(twist, 6, "twist")
    dt = as_scalar(dt, "dt", positive=True)
    damping = as_scalar(damping, "damping", nonnegative=True)
    secondary_gain = as_scalar(secondary_gain, "secondary_gain", nonnegative=True)
    if solver not in qpsolvers.available_solvers:
        raise InvalidArgument(
            f"solver must be one of the installed qpsolvers "
            f"{qpsolvers.available_solvers}, got {solver!r}",
            argument="solver",
        )
    vmax = resolve(limits, robot).velocity
    rows = list(robot.task_rows) if robot.task_rows is not None else list(range(6))
    J = robot.jacobian(q)[rows]
    target = xi[rows] * dt
    k = len(rows)
    s = np.linalg.svd(J, compute_uv=False)
    smin = float(s[-1]) if s.size >= min(k, n) else 0.0
    lo, hi = robot.qlim[:, 0], robot.qlim[:, 1]
    big = 1e20
    lb = np.maximum(np.where(np.isfinite(lo), lo - q, -big), -vmax * dt)
    ub = np.minimum(np.where(np.isfinite(hi), hi - q, big), vmax * dt)
    lb = np.minimum(lb, ub)  # q outside its limits: move back as fast as allowed
    ref = np.zeros(n)
    if n > k and secondary_gain > 0:
        grad = _manipulability_gradient(robot, q, rows)
        mid = np.where(np.isfinite(lo) & np.isfinite(hi), 0.5 * (lo + hi), q)
        rng_ = np.where(np.isfinite(hi - lo), hi - lo, 1.0)
        grad = grad - (q - mid) / rng_**2
        N = np.eye(n) - np.linalg.pinv(J) @ J
        ref = N @ (secondary_gain * dt * grad)
    lam2 = max(damping * damping, 1e-12)
    P = J.T @ J + lam2 * np.eye(n)
    c = -(J.T @ target) - lam2 * ref
    if solver == "osqp":
        from scipy import sparse

        P = sparse.csc_matrix(P)
    problem = qpsolvers.Problem(P, c, lb=lb, ub=ub)
    opts: dict[str, Any] = {}
    if solver == "osqp":
        opts = {
            "polishing": True,
            "raise_error": False,
            "eps_abs": 1e-10,
            "eps_rel": 1e-10,
            "max_iter": 20000,
            "verbose": False,
        }
    fallback = ""
    try:
        with warnings.catch_warnings():
            # a solver that stops early is handled below, not reported twice
            warnings.simplefilter("ignore", UserWarning)
            sol = qpsolvers.solve_problem(problem, solver=solver, **opts)
    except Exception as err:  # a backend error: wrap with the problem attached
        raise QPStepFailure(
            f"ik_step: solver {solver!r} raised {type(err).__name__}: {err}",
            argument="solver",
            problem=problem,
        ) from err
    if sol.found and sol.x is not None and np.isfinite(sol.x).all():
        dq = np.asarray(sol.x, dtype=float)
    else:
        # The box-constrained least squares always has a solution; a first-order
        # solver can stall on it near a singularity (P almost singular). Solve it
        # exactly as the bounded least-squares problem it is:
        # min |J dq - target|^2 + lam^2 |dq - ref|^2, lb <= dq <= ub.
        from scipy.optimize import lsq_linear

        A = np.vstack([J, math.sqrt(lam2) * np.eye(n)])
        b = np.concatenate([target, math.sqrt(lam2) * ref])
        res = lsq_linear(A, b, bounds=(lb, ub), method="bvls", tol=1e-12)
        if not np.isfinite(res.x).all():
            raise QPStepFailure(
                f"ik_step: solver {solver!r} found no solution of the "
                "differential-IK QP, nor did the bounded least-squares fallback",
                argument="solver",
                problem=problem,
            )
        dq = np.asarray(res.x, dtype=float)
        fallback = f" (no {solver} solution; solved by bounded least squares)"

    dq_c = np.minimum(np.maximum(dq, lb), ub)
    clipped = bool(np.any(dq_c != dq))
    q_next = q + dq_c
    # rounding of q + dq must not leave the limits either
    q_next = np.minimum(np.maximum(q_next, lo), hi)
    dq_c = q_next - q
    Jfull = robot.jacobian(q)
    status = (
        f"{solver}: solved"
        + fallback
        + (" (step clipped to the bounds)" if clipped else "")
    )
    return IKStepResult(
        dq=dq_c,
        q_next=q_next,
        twist=Jfull @ dq_c / dt,
        sigma_min=smin,
        clipped=clipped,
        status=status,
    )
