r"""Cartesian tool paths: one :class:`LinePath` and one :class:`ArcPath`, vectorised.

Both paths are parameterised by ``s ∈ [0, 1]`` and move the orientation on the
geodesic (slerp) from the start rotation ``R₀`` to the end rotation ``R₁``:

.. math:: R(s) = R_0 \exp(s\,[\omega]_\times), \qquad
          \omega = \log(R_0^\top R_1) \in \mathbb{R}^3,

evaluated for all samples at once by Rodrigues' formula
``exp([θa]×) = I + sin θ [a]× + (1 − cos θ) [a]×²`` (``R₀[a]×`` and
``R₀[a]×²`` computed once per path) (Shoemake 1985; this is
scipy's ``Slerp`` between two key rotations, without one object per call).
The position moves on the segment ``p₀ + s (p₁ − p₀)`` (:class:`LinePath`) or on
the circle through three points ``c + r (cos φ e₀ + sin φ e₁)``, ``φ = s·sweep``
(:class:`ArcPath`, circumcentre from the cross-product formula).

Rotation vectors and angles of batches of rotation matrices go through unit
quaternions (Shepperd's method, stable for every angle up to π):
``θ = 2 atan2(‖q_v‖, |q_w|)``.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from robots.errors import InvalidArgument

Array = NDArray[np.float64]

#: Metres per radian of the orientation term in the nearest point of a line.
ROT_WEIGHT = 1e-6


# ------------------------------------------------------------ rotation helpers
def quaternions(R: Array) -> Array:
    """Return (m, 4) unit quaternions ``(x, y, z, w)``, ``w ≥ 0``, of (m, 3, 3) R.

    Shepperd's method: the largest of ``1 + tr R`` and ``1 + 2 R_ii − tr R``
    selects a well-conditioned formula for each matrix.
    """
    R = np.asarray(R, dtype=float).reshape(-1, 3, 3)
    d = np.stack([R[:, 0, 0], R[:, 1, 1], R[:, 2, 2]], axis=1)
    tr = d.sum(axis=1)
    cand = np.concatenate([1.0 + 2.0 * d - tr[:, None], (1.0 + tr)[:, None]], 1)
    k = cand.argmax(axis=1)
    # column k of the symmetric matrix 4 q qᵀ (x, y, z, w order), for each pivot
    r01, r10 = R[:, 0, 1], R[:, 1, 0]
    r02, r20 = R[:, 0, 2], R[:, 2, 0]
    r12, r21 = R[:, 1, 2], R[:, 2, 1]
    Q = np.empty((R.shape[0], 4, 4))
    Q[:, [0, 1, 2, 3], [0, 1, 2, 3]] = cand
    Q[:, 0, 1] = Q[:, 1, 0] = r01 + r10
    Q[:, 0, 2] = Q[:, 2, 0] = r02 + r20
    Q[:, 1, 2] = Q[:, 2, 1] = r12 + r21
    Q[:, 0, 3] = Q[:, 3, 0] = r21 - r12
    Q[:, 1, 3] = Q[:, 3, 1] = r02 - r20
    Q[:, 2, 3] = Q[:, 3, 2] = r10 - r01
    q = Q[np.arange(R.shape[0]), :, k]
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    q[q[:, 3] < 0] *= -1.0
    return q


def rotvecs(R: Array) -> Array:
    """Return (m, 3) rotation vectors (axis × angle, angle ≤ π) of (m, 3, 3) R [rad]."""
    q = quaternions(R)
    v = q[:, :3]
    nv = np.linalg.norm(v, axis=1)
    ang = 2.0 * np.arctan2(nv, q[:, 3])
    # θ / sin(θ/2) → 2 as θ → 0 (series 2 + θ²/12)
    scale = np.where(nv > 1e-8, ang / np.maximum(nv, 1e-300), 2.0 + ang * ang / 12.0)
    return v * scale[:, None]


def rot_angles(R: Array) -> Array:
    """Return (m,) rotation angles ∈ [0, π] of (m, 3, 3) rotation matrices [rad].

    ``θ = atan2(½‖vee(R − Rᵀ)‖, ½(tr R − 1))``: sin θ and cos θ from the
    antisymmetric and symmetric parts, accurate at every angle.
    """
    R = np.asarray(R, dtype=float).reshape(-1, 3, 3)
    vx = R[:, 2, 1] - R[:, 1, 2]
    vy = R[:, 0, 2] - R[:, 2, 0]
    vz = R[:, 1, 0] - R[:, 0, 1]
    tr = R[:, 0, 0] + R[:, 1, 1] + R[:, 2, 2]
    return np.arctan2(0.5 * np.sqrt(vx * vx + vy * vy + vz * vz), 0.5 * (tr - 1.0))


def rotvec(R: Array) -> Array:
    """Return the (3,) rotation vector of one 3x3 rotation matrix [rad]."""
    return rotvecs(R)[0]


class Slerp:
    """Geodesic interpolation ``R(s) = R₀ exp(s log(R₀ᵀ R₁))`` of two rotations.

    Args:
        R0: 3x3 start rotation.
        R1: 3x3 end rotation.

    Attributes:
        omega: (3,) rotation vector ``log(R₀ᵀ R₁)`` [rad].
        angle: ``‖omega‖``, the swept angle [rad].
    """

    def __init__(self, R0: Array, R1: Array) -> None:
        self.R0 = np.array(R0, dtype=float)
        self.omega = rotvec(self.R0.T @ R1)
        self.angle = float(np.linalg.norm(self.omega))
        # R(s) = R0 + sin(sθ) R0 K + (1 − cos(sθ)) R0 K², K = [ω/θ]×
        a = self.omega / max(self.angle, 1e-300)
        K = np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])
        self._R0K = self.R0 @ K
        self._R0K2 = self._R0K @ K

    def __call__(self, s: Array) -> Array:
        """Return (m, 3, 3) rotations at the (m,) parameters ``s``."""
        ang = np.asarray(s, dtype=float).reshape(-1, 1, 1) * self.angle
        return self.R0 + np.sin(ang) * self._R0K + (1.0 - np.cos(ang)) * self._R0K2


def _assemble(R: Array, p: Array) -> Array:
    out = np.zeros((R.shape[0], 4, 4))
    out[:, :3, :3] = R
    out[:, :3, 3] = p
    out[:, 3, 3] = 1.0
    return out


class _SlerpPath:
    """Shared part of the paths: slerped orientation, poses, step length."""

    T0: Array
    T1: Array
    slerp: Slerp

    def positions(self, s: Array) -> Array:  # pragma: no cover - abstract
        raise NotImplementedError

    def position_length(self) -> float:  # pragma: no cover - abstract
        raise NotImplementedError

    def nearest(
        self, p: Array, R: Array, lo: Array, hi: Array
    ) -> Array:  # pragma: no cover - abstract
        """Return (m,) ``s ∈ [lo, hi]`` of the path point nearest each tool pose."""
        raise NotImplementedError

    def poses(self, s: Any) -> Array:
        """Return (m, 4, 4) tool poses at the (m,) path parameters ``s``."""
        s = np.asarray(s, dtype=float).ravel()
        return _assemble(self.slerp(s), self.positions(s))

    def __call__(self, s: Any) -> Array:
        return self.poses(s)

    def length(self, rot_scale: float) -> float:
        """Return the step measure ``position length + rot_scale·angle`` [m]."""
        return self.position_length() + rot_scale * self.slerp.angle


class LinePath(_SlerpPath):
    """Straight tool line ``T0 → T1``: position on the segment, slerped orientation.

    Args:
        T0: 4x4 start pose.
        T1: 4x4 end pose.
    """

    def __init__(self, T0: Array, T1: Array) -> None:
        self.T0 = np.array(T0, dtype=float)
        self.T1 = np.array(T1, dtype=float)
        self.p0 = self.T0[:3, 3].copy()
        self.dp = self.T1[:3, 3] - self.p0
        self.slerp = Slerp(self.T0[:3, :3], self.T1[:3, :3])

    def positions(self, s: Array) -> Array:
        """Return (m, 3) positions ``p₀ + s (p₁ − p₀)`` [m]."""
        return self.p0 + np.asarray(s, dtype=float).reshape(-1, 1) * self.dp

    def position_length(self) -> float:
        """Return ``‖p₁ − p₀‖`` [m]."""
        return float(np.linalg.norm(self.dp))

    def nearest(self, p: Array, R: Array, lo: Array, hi: Array) -> Array:
        r"""Return (m,) ``s ∈ [lo, hi]`` of the line point nearest each tool pose.

        Minimises ``‖p(s) − p‖² + w² ‖s ω − log(R₀ᵀ R)‖²`` (w = :data:`ROT_WEIGHT`:
        the orientation decides only where the line barely moves the position;
        the rotation term is the geodesic distance to first order, exact on the
        geodesic). Quadratic in s: the minimiser is closed form, and clipping it
        to the window is exact (convex).

        Args:
            p: (m, 3) tool positions [m].
            R: (m, 3, 3) tool rotations.
            lo: (m,) lower ends of the windows.
            hi: (m,) upper ends of the windows.
        """
        num = (p - self.p0) @ self.dp
        den = float(self.dp @ self.dp)
        sl = self.slerp
        w2 = ROT_WEIGHT * ROT_WEIGHT
        # the orientation term, unless it cannot change s in double precision
        if w2 * sl.angle * sl.angle > 1e-16 * den:
            v = rotvecs(np.einsum("ji,mjk->mik", sl.R0, R))
            num = num + w2 * (v @ sl.omega)
            den += w2 * sl.angle * sl.angle
        return np.clip(num / den, lo, hi)


def arc_geometry(p0: Array, p1: Array, p2: Array) -> tuple[Array, float, Array, Array]:
    """Return centre, radius, in-plane unit axes (e0, e1) and sweep of the arc.

    The arc starts at ``p0``, passes ``p1`` and ends at ``p2``; points are
    ``c + r (cos φ e0 + sin φ e1)``, φ from 0 to the sweep angle.

    Returns:
        ``(centre (3,), r, E (2, 3), angles (2,))`` with ``angles = (φ_via, sweep)``.

    Raises:
        InvalidArgument: the three points are (nearly) collinear.
    """
    a = p1 - p0
    b = p2 - p0
    nrm = np.cross(a, b)
    nn = float(nrm @ nrm)
    if nn < 1e-14 * max(float(a @ a) * float(b @ b), 1e-30):
        raise InvalidArgument(
            "via and target must not be collinear with the start position (a "
            "circle needs three non-collinear points); use lin for a line",
            argument="via",
        )
    centre = p0 + (
        np.cross(nrm, a) * float(b @ b) + np.cross(b, nrm) * float(a @ a)
    ) / (2 * nn)
    r = float(np.linalg.norm(p0 - centre))
    e0 = (p0 - centre) / r
    axis = nrm / math.sqrt(nn)
    e1 = np.cross(axis, e0)

    def ang(p: Array) -> float:
        v = p - centre
        phi = math.atan2(float(v @ e1), float(v @ e0))
        return phi if phi >= 0 else phi + 2 * math.pi

    sweep = ang(p2)
    return centre, r, np.stack([e0, e1]), np.array([ang(p1), sweep])


class ArcPath(_SlerpPath):
    """Circular tool arc ``T0 → Tv → T1`` with slerped orientation.

    The orientation is slerped from T0 to T1 over the swept angle; the via pose's
    orientation is not imposed (only its position defines the circle).

    Args:
        T0: 4x4 start pose.
        Tv: 4x4 pose whose position lies on the arc.
        T1: 4x4 end pose.

    Raises:
        InvalidArgument: the three positions are collinear.
    """

    def __init__(self, T0: Array, Tv: Array, T1: Array) -> None:
        self.T0 = np.array(T0, dtype=float)
        self.T1 = np.array(T1, dtype=float)
        self.centre, self.radius, self.E, angs = arc_geometry(
            self.T0[:3, 3], np.asarray(Tv, dtype=float)[:3, 3], self.T1[:3, 3]
        )
        self.sweep = float(angs[1])
        self.slerp = Slerp(self.T0[:3, :3], self.T1[:3, :3])

    def positions(self, s: Array) -> Array:
        """Return (m, 3) positions ``c + r (cos φ e₀ + sin φ e₁)``, ``φ = s·sweep``."""
        phi = np.asarray(s, dtype=float).reshape(-1, 1) * self.sweep
        return self.centre + self.radius * (
            np.cos(phi) * self.E[0] + np.sin(phi) * self.E[1]
        )

    def position_length(self) -> float:
        """Return the arc length ``r · sweep`` [m]."""
        return self.radius * self.sweep

    def nearest(self, p: Array, R: Array, lo: Array, hi: Array) -> Array:
        """Return (m,) ``s ∈ [lo, hi]`` of the arc point nearest each tool position.

        The in-plane angle of each position (closed form), clipped to the
        window; on a circle the clipped angle may sit at the wrong end of the
        window, so the window end nearer by position is taken where it is.

        Args:
            p: (m, 3) tool positions [m].
            R: (m, 3, 3) tool rotations (unused: an arc always moves the
                position).
            lo: (m,) lower ends of the windows.
            hi: (m,) upper ends of the windows.
        """
        v = p - self.centre
        phi = np.arctan2(v @ self.E[1], v @ self.E[0])
        phi = np.where(phi < 0.0, phi + 2.0 * math.pi, phi)
        cand = np.stack([np.clip(phi / self.sweep, lo, hi), lo, hi])
        d = ((self.positions(cand.ravel()) - np.tile(p, (3, 1))) ** 2).sum(axis=1)
        return cand[d.reshape(3, -1).argmin(axis=0), np.arange(p.shape[0])]


class SampledPath:
    """Poses between given samples: a :class:`LinePath` piece between neighbours.

    Args:
        poses: (m, 4, 4) tool poses.
        s: (m,) increasing path parameters of the poses.
    """

    def __init__(self, poses: Array, s: Array) -> None:
        self.s = np.asarray(s, dtype=float)
        self.pieces = [LinePath(poses[i], poses[i + 1]) for i in range(self.s.size - 1)]

    def __call__(self, s: Any) -> Array:
        """Return (m, 4, 4) poses at the (m,) path parameters ``s``."""
        s = np.asarray(s, dtype=float).ravel()
        k = np.clip(np.searchsorted(self.s, s, side="right") - 1, 0, self.s.size - 2)
        f = (s - self.s[k]) / (self.s[k + 1] - self.s[k])
        return np.concatenate(
            [self.pieces[i].poses(f[j : j + 1]) for j, i in enumerate(k)]
        )


def midpoint(T0: Array, T1: Array) -> Array:
    """Return the 4x4 pose halfway on the line (and slerp) from T0 to T1."""
    return LinePath(T0, T1).poses(np.array([0.5]))[0]
