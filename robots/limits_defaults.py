r"""Default acceleration and jerk limits for robots whose files give none.

A URDF has position, velocity and effort limits but never acceleration or jerk
limits; planning with ``inf`` there gives velocity steps. armtrack derives:

* acceleration: ``alim_i = ACCEL_SHARE · τ_max,i / max_q D_ii(q)``, the
  acceleration the joint reaches alone with ``ACCEL_SHARE`` (half) of its torque
  limit, at the worst (largest) joint-space inertia ``D_ii`` over
  ``N_INERTIA_SAMPLES`` configurations sampled uniformly in the joint range (plus
  the home configuration); the other half is left for gravity, Coriolis terms and
  the coupling ``D_ij q̈_j`` of the other joints. Clamped to
  ``[ALIM_MIN, ALIM_MAX]``; ``ALIM_FALLBACK`` where the torque limit is absent or
  the inertia is zero.
* jerk: ``jlim_i = alim_i / JERK_RAMP_TIME``, full acceleration reached in
  ``JERK_RAMP_TIME`` (50 ms).

Every limit's origin is recorded in ``robot.limits_source``.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

Array = NDArray[np.float64]

#: Share of a joint's torque limit spent on accelerating that joint.
ACCEL_SHARE = 0.5
#: Configurations sampled (seeded, reproducible) for the worst-case inertia.
N_INERTIA_SAMPLES = 64
#: Bounds of a derived acceleration limit [rad/s² or m/s²].
ALIM_MIN, ALIM_MAX = 0.5, 25.0
#: Acceleration limit where no torque limit or no inertia is given [rad/s² or m/s²].
ALIM_FALLBACK = 10.0
#: Time to ramp from zero to full acceleration: jlim = alim / JERK_RAMP_TIME [s].
JERK_RAMP_TIME = 0.05

SOURCE_DERIVED_ACC = (
    f"derived: {ACCEL_SHARE} x effort limit / worst-case inertia D_ii over "
    f"{N_INERTIA_SAMPLES} sampled configurations, clamped to [{ALIM_MIN}, {ALIM_MAX}]"
)
SOURCE_DERIVED_JERK = f"derived: acceleration limit / {JERK_RAMP_TIME} s"


def worst_inertia(model: pin.Model, lo: Array, hi: Array, q_home: Array) -> Array:
    """Return (n,) ``max_q D_ii(q)`` over seeded uniform samples in ``[lo, hi]``.

    Args:
        model: the pinocchio model (nq = nv = n).
        lo: (n,) finite lower sampling bounds [rad or m].
        hi: (n,) finite upper sampling bounds [rad or m].
        q_home: (n,) a configuration always included.
    """
    data = model.createData()
    rng = np.random.default_rng(0)
    worst = np.diag(pin.crba(model, data, q_home)).copy()
    for _ in range(N_INERTIA_SAMPLES):
        q = rng.uniform(lo, hi)
        worst = np.maximum(worst, np.diag(pin.crba(model, data, q)))
    return worst


def derived_limits(
    model: pin.Model, lo: Array, hi: Array, q_home: Array
) -> tuple[Array, Array, list[int]]:
    """Return ``(alim, jlim, fallback joints)`` derived as the module says.

    Args:
        model: the pinocchio model, its ``effortLimit`` inf where not given.
        lo: (n,) finite lower sampling bounds [rad or m].
        hi: (n,) finite upper sampling bounds [rad or m].
        q_home: (n,) home configuration.

    Returns:
        (n,) acceleration limits, (n,) jerk limits, and the 0-based indices of the
        joints that got ``ALIM_FALLBACK`` (no torque limit or zero inertia).
    """
    tau = np.asarray(model.effortLimit, dtype=float)
    inertia = worst_inertia(model, lo, hi, q_home)
    ok = np.isfinite(tau) & (tau > 0) & (inertia > 0)
    alim = np.full(model.nv, ALIM_FALLBACK)
    alim[ok] = np.clip(ACCEL_SHARE * tau[ok] / inertia[ok], ALIM_MIN, ALIM_MAX)
    return alim, alim / JERK_RAMP_TIME, [int(i) for i in np.flatnonzero(~ok)]
