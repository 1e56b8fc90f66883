r"""Drive arrangements of the planar two-link arm that are not serial DH chains.

Spong, Hutchinson & Vidyasagar, *Robot Modeling and Control*, §7.4 (and the
source material's "drive arrangements"): the remotely driven (belt-driven) arm
and the parallelogram five-bar linkage. Both are
:class:`~robots.lagrangian.LagrangianModel` s with the dynamics interface of
:class:`~robots.Robot`. Planar arms move in the vertical x0–y0 plane, gravity
``(0, -g0, 0)``, angles measured from +x0; ``e(x) = (cos x, sin x)``.

The symbolic derivation runs once per process on first construction and is
cached (parameters stay symbols of the compiled functions), so building a model
afterwards costs microseconds and importing this module does not import sympy.

Derivations (checked by ``tests/robots/test_drives.py`` against independent
closed forms and against the DH model):

* **remote_2link** — coordinates the absolute link angles ``p1 = q1``,
  ``p2 = q1 + q2``. COMs ``lc1 e(p1)`` and ``l1 e(p1) + lc2 e(p2)``; link 2 rotates
  with ``ṗ2`` (absolute), so with ``e'(a)·e'(b) = cos(a − b)``

  .. math::
      D(p) = \begin{bmatrix} m_1 l_{c1}^2 + m_2 l_1^2 + I_1 &
                             m_2 l_1 l_{c2}\cos(p_2 - p_1) \\
                             m_2 l_1 l_{c2}\cos(p_2 - p_1) & m_2 l_{c2}^2 + I_2
             \end{bmatrix},\quad
      V = g_0\,(m_1 l_{c1} \sin p_1 + m_2 (l_1 \sin p_1 + l_{c2} \sin p_2)).

  The motor of link 2 sits on the base and drives it through a 1:1 belt, so the
  motor angles are ``p1, p2`` and the generalized forces are the motor torques.
  Since d11, d22 are constant, ``c121 = c211 = c122 = c212 = 0`` (no ṗ1ṗ2 term)
  while ``c221 = ∂d12/∂p2 = −m2 l1 lc2 sin(p2 − p1)`` and ``c112 = −c221``
  (centrifugal terms) remain.
* **five_bar** — links 1 and 3 rotate with ``q̇1``, links 2 and 4 with ``q̇2``;
  COMs ``lc1 e(q1)``, ``lc2 e(q2)``, ``l2 e(q2) + lc3 e(q1)``,
  ``l1 e(q1) − lc4 e(q2)``:

  .. math::
      d_{11} = m_1 l_{c1}^2 + m_3 l_{c3}^2 + m_4 l_1^2 + I_1 + I_3,\quad
      d_{22} = m_2 l_{c2}^2 + m_3 l_2^2 + m_4 l_{c4}^2 + I_2 + I_4,

      d_{12} = (m_3 l_2 l_{c3} - m_4 l_1 l_{c4}) \cos(q_2 - q_1),

  so D is diagonal, and C = 0 (its only source is d12), exactly when
  ``m3 l2 lc3 = m4 l1 lc4`` (Spong's decoupling condition). Then each joint sees
  a constant inertia and a gravity torque of its own angle only.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from functools import cache
from typing import TYPE_CHECKING, Any

from .errors import InvalidArgument
from .lagrangian import LagrangianModel
from .validation import as_scalar

if TYPE_CHECKING:
    from .symbolic import CompiledDynamics, EquationsOfMotion

PI = math.pi

_REMOTE_PARAMS = ("l1", "l2", "lc1", "lc2", "m1", "m2", "I1", "I2", "g0")
_FIVE_BAR_PARAMS = (
    "l1",
    "l2",
    "lc1",
    "lc2",
    "lc3",
    "lc4",
    "m1",
    "m2",
    "m3",
    "m4",
    "I1",
    "I2",
    "I3",
    "I4",
    "g0",
)


def _check(values: dict[str, Any]) -> dict[str, float]:
    """Validate: lengths and masses > 0, inertias >= 0, g0 finite."""
    out = {}
    for name, v in values.items():
        if name == "g0":
            out[name] = as_scalar(v, name)
        elif name.startswith("I"):
            out[name] = as_scalar(v, name, nonnegative=True)
        else:
            out[name] = as_scalar(v, name, positive=True)
    return out


def _flag(value: Any, name: str) -> bool:
    if not isinstance(value, bool):
        raise InvalidArgument(
            f"{name} must be True or False, got {value!r}", argument=name
        )
    return value


def _decoupling_lc4(values: dict[str, float], given: bool) -> float:
    """Return ``lc4 = m3 l2 lc3 / (m4 l1)``; refuse a given lc4 that differs."""
    need = values["m3"] * values["l2"] * values["lc3"] / (values["m4"] * values["l1"])
    if given and not math.isclose(values["lc4"], need, rel_tol=1e-12):
        raise InvalidArgument(
            f"lc4 must be m3*l2*lc3/(m4*l1) = {need:g} with decoupled=True (or "
            f"omitted), got {values['lc4']:g}",
            argument="lc4",
        )
    return need


def _planar_model(
    equations: tuple[EquationsOfMotion, CompiledDynamics],
    values: dict[str, float],
    name: str,
    factory: Callable[..., LagrangianModel],
    factory_kwargs: dict[str, Any],
) -> LagrangianModel:
    """Return the model of a two-motor arm in the vertical x0–y0 plane.

    Gravity ``(0, -g0, 0)``; limits ±π rad, π rad/s, 4π rad/s² on both
    coordinates. ``values`` holds every checked parameter; the model keeps those
    that appear in D or V.
    """
    eom, compiled = equations
    names = {p.name for p in eom.params}
    return LagrangianModel.from_equations(
        eom,
        {k: v for k, v in values.items() if k in names},
        compiled=compiled,
        name=name,
        gravity_vector=(0.0, -values["g0"], 0.0),
        qlim=[(-PI, PI), (-PI, PI)],
        vlim=PI,
        alim=4 * PI,
        factory=factory,
        factory_kwargs=factory_kwargs,
    )


@cache
def _remote_equations() -> tuple[EquationsOfMotion, CompiledDynamics]:
    from . import symbolic
    from .symbolic import sp

    l1, l2, lc1, lc2, m1, m2, I1, I2, g0 = sp.symbols(
        " ".join(_REMOTE_PARAMS), positive=True
    )
    p1, p2 = sp.symbols("p1 p2", real=True)

    def e(x: Any) -> list[Any]:
        return [sp.cos(x), sp.sin(x)]

    bodies = [
        (m1, [lc1 * c for c in e(p1)], I1, [1, 0]),
        (m2, [l1 * a + lc2 * b for a, b in zip(e(p1), e(p2), strict=True)], I2, [0, 1]),
    ]
    D, V = symbolic.bodies_energy([p1, p2], bodies, [0, -g0])
    eom = symbolic.lagrangian(D, V, [p1, p2], qd=["pd1", "pd2"], qdd=["pdd1", "pdd2"])
    return eom, symbolic.compile_dynamics(eom)


@cache
def _five_bar_equations(
    decoupled: bool,
) -> tuple[EquationsOfMotion, CompiledDynamics]:
    from . import symbolic
    from .symbolic import sp

    (l1, l2, lc1, lc2, lc3, lc4, m1, m2, m3, m4, I1, I2, I3, I4, g0) = sp.symbols(
        " ".join(_FIVE_BAR_PARAMS), positive=True
    )
    q1, q2 = sp.symbols("q1 q2", real=True)

    def e(x: Any) -> list[Any]:
        return [sp.cos(x), sp.sin(x)]

    e1, e2 = e(q1), e(q2)
    bodies = [
        (m1, [lc1 * a for a in e1], I1, [1, 0]),
        (m2, [lc2 * b for b in e2], I2, [0, 1]),
        (m3, [l2 * b + lc3 * a for a, b in zip(e1, e2, strict=True)], I3, [1, 0]),
        (m4, [l1 * a - lc4 * b for a, b in zip(e1, e2, strict=True)], I4, [0, 1]),
    ]
    D, V = symbolic.bodies_energy([q1, q2], bodies, [0, -g0])
    if decoupled:
        # Substitute the condition symbolically so d12 cancels exactly (= 0).
        rep = {lc4: m3 * l2 * lc3 / (m4 * l1)}
        D = D.xreplace(rep).applyfunc(sp.expand)
        V = sp.expand(V.xreplace(rep))
    eom = symbolic.lagrangian(D, V, [q1, q2])
    return eom, symbolic.compile_dynamics(eom)


def remote_2link(
    l1: float = 1.0,
    l2: float = 1.0,
    lc1: float = 0.5,
    lc2: float = 0.5,
    m1: float = 1.0,
    m2: float = 1.0,
    I1: float = 1.0 / 12.0,
    I2: float = 1.0 / 12.0,
    g0: float = 9.81,
) -> LagrangianModel:
    """Return the remotely driven (belt-driven) planar two-link arm (Spong §7.4).

    Motor 2 sits on the base and drives link 2 through a 1:1 belt. Coordinates
    are the absolute link angles ``p1 = q1``, ``p2 = q1 + q2`` [rad] (from +x0);
    the torques are the motor torques [N·m]. D, V as in the module docstring: no
    ṗ1ṗ2 (Coriolis) term, centrifugal terms remain. Same defaults as
    :func:`robots.models.planar_2r` (uniform 1 m, 1 kg rods, I = m l²/12), limits
    ±π, π rad/s, 4π rad/s².

    Args:
        l1: length of link 1 [m] (> 0).
        l2: length of link 2 [m] (> 0; it does not enter the dynamics).
        lc1: distance of link 1's COM from joint 1 along the link [m] (> 0).
        lc2: distance of link 2's COM from joint 2 along the link [m] (> 0).
        m1: mass of link 1 [kg] (> 0).
        m2: mass of link 2 [kg] (> 0).
        I1: inertia of link 1 about its COM, normal to the plane [kg·m²] (>= 0).
        I2: inertia of link 2 about its COM, normal to the plane [kg·m²] (>= 0).
        g0: gravity magnitude [m/s²], acting along −y0.

    Returns:
        A :class:`~robots.lagrangian.LagrangianModel` with ``n = 2``.

    Raises:
        InvalidArgument: a length or mass <= 0, an inertia < 0, a non-finite value.
    """
    values = _check(
        dict(l1=l1, l2=l2, lc1=lc1, lc2=lc2, m1=m1, m2=m2, I1=I1, I2=I2, g0=g0)
    )
    return _planar_model(
        _remote_equations(), values, "remote_2link", remote_2link, values
    )


def five_bar(
    l1: float = 1.0,
    l2: float = 1.0,
    lc1: float = 0.5,
    lc2: float = 0.5,
    lc3: float = 0.5,
    lc4: float | None = None,
    m1: float = 1.0,
    m2: float = 1.0,
    m3: float = 1.0,
    m4: float = 1.0,
    I1: float = 1.0 / 12.0,
    I2: float = 1.0 / 12.0,
    I3: float = 1.0 / 12.0,
    I4: float = 1.0 / 12.0,
    g0: float = 9.81,
    *,
    decoupled: bool = False,
) -> LagrangianModel:
    """Return the parallelogram five-bar arm (Spong §7.4), both motors at the base.

    Link 1 (length l1, angle q1) and link 2 (length l2, angle q2) are driven at the
    base; link 3 pivots at the end of link 2 and stays parallel to link 1 (COM at
    ``l2 e(q2) + lc3 e(q1)``); link 4 pivots at the end of link 1 and stays
    parallel to link 2 (COM at ``l1 e(q1) − lc4 e(q2)``). Coordinates q1, q2 are
    absolute angles from +x0 [rad]; torques are the two motor torques [N·m].

    The dynamics decouple (D diagonal, C = 0) exactly when ``m3 l2 lc3 = m4 l1 lc4``.
    The defaults (uniform 1 m, 1 kg rods, lc3 = 0.5, lc4 = 0.25) are deliberately
    *not* decoupled; ``decoupled=True`` instead sets ``lc4 = m3 l2 lc3 / (m4 l1)``
    (substituted symbolically, so d12 and C are exactly zero).

    Args:
        l1: length of driven link 1 (and of link 3 in the parallelogram) [m] (> 0).
        l2: length of driven link 2 [m] (> 0).
        lc1: COM distance of link 1 from its base joint [m] (> 0).
        lc2: COM distance of link 2 from its base joint [m] (> 0).
        lc3: COM distance of link 3 from its pivot at the end of link 2 [m] (> 0).
        lc4: COM distance of link 4 from its pivot at the end of link 1, measured
            along −e(q2) [m] (> 0); default 0.25, or the decoupling value when
            ``decoupled``.
        m1: mass of link 1 [kg] (> 0).
        m2: mass of link 2 [kg] (> 0).
        m3: mass of link 3 [kg] (> 0).
        m4: mass of link 4 [kg] (> 0).
        I1: inertia of link 1 about its COM [kg·m²] (>= 0).
        I2: inertia of link 2 about its COM [kg·m²] (>= 0).
        I3: inertia of link 3 about its COM [kg·m²] (>= 0).
        I4: inertia of link 4 about its COM [kg·m²] (>= 0).
        g0: gravity magnitude [m/s²], acting along −y0.
        decoupled: choose lc4 to satisfy the decoupling condition.

    Returns:
        A :class:`~robots.lagrangian.LagrangianModel` with ``n = 2``.

    Raises:
        InvalidArgument: a length or mass <= 0, an inertia < 0, a non-finite value,
            or ``decoupled=True`` together with an lc4 that violates the condition.
    """
    given = {**locals(), "lc4": 0.25 if lc4 is None else lc4}
    values = _check({k: given[k] for k in _FIVE_BAR_PARAMS})
    if _flag(decoupled, "decoupled"):
        values["lc4"] = _decoupling_lc4(values, lc4 is not None)
    return _planar_model(
        _five_bar_equations(decoupled),
        values,
        "five_bar_decoupled" if decoupled else "five_bar",
        five_bar,
        {**values, "lc4": None if decoupled else values["lc4"], "decoupled": decoupled},
    )


__all__ = ["five_bar", "remote_2link"]
