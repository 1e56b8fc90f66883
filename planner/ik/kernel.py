r"""The fast attempt: :func:`planner.ik.attempt.run_attempt` for the default case.

It also holds :func:`check_transform` and :func:`check_exact`, the cheap checks of
the target and of a closed-form branch (compiled ``_cstep.rigid`` and
``_cstep.gaps`` when built; :func:`is_rigid` and :func:`pose_gaps` otherwise).

The default case is all six task rows with ``"error"`` damping
(``λ² = c ‖e‖² + w``). The iteration, the stall rules and the result are those
of :func:`~planner.ik.attempt.run_attempt` (see that module); this version does
fewer Python-level operations per step: the usual damped step (short, inside the
limits) is one call of the compiled ``planner.ik._cstep.step`` (``_cstep.c``:
Cholesky of the smaller damped Gram matrix, ``q + Δq`` and the bound check),
else :func:`python_step` (``damping.solve_damped``'s BLAS/LAPACK calls inline,
then the active-set rule), ``dgesv`` is called directly, and the scalar
bookkeeping (norms, bound checks) is done on Python floats. The compiled module
is optional (built by ``pip install``; without a C compiler :func:`python_step`
does all steps). ``test_kernel_agrees_with_the_reference_attempt`` runs the
kernel and the reference on the same starts; ``tests/planner/test_ik_cstep.py``
checks the compiled functions against their Python forms and the kernel with
and without them.

Everything mutable here is local to one call (no shared scratch buffers), so
concurrent calls on one robot only need their own pinocchio Data.
"""

from __future__ import annotations

import math
import time
from operator import sub
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray
from scipy.linalg import blas, lapack

from robots.validation import as_transform

from .attempt import GN_E, STALL_RATIO, AttemptResult, Settings, Stall, clip_pushed
from .damping import ErrorDamping, solve_damped
from .problem import Problem

Array = NDArray[np.float64]

try:  # the compiled step and checks (optional, see the module docstring)
    from ._cstep import gaps as _c_gaps
    from ._cstep import rigid as _c_rigid
    from ._cstep import step as _c_step
except ImportError:  # pragma: no cover - a build without a C compiler
    _c_gaps = _c_rigid = _c_step = None

_LOCAL = pin.ReferenceFrame.LOCAL
_empty = np.empty
_dposv = lapack.dposv
_dgesv = lapack.dgesv
_dsyrk = blas.dsyrk


def check_transform(T: Any, name: str) -> Array:
    """Return T when it is a valid float64 4x4 rigid transform (cheap check).

    Anything else goes through :func:`robots.validation.as_transform`, which
    raises the documented error (or accepts it, e.g. a nested list). The checks
    are the same: last row (0, 0, 0, 1), rotation orthonormal with det +1 (1e-6);
    made by the compiled ``_cstep.rigid`` when built, else by :func:`is_rigid`.
    """
    if type(T) is np.ndarray and (
        _c_rigid(T)
        if _c_rigid is not None
        else T.dtype == np.float64 and T.shape == (4, 4) and is_rigid(T)
    ):
        return T
    return as_transform(T, name)


def is_rigid(T: Array) -> bool:
    """True when the float64 (4, 4) T is rigid to 1e-6 (``check_transform``'s rule)."""
    (a, b, c, x), (d, e, f, y), (g, h, i, z), (l0, l1, l2, l3) = T.tolist()
    # (chained comparisons: -tol <= v <= tol is |v| <= tol without a call)
    lo, hi, one_lo, one_hi = -1e-6, 1e-6, 1.0 - 1e-6, 1.0 + 1e-6
    return (
        math.isfinite(a + b + c + d + e + f + g + h + i + x + y + z)
        and lo <= l0 <= hi
        and lo <= l1 <= hi
        and lo <= l2 <= hi
        and one_lo <= l3 <= one_hi
        and one_lo <= a * a + d * d + g * g <= one_hi
        and one_lo <= b * b + e * e + h * h <= one_hi
        and one_lo <= c * c + f * f + i * i <= one_hi
        and lo <= a * b + d * e + g * h <= hi
        and lo <= a * c + d * f + g * i <= hi
        and lo <= b * c + e * f + h * i <= hi
        and a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g) > 0
    )


def _limited_step(
    q: Array,
    J: Array,
    e: Array,
    lam2: float,
    P: Problem,
    max_step: float,
    dq: Array | None,
    nl: list[float] | None,
) -> Array | None:
    """The active-set step of the reference; returns the next iterate or None.

    ``dq``: the first pass's damped step when already solved (else None);
    ``nl``: ``q + dq`` as a list when that step is within ``max_step`` and
    already known to leave the limits (else None).
    """
    jn = P.joints
    n = jn.n
    lo_l, hi_l, clip_j = jn.clo_l, jn.chi_l, jn.clip_j
    ms2 = max_step * max_step
    ql = q.tolist()
    frozen = 0
    for k in range(3):
        if k or nl is None:
            if dq is None:
                dq = solve_damped(J, e, lam2)
            s2 = float(dq.dot(dq))
            if not s2 <= ms2:
                if not math.isfinite(s2):
                    return None
                big = max(map(abs, dq.tolist()))
                if big > max_step:
                    dq *= max_step / big
            qn = q + dq
            if not clip_j:
                return qn
            nl = qn.tolist()
            # one pass over the bounds (C-level map): the usual case, a step
            # that stays inside the limits, needs no active-set work
            if min(map(sub, nl, lo_l)) >= 0.0 and max(map(sub, nl, hi_l)) <= 0.0:
                return qn
        push = clip_pushed(nl, ql, clip_j, lo_l, hi_l)
        if not push or frozen + len(push) >= n:
            break
        if not frozen:
            J = J.copy()  # (the caller keeps the Jacobian for σ_min)
        frozen += len(push)
        for j in push:
            J[:, j] = 0.0
        dq = None
    return np.array(nl)


def check_exact(P: Problem, q: Array, S: Settings) -> AttemptResult:
    """FK check of a closed-form start (no Jacobian; its σ_min is computed later).

    Converged when the base-frame errors ``‖p_d − p‖`` and the rotation angle θ
    between ``R_d`` and ``R`` are within the tolerances; otherwise the caller
    runs an attempt from q. θ comes from ``‖R_d − R‖_F² = 8 sin²(θ/2)`` (exact
    for rotation matrices, accurate at small angles, no logarithm), on floats.
    """
    pin.forwardKinematics(P.model, P.data, q)
    H = pin.updateFramePlacement(P.model, P.data, P.fid).homogeneous
    pe2, s = (pose_gaps if _c_gaps is None else _c_gaps)(H, P.T)
    re = 2.0 * math.asin(min(1.0, math.sqrt(0.125 * s)))
    ok = pe2 <= S.tp2 and re * re <= S.tr2
    return AttemptResult(q, 0, math.sqrt(pe2), re, ok, (), q)


def pose_gaps(H: Array, T: Array) -> tuple[float, float]:
    """Return ``(‖p_T − p_H‖², ‖R_T − R_H‖_F²)`` of two (4, 4) poses, on floats.

    The Python form of the compiled ``_cstep.gaps``.
    """
    (a, b, c, x), (d, e, f, y), (g, h, i, z), _ = H.tolist()
    (A, B, C, X), (D, E, F, Y), (G, H_, I, Z), _ = T.tolist()
    x, y, z = X - x, Y - y, Z - z
    a, b, c, d, e, f, g, h, i = (
        A - a,
        B - b,
        C - c,
        D - d,
        E - e,
        F - f,
        G - g,
        H_ - h,
        I - i,
    )
    s = a * a + b * b + c * c + d * d + e * e + f * f + g * g + h * h + i * i
    return x * x + y * y + z * z, s


def python_step(
    P: Problem, q: Array, J: Array, e: Array, lam2: float, max_step: float
) -> Array | None:
    """Return the next iterate of the damped step from q, or None (no step).

    The Python form of the compiled step (see the module docstring): the usual
    case (short, inside the limits) inline, with ``damping.solve_damped``'s
    calls (the Gram matrix and a fresh right-hand side are overwritten:
    positional flags, see there); any other case by the reference's active-set
    rule (:func:`_limited_step`).
    """
    jn = P.joints
    eye, _, _, joint_form = jn.form
    if joint_form:
        _, dq, info = _dposv(_dsyrk(1.0, J.T, lam2, eye), J.T.dot(e), 0, 1, 1)
    else:
        _, x, info = _dposv(_dsyrk(1.0, J, lam2, eye), e, 0, 1)
        dq = J.T.dot(x)
    nl = None
    if info != 0:
        dq = None  # (the active-set step falls back to the pseudo-inverse)
    elif float(dq.dot(dq)) <= max_step * max_step:
        qn = q + dq
        if not jn.clip_j:
            return qn
        nl = qn.tolist()
        if min(map(sub, nl, jn.clo_l)) >= 0.0 and max(map(sub, nl, jn.chi_l)) <= 0.0:
            return qn
    return _limited_step(q, J, e, lam2, P, max_step, dq, nl)


def fast_attempt(
    P: Problem, q: Array, policy: ErrorDamping, S: Settings, probe: float = math.inf
) -> AttemptResult:
    """Run one attempt from q: ``run_attempt`` for ``P.full`` and error damping.

    Same arguments and result as :func:`planner.ik.attempt.run_attempt`.
    """
    model, data, fid, Td = P.model, P.data, P.fid, P.target_se3()
    jn = P.joints
    square, one = jn.form[1:3]
    n, clo, chi = jn.n, jn.clo, jn.chi
    c, w = policy.gain, policy.floor
    tp2, tr2, max_iter, deadline = S.tp2, S.tr2, S.max_iter, S.deadline
    ms2 = S.max_step * S.max_step
    it, stall = 0, None
    J0 = None
    while True:
        pin.computeJointJacobians(model, data, q)
        X = pin.updateFramePlacement(model, data, fid).actInv(Td)
        e = pin.log6(X).vector
        a, b, cc, x, y, z = e.tolist()
        pe2 = a * a + b * b + cc * cc
        re2 = x * x + y * y + z * z
        if pe2 <= tp2 and re2 <= tr2:
            a, b, cc = X.translation.tolist()
            t2 = a * a + b * b + cc * cc
            if t2 <= tp2:
                # σ_min at the start and at q: the Jacobian at q is not read
                # here but on demand (``at``), like a closed-form branch's
                Js = () if J0 is None else (J0,)
                return AttemptResult(q, it, math.sqrt(t2), math.sqrt(re2), True, Js, q)
        J = pin.getFrameJacobian(model, data, fid, _LOCAL)
        if one:
            J = J.reshape(6, 1)  # (pinocchio returns (6,) for one joint)
        if J0 is None:
            J0 = J
        E = pe2 + re2
        if stall is None:
            if E > probe:
                return AttemptResult(q, 0, math.sqrt(pe2), math.sqrt(re2), False, ())
            stall = Stall(jn, E)
        if it >= max_iter or (it & 7 == 7 and time.perf_counter() > deadline):
            break
        if E <= STALL_RATIO * stall.prev:
            stall.prev, stall.count = E, 0  # (progress: Stall.check's first case)
            qn = q
        else:
            qn = stall.check(E, q)  # (q: step from q; another array: jumped)
            if qn is None:
                break
        if qn is q and square and E < GN_E and it:
            _, _, dq, info = _dgesv(J, e)
            if info == 0 and float(dq.dot(dq)) <= ms2:
                qn = q + dq
        if qn is q:
            # the usual step (damped, short, inside the limits) in one compiled
            # call; any other case (or no compiled module) in Python
            lam2 = c * E + w
            qn = _empty(n)
            if _c_step is None or _c_step(J, e, lam2, q, clo, chi, ms2, qn):
                qn = python_step(P, q, J, e, lam2, S.max_step)
                if qn is None:
                    break
        it += 1
        q = qn
    return AttemptResult(q, it, math.sqrt(pe2), math.sqrt(re2), False, (J0,))
