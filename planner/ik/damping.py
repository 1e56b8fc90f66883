r"""Damped least-squares steps and the damping policies of :func:`planner.ik`.

Every policy except ``"selective"`` takes the step

.. math:: \Delta q = J^\top (J J^\top + \lambda^2 I)^{-1} e
          = (J^\top J + \lambda^2 I)^{-1} J^\top e

(the second form when n ≤ rows: the smaller Gram matrix), the minimiser of
``‖J Δq − e‖² + λ² ‖Δq‖²``. Its norm is at most ``‖e‖ / (2λ)`` for λ > 0 whatever
the rank of J, so it stays bounded at a singularity. The policies differ in λ²:

* :class:`ErrorDamping` (Sugihara 2011, Levenberg–Marquardt):
  ``λ² = c ‖e‖² + w`` — large errors get short steps, small errors Gauss–Newton
  steps; never singular since ``λ² ≥ w > 0``.
* :class:`AdaptiveDamping` (Nakamura–Hanafusa 1986, Chiaverini 1997):
  ``λ² = λ_max² (1 − (σ_min/ε)²)`` for ``σ_min < ε`` and 0 otherwise (plus a
  floor ``w``) — undamped Newton away from singularities.
* :class:`FixedDamping`: ``λ² = λ² + w``.
* :class:`SelectiveDamping` (Buss & Kim 2005, SDLS): no single λ; each singular
  direction's joint change is clamped (:func:`sdls_step`).

Each policy is a frozen dataclass with ``step(J, e, err2, sigma_min)``: the
joint step for the task Jacobian ``J`` (m, n), error ``e`` (m,), squared error
norm ``err2 = eᵀe`` and σ_min of J. The Newton attempts of :mod:`planner.ik`
call exactly these; :func:`dls_step`, :func:`adaptive_damping` and
:func:`sdls_step` are the same formulas with their arguments validated.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Any, ClassVar, Protocol

import numpy as np
from numpy.typing import NDArray
from scipy.linalg import blas, lapack

from robots.errors import InvalidArgument
from robots.validation import as_scalar, as_vector

Array = NDArray[np.float64]

_dsyrk = blas.dsyrk
_dposv = lapack.dposv

#: names of the policies accepted by ``ik(damping=...)``
POLICIES = ("error", "adaptive", "fixed", "selective")


@functools.lru_cache(maxsize=16)
def unit(k: int) -> Array:
    """Return the read-only k×k identity."""
    eye = np.eye(k)
    eye.setflags(write=False)
    return eye


def solve_damped(J: Array, e: Array, lam2: float) -> Array:
    """Return ``Jᵀ (J Jᵀ + λ² I)⁻¹ e`` for λ² > 0 (unvalidated core).

    Forms the smaller damped Gram matrix in one BLAS call (``dsyrk``:
    ``λ² I + J Jᵀ`` or ``λ² I + Jᵀ J``, upper triangle) and solves it by
    Cholesky (LAPACK ``dposv``); where it is numerically not positive
    definite, takes the pseudo-inverse step.

    Args:
        J: (m, n) Jacobian.
        e: (m,) task error.
        lam2: λ² > 0.

    Returns:
        (n,) joint step.
    """
    m, n = J.shape
    # (the f2py wrappers are called with positional flags, cheaper than
    # keywords: dsyrk(alpha, a, beta, c) = alpha a aᵀ + beta c, so Jᵀ gives
    # JᵀJ without a transposed copy; dposv(a, b, lower=0, overwrite_a=1
    # [, overwrite_b=1]) may overwrite the fresh Gram matrix and right-hand side)
    if n <= m:
        _, dq, info = _dposv(_dsyrk(1.0, J.T, lam2, unit(n)), J.T.dot(e), 0, 1, 1)
    else:
        _, x, info = _dposv(_dsyrk(1.0, J, lam2, unit(m)), e, 0, 1)
        dq = J.T.dot(x)
    if info != 0:
        dq = np.linalg.lstsq(J, e, rcond=1e-10)[0]
    return dq


def adaptive_lam2(sigma: float, threshold: float, lam_max: float) -> float:
    r"""Return λ² of the adaptive policy: ``λ_max² (1 − (σ/ε)²)`` below ε, else 0."""
    if sigma >= threshold:
        return 0.0
    r = sigma / threshold
    return lam_max * lam_max * (1.0 - r * r)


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
    return solve_damped(J, e, lam * lam)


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
        threshold: ε, the σ_min below which damping starts (> 0): the damping
            onset, not the singularity threshold of the reports.
        lam_max: λ at σ = 0 (≥ 0).

    Returns:
        λ (≥ 0).

    Raises:
        InvalidArgument: negative or non-finite arguments.
    """
    sigma = as_scalar(sigma, "sigma", nonnegative=True)
    threshold = as_scalar(threshold, "threshold", positive=True)
    lam_max = as_scalar(lam_max, "lam_max", nonnegative=True)
    return math.sqrt(adaptive_lam2(sigma, threshold, lam_max))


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


class DampingPolicy(Protocol):
    """What a Newton attempt asks of a damping policy.

    ``needs_sigma``: whether ``step`` uses σ_min (the attempt computes it then).
    """

    needs_sigma: ClassVar[bool]

    def step(self, J: Array, e: Array, err2: float, sigma_min: float) -> Array:
        """Return the (n,) joint step for J (m, n), e (m,), ‖e‖², σ_min(J)."""
        ...


@dataclass(frozen=True)
class ErrorDamping:
    """Levenberg–Marquardt damping ``λ² = gain ‖e‖² + floor`` (Sugihara 2011).

    Attributes:
        gain: the factor c (> 0).
        floor: the constant w (≥ 0) [units of J²].
    """

    needs_sigma: ClassVar[bool] = False
    gain: float = 0.05
    floor: float = 1e-9

    def lam2(self, err2: float) -> float:
        """Return λ² for the squared error norm ``err2``."""
        return self.gain * err2 + self.floor

    def step(self, J: Array, e: Array, err2: float, sigma_min: float) -> Array:
        """Return the damped step (see :class:`DampingPolicy`)."""
        return solve_damped(J, e, self.lam2(err2))


@dataclass(frozen=True)
class AdaptiveDamping:
    """σ_min-adaptive damping (Nakamura–Hanafusa, Chiaverini): :func:`adaptive_lam2`.

    Attributes:
        onset: ε, the σ_min below which damping starts (> 0).
        lam_max: λ at σ_min = 0 (≥ 0).
        floor: added to λ² (> 0 keeps the solve regular at σ_min ≥ ε).
    """

    needs_sigma: ClassVar[bool] = True
    onset: float = 0.01
    lam_max: float = 0.02
    floor: float = 1e-12

    def step(self, J: Array, e: Array, err2: float, sigma_min: float) -> Array:
        """Return the damped step (see :class:`DampingPolicy`)."""
        lam2 = adaptive_lam2(sigma_min, self.onset, self.lam_max) + self.floor
        return solve_damped(J, e, lam2)


@dataclass(frozen=True)
class FixedDamping:
    """Constant damping ``λ² = lam² + floor``."""

    needs_sigma: ClassVar[bool] = False
    lam: float = 0.02
    floor: float = 1e-12

    def step(self, J: Array, e: Array, err2: float, sigma_min: float) -> Array:
        """Return the damped step (see :class:`DampingPolicy`)."""
        return solve_damped(J, e, self.lam * self.lam + self.floor)


@dataclass(frozen=True)
class SelectiveDamping:
    """Selectively damped least squares (:func:`sdls_step`) with ``gamma_max``."""

    needs_sigma: ClassVar[bool] = False
    gamma_max: float = 1.0

    def step(self, J: Array, e: Array, err2: float, sigma_min: float) -> Array:
        """Return the SDLS step (see :class:`DampingPolicy`)."""
        return sdls_step(J, e, self.gamma_max)


def make_policy(
    name: str,
    *,
    lam: float,
    min_damping: float,
    error_gain: float,
    max_step: float,
    onset: float,
) -> DampingPolicy:
    """Return the policy object of ``ik(damping=name, ...)`` (arguments checked)."""
    if name == "error":
        return ErrorDamping(error_gain, min_damping)
    if name == "adaptive":
        return AdaptiveDamping(onset, lam)
    if name == "fixed":
        return FixedDamping(lam)
    if name == "selective":
        return SelectiveDamping(max_step)
    raise InvalidArgument(
        f"damping must be one of {POLICIES}, got {name!r}", argument="damping"
    )
