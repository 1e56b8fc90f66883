r"""The fast attempt: :func:`planner.ik.attempt.run_attempt` for the default case.

It also holds :func:`check_transform`, the cheap form of the target check.

The default case is all six task rows with ``"error"`` damping
(``λ² = c ‖e‖² + w``). The iteration, the stall rules and the result are those
of :func:`~planner.ik.attempt.run_attempt` (see that module); this version does
fewer array operations per step: the Gram matrix is filled in place in a
per-call buffer, LAPACK's ``dposv``/``dgesv`` are called directly, and the
scalar bookkeeping (norms, bound checks) is done on Python floats. The test
``test_kernel_agrees_with_the_reference_attempt`` runs both on the same starts.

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
from scipy.linalg import lapack

from robots.validation import as_transform

from .attempt import GN_E, AttemptResult, Settings, Stall, clip_pushed
from .damping import ErrorDamping
from .problem import Problem

Array = NDArray[np.float64]

_LOCAL = pin.ReferenceFrame.LOCAL
_dposv = lapack.dposv
_dgesv = lapack.dgesv


def check_transform(T: Any, name: str) -> Array:
    """Return T when it is a valid float64 4x4 rigid transform (cheap check).

    Anything else goes through :func:`robots.validation.as_transform`, which
    raises the documented error (or accepts it, e.g. a nested list). The checks
    are the same: last row (0, 0, 0, 1), rotation orthonormal with det +1 (1e-6).
    """
    if type(T) is np.ndarray and T.dtype == np.float64 and T.shape == (4, 4):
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


def _lm_step(
    J: Array, e: Array, lam2: float, A: Array, diag: Array, joint_form: bool
) -> Array:
    """The damped step ``Jᵀ (J Jᵀ + λ² I)⁻¹ e`` (as damping.solve_damped)."""
    if joint_form:
        np.dot(J.T, J, out=A)
        diag += lam2
        _, dq, info = _dposv(A, J.T.dot(e))
    else:
        np.dot(J, J.T, out=A)
        diag += lam2
        _, x, info = _dposv(A, e)
        dq = J.T.dot(x)
    if info != 0:  # numerically not PD: the pseudo-inverse step
        dq = np.linalg.lstsq(J, e, rcond=1e-10)[0]
    return dq


def _limited_step(
    q: Array,
    J: Array,
    e: Array,
    lam2: float,
    P: Problem,
    A: Array,
    max_step: float,
) -> Array | None:
    """The active-set step of the reference; returns the next iterate or None."""
    jn = P.joints
    n = jn.n
    lo_l, hi_l, clip_j = jn.clo_l, jn.chi_l, jn.clip_j
    joint_form = n <= 6
    diag = A.reshape(-1)[:: A.shape[0] + 1]
    ms2 = max_step * max_step
    frozen = 0
    for _ in range(3):
        dq = _lm_step(J, e, lam2, A, diag, joint_form)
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
        # one pass over the bounds (C-level map): the usual case, a step that
        # stays inside the limits, needs no active-set work
        if min(map(sub, nl, lo_l)) >= 0.0 and max(map(sub, nl, hi_l)) <= 0.0:
            return qn
        push = clip_pushed(nl, q.tolist(), clip_j, lo_l, hi_l)
        if not push or frozen + len(push) >= n:
            break
        if not frozen:
            J = J.copy()  # (the caller keeps the Jacobian for σ_min)
        frozen += len(push)
        for j in push:
            J[:, j] = 0.0
    return np.array(nl)


def fast_attempt(
    P: Problem, q: Array, policy: ErrorDamping, S: Settings, probe: float = math.inf
) -> AttemptResult:
    """Run one attempt from q; the same contract as ``attempt.run_attempt``.

    Args:
        P: the problem; all six rows (``P.full``).
        q: (n,) start, inside the clip bounds; not modified.
        policy: the ``"error"`` damping.
        S: the per-call settings.
        probe: reject the start when its initial ``‖e‖²`` exceeds this.

    Returns:
        :class:`~planner.ik.attempt.AttemptResult`.
    """
    model, data, fid, Td = P.model, P.data, P.fid, P.Td
    jn = P.joints
    m = min(jn.n, 6)
    A = np.empty((m, m))
    square = jn.n == 6 and not jn.clip_j
    one = jn.n == 1
    c, w = policy.gain, policy.floor
    tp2, tr2, max_iter, deadline = S.tp2, S.tr2, S.max_iter, S.deadline
    ms2 = S.max_step * S.max_step
    it, stall = 0, Stall(jn.jump_j, jn.clo_l, jn.chi_l)
    J0 = None
    while True:
        pin.computeJointJacobians(model, data, q)
        X = pin.updateFramePlacement(model, data, fid).actInv(Td)
        J = pin.getFrameJacobian(model, data, fid, _LOCAL)
        if one:
            J = J.reshape(6, 1)  # (pinocchio returns (6,) for one joint)
        if J0 is None:
            J0 = J
        e = pin.log6(X).vector
        a, b, cc, x, y, z = e.tolist()
        pe2 = a * a + b * b + cc * cc
        re2 = x * x + y * y + z * z
        if pe2 <= tp2 and re2 <= tr2:
            a, b, cc = X.translation.tolist()
            t2 = a * a + b * b + cc * cc
            if t2 <= tp2:
                Js = (J0,) if J is J0 else (J0, J)
                return AttemptResult(q, it, math.sqrt(t2), math.sqrt(re2), True, Js)
        E = pe2 + re2
        if it == 0 and E > probe:
            return AttemptResult(q, 0, math.sqrt(pe2), math.sqrt(re2), False, ())
        if it >= max_iter or (it & 7 == 7 and time.perf_counter() > deadline):
            break
        go = stall.check(E, q)
        if go is False:
            break
        if go is not True:
            q, it = go, it + 1
            continue
        qn = None
        if square and E < GN_E and it:
            _, _, dq, info = _dgesv(J, e)
            if info == 0 and float(dq.dot(dq)) <= ms2:
                qn = q + dq
        if qn is None:
            qn = _limited_step(q, J, e, c * E + w, P, A, S.max_step)
            if qn is None:
                break
        it += 1
        q = qn
    return AttemptResult(q, it, math.sqrt(pe2), math.sqrt(re2), False, (J0,))
