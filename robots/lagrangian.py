r"""Dynamics of systems given by their energies: :class:`LagrangianModel`.

For mechanisms that are not serial DH chains (a belt-driven arm, a closed
five-bar linkage) the dynamics follow from the kinetic energy ``½ q̇ᵀ D(q) q̇``
and the potential V(q) alone. :class:`LagrangianModel` takes sympy expressions of
``D(q)`` and ``V(q)``, derives the Christoffel symbols

.. math::
    c_{ijk} = \tfrac12\Big(\frac{\partial d_{kj}}{\partial q_i}
              + \frac{\partial d_{ki}}{\partial q_j}
              - \frac{\partial d_{ij}}{\partial q_k}\Big),\qquad
    C_{kj} = \sum_i c_{ijk}\,\dot q_i,\qquad g_k = \frac{\partial V}{\partial q_k}

once, symbolically (:mod:`robots.symbolic`), and then evaluates D, C, g, τ with
plain Python functions produced by ``sympy.lambdify`` (``math`` module, common
sub-expressions eliminated): no sympy runs at call time and a call costs a few
microseconds for two coordinates. The dynamics interface is that of
:class:`robots.Robot` (:class:`robots.protocols.DynamicsModel`), so planners and
controllers run on either.

This module does not import sympy at import time; building a model does.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from .errors import InvalidArgument, SingularMassMatrix
from .joint_space import JointSpace
from .validation import as_limit_vector, as_scalar, as_vector, check_bounds

if TYPE_CHECKING:
    from .symbolic import CompiledDynamics, EquationsOfMotion

Array = NDArray[np.float64]

_MASS_NAME = re.compile(r"^m(\d+|_\w*)?$")
_INERTIA_NAME = re.compile(r"^[IJ](\d+|_\w*)?$")


def _substituted(name: str, doc: str) -> property:
    """A read-only property: ``numeric_equations.<name>`` (values substituted)."""

    def get(self: LagrangianModel) -> Any:
        return getattr(self.numeric_equations, name)

    return property(get, doc=f"{doc[:-1]}, parameter values substituted.")


@dataclass(frozen=True)
class _Derived:
    """Equations derived already (compiled or not).

    :meth:`LagrangianModel.from_equations` hands them to the constructor in
    place of ``D``, so the constructor's keyword options are written once.
    """

    equations: EquationsOfMotion
    compiled: CompiledDynamics | None


class LagrangianModel(JointSpace):
    r"""Fast numeric dynamics ``D(q) q̈ + C(q, q̇) q̇ + g(q) = τ`` from D(q) and V(q).

    Args:
        D: ``(n, n)`` symmetric inertia matrix, a sympy Matrix (or nested list) in
            the coordinate symbols ``q`` and parameter symbols [kg·m² or kg].
        V: potential energy V(q) [J], a sympy expression.
        q: the n coordinate symbols (or names), e.g. ``sympy.symbols("q1 q2")``.
        params: a value for every other free symbol of D and V (symbol or name ->
            float). Parameters stay arguments of the compiled functions, so
            :meth:`perturbed` needs no new derivation.
        name: model name.
        gravity_vector: (3,) the gravity the potential was written for [m/s²];
            informational (gravity acts through V). Default ``(0, 0, -9.81)``.
        qlim: (n, 2) position limits [rad or m]; default ±inf.
        vlim, alim, jlim, tau_lim: (n,) symmetric velocity, acceleration, jerk and
            torque limits (a scalar broadcasts); default inf.
        joint_types: per coordinate ``"revolute"`` (default) or ``"prismatic"``;
            sets the sampling range of :meth:`random_q`.
        mass_params, inertia_params: names of the parameters that :meth:`perturbed`
            scales; default the names ``m``, ``m1``, ``m_x``... and ``I``, ``I1``,
            ``J_x``...
        simplify: tidy the symbolic results trigonometrically.
        factory, factory_kwargs: the catalog function and keyword arguments that
            built this model (kept so it can be rebuilt; set by the catalog).

    Attributes:
        n: number of coordinates.
        equations: the :class:`~robots.symbolic.EquationsOfMotion` with parameters
            as symbols; :attr:`D`, :attr:`C`, :attr:`g`, :attr:`tau` give them with
            the parameter values substituted.
        params: dict parameter name -> value.

    Raises:
        InvalidArgument: malformed D, V or q (see :func:`robots.symbolic.lagrangian`),
            a parameter without a value or an unknown one, non-finite values, bad
            limits.
    """

    def __init__(
        self,
        D: Any,
        V: Any,
        q: Any,
        *,
        params: Mapping[Any, float] | None = None,
        name: str = "",
        gravity_vector: Any = (0.0, 0.0, -9.81),
        qlim: Any = None,
        vlim: Any = None,
        alim: Any = None,
        jlim: Any = None,
        tau_lim: Any = None,
        joint_types: Sequence[str] | None = None,
        mass_params: Sequence[str] | None = None,
        inertia_params: Sequence[str] | None = None,
        simplify: bool = True,
        factory: Callable[..., LagrangianModel] | None = None,
        factory_kwargs: Mapping[str, Any] | None = None,
    ) -> None:
        from . import symbolic

        if isinstance(D, _Derived):  # from_equations: nothing to derive
            eom, compiled = D.equations, D.compiled
        else:
            eom, compiled = symbolic.lagrangian(D, V, q, simplify=simplify), None
        n = eom.n
        self.n: int = n
        self.equations = eom
        self.name = name or "lagrangian"
        names = [p.name for p in eom.params]
        self.params: dict[str, float] = _param_values(params, names)
        if compiled is None:
            compiled = symbolic.compile_dynamics(eom)
        self._use(compiled)
        self._zeros_list = [0.0] * n
        self._nn = (n, n)
        self._nnn = (n, n, n)
        self.gravity_vector: Array = np.array(
            as_vector(gravity_vector, 3, "gravity_vector")
        )
        self.qlim, self.vlim, self.alim, self.jlim, self.tau_lim = _limits(
            n, qlim, vlim, alim, jlim, tau_lim
        )
        self.joint_types: tuple[str, ...] = _joint_types(joint_types, n)
        self.links = None
        self.convention = "lagrangian"
        self.default_q: Array = np.zeros(n)
        self.mass_params = tuple(
            [p for p in names if _MASS_NAME.match(p)]
            if mass_params is None
            else _known(mass_params, names, "mass_params")
        )
        self.inertia_params = tuple(
            [p for p in names if _INERTIA_NAME.match(p)]
            if inertia_params is None
            else _known(inertia_params, names, "inertia_params")
        )
        self.factory = factory
        self.factory_kwargs: dict[str, Any] = dict(factory_kwargs or {})
        self._numeric_eom: EquationsOfMotion | None = None

    @classmethod
    def from_equations(
        cls,
        equations: EquationsOfMotion,
        params: Mapping[Any, float] | None = None,
        *,
        compiled: CompiledDynamics | None = None,
        **kwargs: Any,
    ) -> LagrangianModel:
        """Build a model from already derived equations (and compiled functions).

        Args:
            equations: from :func:`robots.symbolic.lagrangian` or
                :func:`robots.symbolic.derive`.
            params: parameter values, as for the constructor.
            compiled: :func:`robots.symbolic.compile_dynamics` of ``equations``
                (reused, e.g. cached by a catalog factory); compiled when None.
            **kwargs: the constructor's keyword arguments other than ``simplify``.
        """
        if "simplify" in kwargs:
            raise TypeError(
                "from_equations() got an unexpected keyword argument 'simplify'"
            )
        return cls(_Derived(equations, compiled), None, None, params=params, **kwargs)

    def _use(self, compiled: CompiledDynamics) -> None:
        self._compiled = compiled
        self._p = tuple(self.params[p.name] for p in compiled.params)
        self._fD = compiled.D
        self._fC = compiled.C
        self._fch = compiled.christoffel
        self._fg = compiled.g
        self._ftau = compiled.tau
        self._fV = compiled.V
        self._fK = compiled.K

    # ------------------------------------------------------------------ pickle
    # The compiled (lambdified) functions do not pickle: drop them and compile
    # again on load (through the catalog factory, whose derivation is cached).
    _COMPILED = ("_compiled", "_fD", "_fC", "_fch", "_fg", "_ftau", "_fV", "_fK")

    def __getstate__(self) -> dict[str, Any]:
        return {k: v for k, v in self.__dict__.items() if k not in self._COMPILED}

    def __setstate__(self, state: dict[str, Any]) -> None:
        from . import symbolic

        self.__dict__.update(state)
        if self.factory is not None:
            compiled = self.factory(**self.factory_kwargs)._compiled
        else:
            compiled = symbolic.compile_dynamics(self.equations)
        self._use(compiled)

    # ---------------------------------------------------------------- dynamics
    def mass_matrix(self, q: Any) -> Array:
        """Return the (n, n) inertia matrix D(q) [kg·m² or kg]; q (n,) [rad or m]."""
        q = as_vector(q, self.n, "q")
        return np.array(self._fD(q.tolist(), self._p)).reshape(self._nn)

    def coriolis(self, q: Any, qd: Any) -> Array:
        """Return the (n, n) Coriolis/centrifugal matrix C(q, q̇), Christoffel form.

        ``C(q, q̇) @ q̇`` are the Coriolis and centrifugal torques [N·m or N].
        """
        n = self.n
        q = as_vector(q, n, "q")
        qd = as_vector(qd, n, "qd")
        return np.array(self._fC(q.tolist(), qd.tolist(), self._p)).reshape(self._nn)

    def christoffel(self, q: Any) -> Array:
        """Return the (n, n, n) Christoffel symbols, ``[i, j, k] = c_ijk(q)``."""
        q = as_vector(q, self.n, "q")
        return np.array(self._fch(q.tolist(), self._p)).reshape(self._nnn)

    def gravity(self, q: Any) -> Array:
        """Return the (n,) gravity torques g(q) = ∂V/∂q [N·m or N]."""
        q = as_vector(q, self.n, "q")
        return np.array(self._fg(q.tolist(), self._p))

    def inverse_dynamics(self, q: Any, qd: Any, qdd: Any) -> Array:
        """Return τ = D(q) q̈ + C(q, q̇) q̇ + g(q), (n,) [N·m or N]."""
        n = self.n
        q = as_vector(q, n, "q")
        qd = as_vector(qd, n, "qd")
        qdd = as_vector(qdd, n, "qdd")
        return np.array(self._ftau(q.tolist(), qd.tolist(), qdd.tolist(), self._p))

    def nonlinear_effects(self, q: Any, qd: Any) -> Array:
        """Return C(q, q̇) q̇ + g(q), (n,) [N·m or N]."""
        n = self.n
        q = as_vector(q, n, "q")
        qd = as_vector(qd, n, "qd")
        return np.array(self._ftau(q.tolist(), qd.tolist(), self._zeros_list, self._p))

    def forward_dynamics(self, q: Any, qd: Any, tau: Any) -> Array:
        """Return q̈ solving D(q) q̈ = τ − C(q, q̇) q̇ − g(q), (n,).

        Raises:
            SingularMassMatrix: D(q) is singular or not positive definite.
        """
        n = self.n
        q = as_vector(q, n, "q")
        qd = as_vector(qd, n, "qd")
        tau = as_vector(tau, n, "tau")
        ql = q.tolist()
        h = self._ftau(ql, qd.tolist(), self._zeros_list, self._p)
        Df = self._fD(ql, self._p)
        if n == 2:
            a, b, c, d = Df
            det = a * d - b * c
            if not (a > 0.0 and det > 1e-13 * (a * d + abs(b * c))):
                self._singular(q)
            r0 = tau[0] - h[0]
            r1 = tau[1] - h[1]
            return np.array([(d * r0 - b * r1) / det, (a * r1 - c * r0) / det])
        D = np.array(Df).reshape(self._nn)
        eig = np.linalg.eigvalsh(D)
        if not eig[0] > 1e-13 * abs(eig[-1]):
            self._singular(q)
        return np.linalg.solve(D, tau - np.array(h))

    def _singular(self, q: Array) -> None:
        raise SingularMassMatrix(
            f"forward_dynamics: the mass matrix of {self.name!r} is singular (or not "
            f"positive definite) at q={q}; check the masses and inertias",
            argument="q",
        )

    def kinetic_energy(self, q: Any, qd: Any) -> float:
        """Return K = ½ q̇ᵀ D(q) q̇ [J]."""
        n = self.n
        q = as_vector(q, n, "q")
        qd = as_vector(qd, n, "qd")
        return float(self._fK(q.tolist(), qd.tolist(), self._p))

    def potential_energy(self, q: Any) -> float:
        """Return the potential energy V(q) [J]."""
        q = as_vector(q, self.n, "q")
        return float(self._fV(q.tolist(), self._p))

    # -------------------------------------------------------------- symbolic
    @property
    def numeric_equations(self) -> EquationsOfMotion:
        """The equations with this model's parameter values substituted."""
        if self._numeric_eom is None:
            self._numeric_eom = self.equations.subs(self.params)
        return self._numeric_eom

    D = _substituted("D", "The symbolic inertia matrix (sympy Matrix).")
    C = _substituted("C", "The symbolic Coriolis matrix (sympy Matrix).")
    g = _substituted("g", "The symbolic gravity vector (sympy (n, 1) Matrix).")
    tau = _substituted("tau", "Symbolic τ = D q̈ + C q̇ + g (sympy (n, 1) Matrix).")
    V = _substituted("V", "The symbolic potential energy.")

    def latex(self, *, numeric: bool = False) -> str:
        """Return LaTeX of D, the nonzero Christoffel symbols, C and g.

        Args:
            numeric: substitute the parameter values (default: keep the symbols).
        """
        eom = self.numeric_equations if numeric else self.equations
        return eom.latex()

    # ------------------------------------------------------------------ misc
    def perturbed(self, mass: float = 1.10, inertia: float | None = None) -> Any:
        """Return a copy with mass and inertia parameters scaled (model mismatch).

        Lengths and centre-of-mass distances stay; the original is untouched.

        Args:
            mass: factor (> 0) on every parameter in :attr:`mass_params`.
            inertia: factor (> 0) on every parameter in :attr:`inertia_params`
                (default: the same as ``mass``).

        Raises:
            InvalidArgument: a factor that is not a positive finite number, or a
                factor other than 1 when the model has no such parameters.
        """
        k_m = as_scalar(mass, "mass", positive=True)
        k_i = k_m if inertia is None else as_scalar(inertia, "inertia", positive=True)
        for k, group, label in (
            (k_m, self.mass_params, "mass"),
            (k_i, self.inertia_params, "inertia"),
        ):
            if k != 1.0 and not group:
                raise InvalidArgument(
                    f"{label}: model {self.name!r} has no {label} parameters to scale "
                    f"(its parameters are {list(self.params)}); build it with "
                    f"{label}_params=[...]",
                    argument=label,
                )
        values = dict(self.params)
        for p in self.mass_params:
            values[p] *= k_m
        for p in self.inertia_params:
            values[p] *= k_i
        kwargs = {k: values.get(k, v) for k, v in self.factory_kwargs.items()}
        return LagrangianModel.from_equations(
            self.equations,
            values,
            compiled=self._compiled,
            name=f"{self.name}*perturbed(mass={k_m:g}, inertia={k_i:g})",
            gravity_vector=self.gravity_vector,
            qlim=self.qlim,
            vlim=self.vlim,
            alim=self.alim,
            jlim=self.jlim,
            tau_lim=self.tau_lim,
            joint_types=self.joint_types,
            mass_params=self.mass_params,
            inertia_params=self.inertia_params,
            factory=self.factory,
            factory_kwargs=kwargs,
        )

    def __repr__(self) -> str:
        return f"LagrangianModel(name={self.name!r}, n={self.n}, params={self.params})"


def _limits(
    n: int, qlim: Any, vlim: Any, alim: Any, jlim: Any, tau_lim: Any
) -> tuple[Array, Array, Array, Array, Array]:
    """Return qlim (n, 2) and the (n,) vlim, alim, jlim, tau_lim; inf where None."""
    inf = np.full(n, np.inf)
    q_lim = np.column_stack([-inf, inf]) if qlim is None else _qlim(qlim, n)
    sym = [
        inf.copy() if v is None else as_limit_vector(v, n, name)
        for v, name in ((vlim, "vlim"), (alim, "alim"), (jlim, "jlim"))
    ]
    t_lim = inf.copy() if tau_lim is None else as_limit_vector(tau_lim, n, "tau_lim")
    return q_lim, sym[0], sym[1], sym[2], t_lim


def _param_values(
    params: Mapping[Any, float] | None, names: list[str]
) -> dict[str, float]:
    """Return ``{name: value}`` for every parameter in ``names``, in that order.

    ``params`` keys are sympy Symbols or their names; each value is checked.
    """
    given: dict[str, float] = {}
    for key, val in (params or {}).items():
        key_name = getattr(key, "name", key)
        if not isinstance(key_name, str):
            raise InvalidArgument(
                f"params keys must be sympy Symbols or names, got {key!r}",
                argument="params",
            )
        if key_name not in names:
            raise InvalidArgument(
                f"params has unknown parameter {key_name!r}; D and V have the "
                f"parameters {names}",
                argument="params",
            )
        given[key_name] = as_scalar(val, f"params[{key_name!r}]")
    missing = [p for p in names if p not in given]
    if missing:
        raise InvalidArgument(
            f"params must give a value for every parameter of D and V; missing "
            f"{missing}",
            argument="params",
        )
    return {p: given[p] for p in names}


def _joint_types(joint_types: Sequence[str] | None, n: int) -> tuple[str, ...]:
    """Validate n entries of "revolute"/"prismatic" (default all revolute)."""
    types = ("revolute",) * n if joint_types is None else tuple(joint_types)
    if len(types) != n or any(t not in ("revolute", "prismatic") for t in types):
        raise InvalidArgument(
            f"joint_types must be {n} entries of 'revolute'/'prismatic', got {types!r}",
            argument="joint_types",
        )
    return types


def _qlim(qlim: Any, n: int) -> Array:
    arr = np.asarray(qlim, dtype=float)
    if arr.shape != (n, 2):
        raise InvalidArgument(
            f"qlim must be an array of shape ({n}, 2) of [min, max], got shape "
            f"{arr.shape}",
            argument="qlim",
        )
    return check_bounds(arr[:, 0], arr[:, 1], n, "qlim")


def _known(names: Sequence[str], valid: Sequence[str], arg: str) -> list[str]:
    out = [str(p) for p in names]
    bad = [p for p in out if p not in valid]
    if bad:
        raise InvalidArgument(
            f"{arg} must name parameters of the model {list(valid)}, got {bad}",
            argument=arg,
        )
    return out


__all__ = ["LagrangianModel"]
