r"""Gain design with python-control (the only module that imports ``control``).

Computed torque with an exact model leaves, per joint, the error dynamics of a
double integrator under state feedback,

.. math:: \ddot e = v, \qquad v = -K_p e - K_d \dot e
          \;\Rightarrow\; \ddot e + K_d \dot e + K_p e = 0,

so a natural frequency :math:`\omega_n` [rad/s] and damping ratio :math:`\zeta`
give :math:`K_p = \omega_n^2`, :math:`K_d = 2\zeta\omega_n`;
:func:`design_computed_torque` obtains them with ``control.place`` (``control.acker``
for the repeated poles of ζ = 1) or ``control.lqr``. A set-point step of size Δ
from rest then follows the step response of :math:`K_p / (s^2 + K_d s + K_p)`.

For PD and PD + gravity, joint i sees (ignoring coupling) an inertia
:math:`J_i = D_{ii}(q)`; :func:`design_pd` takes the worst case (largest) over
the configurations of a reference, :math:`K_{p,i} = J_i \omega_n^2`,
:math:`K_{d,i} = 2\zeta\omega_n J_i`, and reports the gain and phase margins of
the loop :math:`L_i(s) = (K_{d,i} s + K_{p,i}) / (J s^2)` at the smallest and
largest inertia seen.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import control
import numpy as np
from numpy.typing import NDArray

from robots.errors import InvalidArgument
from robots.validation import as_count, as_scalar

from .base import MAX_GAIN, check_model
from .step_response import second_order_step_info

Array = NDArray[np.float64]

__all__ = [
    "CTDesign",
    "Margins",
    "PDDesign",
    "ResponseComparison",
    "closed_loop",
    "compare_response",
    "design_computed_torque",
    "design_pd",
    "double_integrator",
    "effective_inertia",
    "lqr_computed_torque",
    "step_info",
]


def _fmt(x: float) -> str:
    return f"{x:.4g}"


@dataclass(frozen=True, repr=False)
class CTDesign:
    """Computed-torque gains and the predicted per-joint error dynamics.

    Attributes:
        kp: (n,) proportional gains [1/s²]; ``kd``: (n,) derivative gains [1/s].
        wn: natural frequency [rad/s]; ``zeta``: damping ratio.
        method: ``"place"``, ``"acker"`` or ``"lqr"``.
        poles: (2,) closed-loop poles of one joint's error dynamics.
        system: the closed-loop transfer function ``Kp / (s² + Kd s + Kp)``
            (``control.TransferFunction``) of joint 1 (index 0).
        step: the ``control.step_info`` metrics of ``system`` (RiseTime,
            Overshoot [%], SettlingTime, ...), in closed form (:func:`step_info`).
    """

    kp: Array
    kd: Array
    wn: float
    zeta: float
    method: str
    poles: Array
    system: Any
    step: dict[str, float]

    def __repr__(self) -> str:
        st = self.step
        return (
            f"CTDesign(n={self.kp.shape[0]}, kp={_fmt(self.kp[0])} 1/s², "
            f"kd={_fmt(self.kd[0])} 1/s, wn={_fmt(self.wn)} rad/s, "
            f"zeta={_fmt(self.zeta)}, method={self.method!r}, rise "
            f"{_fmt(st['RiseTime'])} s, overshoot {st['Overshoot']:.2f} %, settling "
            f"{_fmt(st['SettlingTime'])} s)"
        )


@dataclass(frozen=True)
class Margins:
    """Stability margins of one joint's loop (``control.stability_margins``).

    Attributes:
        gain_margin: gain margin (inf for a PD on a double integrator).
        phase_margin: phase margin [deg].
        crossover: gain-crossover frequency [rad/s].
        inertia: the inertia J [kg·m²] of this loop.
    """

    gain_margin: float
    phase_margin: float
    crossover: float
    inertia: float


@dataclass(frozen=True, repr=False)
class PDDesign:
    """PD gains from the effective joint inertia, with margins.

    Attributes:
        kp, kd: (n,) gains [N·m/rad, N·m·s/rad].
        inertia_max, inertia_min: (n,) largest / smallest D_ii over the
            configurations considered; the gains use ``inertia_max``.
        wn, zeta: the design frequency [rad/s] and damping ratio at ``inertia_max``.
        margins_at_max, margins_at_min: per-joint :class:`Margins` of the loop at
            the largest and the smallest inertia.
        step: the ``control.step_info`` metrics per joint at ``inertia_max``
            (closed form, :func:`step_info`). ``str(design)`` is a table.
    """

    kp: Array
    kd: Array
    inertia_max: Array
    inertia_min: Array
    wn: float
    zeta: float
    margins_at_max: tuple[Margins, ...]
    margins_at_min: tuple[Margins, ...]
    step: tuple[dict[str, float], ...]

    def __repr__(self) -> str:
        return (
            f"PDDesign(n={self.kp.shape[0]}, wn={_fmt(self.wn)} rad/s, "
            f"zeta={_fmt(self.zeta)}, kp={np.array2string(self.kp, precision=4)}, "
            f"kd={np.array2string(self.kd, precision=4)})"
        )

    def __str__(self) -> str:
        """A table: one row per joint (numbered from 1) with gains and figures."""
        head = (
            f"PD design at wn = {_fmt(self.wn)} rad/s, zeta = {_fmt(self.zeta)} "
            "(at the largest inertia)\n"
            f"{'joint':>5} {'kp':>10} {'kd':>10} {'J max':>10} {'J min':>10} "
            f"{'PM max':>7} {'PM min':>7} {'rise [s]':>9} {'OS [%]':>7}"
        )
        rows = [head]
        for j in range(self.kp.shape[0]):
            rows.append(
                f"{j + 1:>5} {self.kp[j]:>10.4g} {self.kd[j]:>10.4g} "
                f"{self.inertia_max[j]:>10.4g} {self.inertia_min[j]:>10.4g} "
                f"{self.margins_at_max[j].phase_margin:>7.1f} "
                f"{self.margins_at_min[j].phase_margin:>7.1f} "
                f"{self.step[j]['RiseTime']:>9.4g} {self.step[j]['Overshoot']:>7.2f}"
            )
        return "\n".join(rows)


@dataclass(frozen=True)
class ResponseComparison:
    """Designed versus simulated set-point response, per joint.

    Attributes:
        t: (m,) times [s].
        predicted: (m, n) predicted normalised step responses ``y = 1 - e/e0``.
        simulated: (m, n) the same from the simulation.
        max_deviation: (n,) max |predicted - simulated|.
        predicted_info, simulated_info: per-joint ``control.step_info`` dicts.
        rise_time_rel_error: (n,) |tr_sim - tr_pred| / tr_pred.
    """

    t: Array
    predicted: Array
    simulated: Array
    max_deviation: Array
    predicted_info: tuple[dict[str, float], ...]
    simulated_info: tuple[dict[str, float], ...]
    rise_time_rel_error: Array


def double_integrator() -> control.StateSpace:
    """Return the double integrator ``ë = v`` as a state-space system (x = [e, ė])."""
    return control.ss([[0.0, 1.0], [0.0, 0.0]], [[0.0], [1.0]], [[1.0, 0.0]], [[0.0]])


def closed_loop(kp: float, kd: float, inertia: float = 1.0) -> control.TransferFunction:
    """Return the set-point transfer function ``Kp / (J s² + Kd s + Kp)``.

    Args:
        kp: proportional gain.
        kd: derivative gain.
        inertia: J (1 for computed torque, whose gains act on accelerations).
    """
    return control.tf([kp], [inertia, kd, kp])


def step_info(kp: float, kd: float, inertia: float = 1.0) -> dict[str, float]:
    """Return the step metrics of :func:`closed_loop` in closed form.

    The keys and definitions are ``control.step_info``'s (rise time 10–90 %,
    2 % settling, overshoot in %); the values are exact
    (:func:`controllers.step_response.second_order_step_info`), not read off a
    sampled response. For ζ >= 1 ``PeakTime`` is inf (the final value is the
    supremum).

    Args:
        kp: proportional gain, > 0.
        kd: derivative gain, > 0.
        inertia: J, > 0.

    Raises:
        InvalidArgument: a gain or the inertia not finite and > 0.
    """
    return second_order_step_info(
        as_scalar(kp, "kp", positive=True),
        as_scalar(kd, "kd", positive=True),
        as_scalar(inertia, "inertia", positive=True),
    )


def _wn_zeta(wn: Any, zeta: Any) -> tuple[float, float]:
    """Validate a natural frequency and damping ratio (gains stay <= MAX_GAIN)."""
    wn = as_scalar(wn, "wn", positive=True)
    zeta = as_scalar(zeta, "zeta", positive=True)
    bound = math.sqrt(MAX_GAIN) / 1e3  # wn² J stays a valid gain for J <= 1e6
    if wn > bound or zeta > 1e6:
        raise InvalidArgument(
            f"wn must be <= {bound:g} rad/s and zeta <= 1e6 (the gains must stay "
            f"finite), got wn = {wn:g}, zeta = {zeta:g}",
            argument="wn" if wn > bound else "zeta",
        )
    return wn, zeta


def _poles(wn: float, zeta: float) -> Array:
    return np.roots([1.0, 2.0 * zeta * wn, wn * wn])


def design_computed_torque(
    wn: float, zeta: float = 1.0, *, n: int = 1, method: str = "place"
) -> CTDesign:
    r"""Design computed-torque gains from a natural frequency and damping ratio.

    Args:
        wn: natural frequency ω_n of the error dynamics [rad/s], > 0.
        zeta: damping ratio ζ, > 0 (1 = critically damped).
        n: number of joints (all get the same gains).
        method: ``"place"`` (``control.place``; ``control.acker`` for ζ = 1),
            or ``"lqr"`` (``control.lqr`` with ``Q = diag(ω_n⁴, (4ζ²−2) ω_n²)``,
            ``R = 1``, whose optimum has exactly these poles; needs ζ ≥ 1/√2).

    Returns:
        The :class:`CTDesign` (gains (n,), poles, the closed loop and its step info).

    Raises:
        InvalidArgument: wn or zeta not positive, bad n or method, or ζ < 1/√2
            with ``"lqr"``.
    """
    wn, zeta = _wn_zeta(wn, zeta)
    n = as_count(n, "n")
    sys = double_integrator()
    poles = _poles(wn, zeta)
    if method == "place":
        if abs(zeta - 1.0) < 1e-9:
            K = control.acker(sys.A, sys.B, poles)
            used = "acker"
        else:
            K = control.place(sys.A, sys.B, poles)
            used = "place"
    elif method == "lqr":
        q2 = (4.0 * zeta * zeta - 2.0) * wn * wn
        if q2 < -1e-12:
            raise InvalidArgument(
                f"zeta must be >= 1/sqrt(2) for an LQR design (a positive "
                f"semidefinite velocity weight), got {zeta}",
                argument="zeta",
            )
        K, _, _ = control.lqr(sys.A, sys.B, np.diag([wn**4, max(q2, 0.0)]), [[1.0]])
        used = "lqr"
    else:
        raise InvalidArgument(
            f"method must be 'place' or 'lqr', got {method!r}", argument="method"
        )
    K = np.asarray(K, dtype=float).reshape(-1)
    kp, kd = float(K[0]), float(K[1])
    return CTDesign(
        kp=np.full(int(n), kp),
        kd=np.full(int(n), kd),
        wn=wn,
        zeta=zeta,
        method=used,
        poles=np.linalg.eigvals(sys.A - sys.B @ K.reshape(1, 2)),
        system=closed_loop(kp, kd),
        step=step_info(kp, kd),
    )


def lqr_computed_torque(
    q_pos: float, q_vel: float, r: float = 1.0, *, n: int = 1
) -> tuple[Array, Array]:
    """Return LQR gains (kp, kd), each (n,), for the weights ``diag(q_pos, q_vel)``, r.

    Args:
        q_pos: weight on e² (>= 0).
        q_vel: weight on ė² (>= 0).
        r: weight on v² (> 0).
        n: number of joints.

    Raises:
        InvalidArgument: negative weights or r <= 0.
    """
    q_pos = as_scalar(q_pos, "q_pos", nonnegative=True)
    q_vel = as_scalar(q_vel, "q_vel", nonnegative=True)
    r = as_scalar(r, "r", positive=True)
    sys = double_integrator()
    K, _, _ = control.lqr(sys.A, sys.B, np.diag([q_pos, q_vel]), [[r]])
    K = np.asarray(K, dtype=float).reshape(-1)
    return np.full(int(n), K[0]), np.full(int(n), K[1])


def effective_inertia(
    model: Any, reference: Any = None, *, samples: int = 50, q: Any = None
) -> tuple[Array, Array]:
    """Return the (max, min) over configurations of the diagonal of D(q), each (n,).

    Args:
        model: a Robot or DynamicsModel.
        reference: configurations are taken from ``reference.sample`` at
            ``samples`` times over its duration; or
        samples: number of reference samples (>= 1).
        q: an (m, n) array of configurations used instead of / with the reference.

    Raises:
        InvalidArgument: neither reference nor q given, or bad shapes.
    """
    model = check_model(model)
    n = int(model.n)
    qs = []
    if reference is not None:
        t = np.linspace(0.0, float(reference.duration), max(int(samples), 1))
        qs.append(np.asarray(reference.sample(t)[0], dtype=float).reshape(-1, n))
    if q is not None:
        qs.append(np.asarray(q, dtype=float).reshape(-1, n))
    if not qs:
        raise InvalidArgument(
            "give a reference or an (m, n) array q of configurations",
            argument="reference",
        )
    Q = np.vstack(qs)
    if not np.isfinite(Q).all():
        raise InvalidArgument("configurations must be finite", argument="q")
    diag = np.array([np.diag(model.mass_matrix(qk)) for qk in Q])
    return diag.max(axis=0), diag.min(axis=0)


def _margins(kp: float, kd: float, J: float) -> Margins:
    L = control.tf([kd, kp], [J, 0.0, 0.0])
    gm, pm, _sm, _wpc, wgc, _wms = control.stability_margins(L)
    return Margins(float(gm), float(pm), float(wgc), float(J))


def design_pd(
    model: Any,
    reference: Any = None,
    *,
    wn: float,
    zeta: float = 1.0,
    q: Any = None,
    samples: int = 50,
) -> PDDesign:
    r"""Design per-joint PD gains from the worst-case effective inertia.

    Args:
        model: the controller's model (Robot or DynamicsModel).
        reference: the reference whose configurations set the inertia range.
        wn: natural frequency at the largest inertia [rad/s].
        zeta: damping ratio at the largest inertia.
        q: optional (m, n) configurations (in addition to the reference).
        samples: number of reference samples.

    Returns:
        The :class:`PDDesign` with gains, inertia range, margins and step info.

    Raises:
        InvalidArgument: bad wn/zeta or no configurations.
    """
    wn, zeta = _wn_zeta(wn, zeta)
    Jmax, Jmin = effective_inertia(model, reference, samples=samples, q=q)
    kp = Jmax * wn * wn
    kd = 2.0 * zeta * wn * Jmax
    return PDDesign(
        kp=kp,
        kd=kd,
        inertia_max=Jmax,
        inertia_min=Jmin,
        wn=wn,
        zeta=zeta,
        margins_at_max=tuple(
            _margins(a, b, J) for a, b, J in zip(kp, kd, Jmax, strict=True)
        ),
        margins_at_min=tuple(
            _margins(a, b, J) for a, b, J in zip(kp, kd, Jmin, strict=True)
        ),
        step=tuple(step_info(a, b, J) for a, b, J in zip(kp, kd, Jmax, strict=True)),
    )


def compare_response(
    design: CTDesign | PDDesign, result: Any, *, joints: Any = None
) -> ResponseComparison:
    r"""Compare a simulated set-point response with the designed one.

    The simulation must start at rest with a constant reference (a step of
    size ``e0 = q_ref - q0`` per joint). The normalised response
    ``y = 1 - e(t)/e0`` is compared with python-control's step response of the
    designed loop (``Kp / (J s² + Kd s + Kp)``), and ``control.step_info`` is
    computed for both.

    Args:
        design: a :class:`CTDesign` (J = 1) or :class:`PDDesign` (J = inertia_max).
        result: a :class:`~controllers.SimResult`.
        joints: joints to compare (default all joints with a nonzero step).

    Returns:
        The :class:`ResponseComparison` (columns in the order of ``joints``).

    Raises:
        InvalidArgument: a joint with no step (e0 = 0).
    """
    e0 = np.asarray(result.error[0], dtype=float)
    n = e0.shape[0]
    idx = (
        [j for j in range(n) if abs(e0[j]) > 1e-12]
        if joints is None
        else [int(j) for j in joints]
    )
    if not idx or any(abs(e0[j]) <= 1e-12 for j in idx):
        raise InvalidArgument(
            "compare_response needs a set-point step: a nonzero initial error on "
            "every compared joint",
            argument="result",
        )
    t = np.asarray(result.t, dtype=float)
    pred = np.empty((t.shape[0], len(idx)))
    sim = np.empty_like(pred)
    pinfo, sinfo, rel = [], [], []
    # A one-joint CTDesign applies to every joint.
    kp = np.broadcast_to(design.kp, (n,))
    kd = np.broadcast_to(design.kd, (n,))
    J = (
        np.broadcast_to(design.inertia_max, (n,))
        if isinstance(design, PDDesign)
        else np.ones(n)
    )
    for c, j in enumerate(idx):
        sys = closed_loop(float(kp[j]), float(kd[j]), float(J[j]))
        pred[:, c] = control.step_response(sys, T=t).outputs
        sim[:, c] = 1.0 - result.error[:, j] / e0[j]
        pi = dict(control.step_info(pred[:, c], T=t, yfinal=1.0))
        si = dict(control.step_info(sim[:, c], T=t, yfinal=1.0))
        pinfo.append(pi)
        sinfo.append(si)
        rel.append(abs(si["RiseTime"] - pi["RiseTime"]) / pi["RiseTime"])
    return ResponseComparison(
        t=t,
        predicted=pred,
        simulated=sim,
        max_deviation=np.abs(pred - sim).max(axis=0),
        predicted_info=tuple(pinfo),
        simulated_info=tuple(sinfo),
        rise_time_rel_error=np.array(rel),
    )
