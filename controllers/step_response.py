r"""Closed-form step metrics of a second-order loop (no python-control, no sampling).

The set-point loop :math:`K_p / (J s^2 + K_d s + K_p)` is the standard second-order
system with :math:`\omega_n = \sqrt{K_p/J}` and :math:`\zeta = K_d / (2\sqrt{K_p J})`.
Its unit step response from rest is (Ogata, *Modern Control Engineering*, §5-3):

.. math::

    y(t) = 1 - e^{-\zeta\omega_n t}\Bigl(\cos\omega_d t
           + \tfrac{\zeta}{\sqrt{1-\zeta^2}}\sin\omega_d t\Bigr), \quad
           \omega_d = \omega_n\sqrt{1-\zeta^2} \quad (\zeta < 1),

    y(t) = 1 - e^{-\omega_n t}(1 + \omega_n t) \quad (\zeta = 1),

    y(t) = 1 - \frac{s_2 e^{s_1 t} - s_1 e^{s_2 t}}{s_2 - s_1}, \quad
           s_{1,2} = -\omega_n\bigl(\zeta \mp \sqrt{\zeta^2-1}\bigr) \quad (\zeta > 1).

For ζ < 1 the extrema of :math:`y - 1` are at :math:`t_k = k\pi/\omega_d` with
:math:`|y(t_k) - 1| = e^{-\zeta\omega_n t_k}`, so the peak is
:math:`1 + e^{-\pi\zeta/\sqrt{1-\zeta^2}}` at :math:`\pi/\omega_d`, and the 2 %
settling time is the root of :math:`|y - 1| = 0.02` after the last extremum above
0.02. Rise (10 %→90 %) and settling instants are found by bracketed root finding
(``scipy.optimize.brentq``) on the exact :math:`y(t)`, to ~1e-12 relative.
The dictionary keys and definitions are those of ``control.step_info``; for a
monotone response (ζ >= 1) the peak is the final value, reached as t → ∞
(``PeakTime = inf``).
"""

from __future__ import annotations

import math

from scipy.optimize import brentq

__all__ = ["second_order_step_info", "step_value"]

_SETTLE = 0.02  # control.step_info's default SettlingTimeThreshold
_RISE = (0.1, 0.9)  # its default RiseTimeLimits


def step_value(t: float, wn: float, zeta: float) -> float:
    """Return the unit step response y(t) of ``wn² / (s² + 2ζ wn s + wn²)``."""
    if zeta < 1.0:
        s = math.sqrt(1.0 - zeta * zeta)
        wd = wn * s
        return 1.0 - math.exp(-zeta * wn * t) * (
            math.cos(wd * t) + zeta / s * math.sin(wd * t)
        )
    if zeta == 1.0:
        return 1.0 - math.exp(-wn * t) * (1.0 + wn * t)
    r = math.sqrt(zeta * zeta - 1.0)
    s1, s2 = -wn * (zeta - r), -wn * (zeta + r)
    return 1.0 - (s2 * math.exp(s1 * t) - s1 * math.exp(s2 * t)) / (s2 - s1)


def _first_crossing(level: float, wn: float, zeta: float) -> float:
    """First t with y(t) = level (0 < level < 1): y rises monotonically until then."""
    hi = 1.0 / wn
    while step_value(hi, wn, zeta) < level:
        hi *= 2.0
    if zeta < 1.0:  # before the first peak y is increasing
        hi = min(hi, math.pi / (wn * math.sqrt(1.0 - zeta * zeta)))
    return brentq(lambda x: step_value(x, wn, zeta) - level, 0.0, hi, xtol=1e-15)


def _settling(wn: float, zeta: float) -> float:
    """Last t with |y(t) - 1| = 2 %."""
    f = lambda x: abs(step_value(x, wn, zeta) - 1.0) - _SETTLE  # noqa: E731
    if zeta >= 1.0:  # monotone: the one crossing of 0.98
        return _first_crossing(1.0 - _SETTLE, wn, zeta)
    wd = wn * math.sqrt(1.0 - zeta * zeta)
    # the last extremum t_k = kπ/wd whose deviation e^{-ζ wn t_k} exceeds 2 %
    k = math.floor(math.log(1.0 / _SETTLE) * wd / (zeta * wn * math.pi))
    lo, hi = k * math.pi / wd, (k + 1) * math.pi / wd
    return brentq(f, lo, hi, xtol=1e-15)


def second_order_step_info(kp: float, kd: float, inertia: float = 1.0) -> dict:
    """Return ``control.step_info``-style metrics of ``Kp / (J s² + Kd s + Kp)``.

    Args:
        kp: proportional gain, > 0.
        kd: derivative gain, > 0.
        inertia: J, > 0.

    Returns:
        ``RiseTime`` (10–90 %) [s], ``SettlingTime`` (2 %) [s], ``SettlingMin``,
        ``SettlingMax``, ``Overshoot`` [%], ``Undershoot`` [%], ``Peak``,
        ``PeakTime`` [s], ``SteadyStateValue`` (1).
    """
    wn = math.sqrt(kp / inertia)
    zeta = kd / (2.0 * math.sqrt(kp * inertia))
    t10 = _first_crossing(_RISE[0], wn, zeta)
    t90 = _first_crossing(_RISE[1], wn, zeta)
    if zeta < 1.0:
        s = math.sqrt(1.0 - zeta * zeta)
        over = math.exp(-math.pi * zeta / s)
        peak_time = math.pi / (wn * s)
        trough = 1.0 - over * over  # the first minimum after the peak, at 2π/wd
        settling_min = min(_RISE[1], trough)
    else:
        over, peak_time, settling_min = 0.0, math.inf, _RISE[1]
    return {
        "RiseTime": t90 - t10,
        "SettlingTime": _settling(wn, zeta),
        "SettlingMin": settling_min,
        "SettlingMax": 1.0 + over,
        "Overshoot": 100.0 * over,
        "Undershoot": 0.0,
        "Peak": 1.0 + over,
        "PeakTime": peak_time,
        "SteadyStateValue": 1.0,
    }
