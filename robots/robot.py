r"""The :class:`Robot`: kinematics and dynamics of a serial chain on pinocchio.

Conventions (tested in ``tests/robots``):

* joint vectors are 1-D float64 arrays of length ``n``; SI units, radians;
* poses are 4x4 homogeneous arrays, ``fk(q) = T_world_tool`` where the world frame
  is the frame in which ``base`` (the pose of DH frame 0) is given — with the
  default ``base = I`` it is the robot's base frame 0;
* Jacobians are 6xn with rows ``[linear; angular]``, expressed in the world/base
  frame, for the velocity of the tool point (origin of the tool frame);
* dynamics ``D(q) q̈ + C(q, q̇) q̇ + g(q) = τ`` with C built from the Christoffel
  symbols (:mod:`robots.christoffel`) so that ``Ḋ − 2C`` is skew-symmetric. D
  includes the reflected motor inertia ``motor_inertia · gear_ratio²`` on its
  diagonal.

Threads: a pinocchio ``Data`` is scratch space that every algorithm overwrites, so
one shared ``Data`` makes concurrent calls return each other's results.
:attr:`Robot.data` is therefore per thread (``threading.local``, created on a
thread's first access) and every public method takes it once; a ``Robot`` may be
used from several threads at once. Robots pickle (the Data is rebuilt on load).
"""

from __future__ import annotations

import copy as _copy
import math
import threading
from collections.abc import Sequence
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from .errors import InvalidArgument, SingularMassMatrix
from .joint_space import JointSpace
from .singularity import SINGULAR_THRESHOLD, SingularityReport, singularity_report
from .validation import MAX_MAGNITUDE, as_scalar, as_vector
from .validation import are_small_vectors as _small
from .validation import are_vectors as _vectors

Array = NDArray[np.float64]

#: Largest number of joints a Robot may have (DH tables and URDF chains alike).
#: Pinocchio's cost and memory grow fast with the chain length (a 400-joint chain
#: took seconds and gigabytes, 1 000-5 000 joints crashed it); real manipulators
#: have fewer than ten.
MAX_JOINTS = 128

#: Longest robot name accepted [characters] (names end up in messages and files).
MAX_NAME_LENGTH = 200

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
_crba = pin.crba
_rnea = pin.rnea
_aba = pin.aba
_coriolis = pin.computeCoriolisMatrix
_gravity = pin.computeGeneralizedGravity
_BIG = MAX_MAGNITUDE


class _ThreadData(threading.local):
    """One pinocchio Data per thread, made from ``model`` on the thread's first use."""

    def __init__(self, model: pin.Model) -> None:
        self.data: pin.Data = model.createData()


class Robot(JointSpace):
    """A serial manipulator: FK, Jacobians, singularity measures and dynamics.

    Build one with :func:`robots.from_dh`, :func:`robots.from_urdf` or the catalog
    :mod:`robots.models`. The pinocchio ``model`` and ``data`` are exposed for
    users who need more; armtrack never re-implements rigid-body algorithms.

    Attributes:
        n: number of joints (= pinocchio ``nq`` = ``nv``), at most
            :data:`MAX_JOINTS`.
        name: robot name.
        links: the DH table (list of :class:`~robots.DHLink`) or None for URDF
            robots.
        convention: ``"standard"``, ``"modified"`` or ``"urdf"``.
        joint_types: tuple of ``"revolute"``/``"prismatic"`` per joint.
        qlim: (n, 2) position limits [rad or m]; ±inf where unlimited.
        vlim, alim, jlim, tau_lim: (n,) symmetric limits; inf where unlimited.
        gravity_vector: (3,) gravity in the world frame [m/s²].
        base, tool: 4x4 base pose and tool transform (flange -> tool; for URDF
            robots tip frame -> tool).
        viscous, coulomb: (n,) joint friction (URDF ``<dynamics damping
            friction>``) [N·m·s/rad, N·m]; zeros where not given.
        limits_source: where each limit comes from, e.g. ``{"acceleration":
            "derived: ..."}`` (URDF robots).
        tip_frame: name of the frame the tool is attached to.
        locked_joints: {joint name: value} of the URDF joints locked out of the arm.
        collision_model: the pinocchio ``GeometryModel`` of the ``<collision>``
            geometry (URDF robots; None otherwise).
        disabled_collision_pairs: SRDF ``disable_collisions`` link-name pairs.
        model: the pinocchio Model (shared by all threads; treat as read-only).
        data: the calling thread's pinocchio Data.
    """

    def __init__(
        self,
        model: pin.Model,
        *,
        tool_frame_id: int,
        link_frame_ids: Sequence[int],
        joint_types: Sequence[str],
        name: str = "",
        links: list[Any] | None = None,
        convention: str = "urdf",
        base: Array | None = None,
        tool: Array | None = None,
        alim: Array | None = None,
        jlim: Array | None = None,
        urdf_path: str | None = None,
        structure: str | None = None,
        default_q: Array | None = None,
        task_rows: Sequence[int] | None = None,
        package_dirs: list[str] | None = None,
        viscous: Array | None = None,
        coulomb: Array | None = None,
        limits_source: dict[str, str] | None = None,
        tip_frame: str | None = None,
        locked_joints: dict[str, float] | None = None,
        collision_model: Any = None,
        disabled_collision_pairs: Sequence[tuple[str, str]] = (),
    ) -> None:
        if model.nq != model.nv:
            raise InvalidArgument(
                "armtrack handles chains of 1-DOF joints only (nq == nv); this model "
                f"has nq={model.nq}, nv={model.nv}",
                argument="model",
            )
        if model.nq > MAX_JOINTS:
            raise InvalidArgument(
                f"model has {model.nq} joints; armtrack handles at most "
                f"MAX_JOINTS = {MAX_JOINTS}",
                argument="model",
            )
        name = _check_name(name or model.name)
        self.model: pin.Model = model
        self._tls = _ThreadData(model)
        self.n: int = int(model.nq)
        self.name = name
        self.links = links
        self.convention = convention
        self.joint_types = tuple(joint_types)
        self.base = np.eye(4) if base is None else np.array(base, dtype=float)
        self.tool = np.eye(4) if tool is None else np.array(tool, dtype=float)
        self.urdf_path = urdf_path
        self.package_dirs = package_dirs
        self.structure = structure
        self._tool_id = int(tool_frame_id)
        self._link_ids = [int(i) for i in link_frame_ids]
        n = self.n
        self.alim = _limit(alim, n)
        self.jlim = _limit(jlim, n)
        self.default_q = (
            np.zeros(n) if default_q is None else np.asarray(default_q, float).copy()
        )
        self._shape = (n,)
        self.task_rows: tuple[int, ...] | None = (
            None if task_rows is None else tuple(int(r) for r in task_rows)
        )
        self.viscous = (
            np.zeros(n) if viscous is None else np.asarray(viscous, float).copy()
        )
        self.coulomb = (
            np.zeros(n) if coulomb is None else np.asarray(coulomb, float).copy()
        )
        self.limits_source: dict[str, str] = dict(limits_source or {})
        self.tip_frame: str = (
            tip_frame if tip_frame is not None else model.frames[self._tool_id].name
        )
        self.locked_joints: dict[str, float] = dict(locked_joints or {})
        self.collision_model = collision_model
        self.disabled_collision_pairs: tuple[tuple[str, str], ...] = tuple(
            (str(a), str(b)) for a, b in disabled_collision_pairs
        )

    # ------------------------------------------------------- threads, pickle
    @property
    def data(self) -> pin.Data:
        """The calling thread's pinocchio Data (created on the thread's first use)."""
        return self._tls.data

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        del state["_tls"]
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        self._tls = _ThreadData(self.model)

    # ------------------------------------------------------------------ limits
    @property
    def qlim(self) -> Array:
        """(n, 2) joint position limits [rad or m]; ±inf where unlimited."""
        return np.column_stack(
            [self.model.lowerPositionLimit, self.model.upperPositionLimit]
        )

    @property
    def vlim(self) -> Array:
        """(n,) symmetric joint velocity limits [rad/s or m/s]; inf where unlimited."""
        return np.array(self.model.velocityLimit, dtype=float)

    @property
    def tau_lim(self) -> Array:
        """(n,) symmetric joint torque/force limits [N·m or N]; inf where unlimited."""
        return np.array(self.model.effortLimit, dtype=float)

    @property
    def gravity_vector(self) -> Array:
        """(3,) gravity acceleration in the world frame [m/s²]."""
        return np.array(self.model.gravity.linear, dtype=float)

    @property
    def tool_frame_id(self) -> int:
        """Pinocchio frame index of the tool frame."""
        return self._tool_id

    # -------------------------------------------------------------- kinematics
    def fk(self, q: Any) -> Array:
        """Return the 4x4 tool pose ``T_world_tool`` at configuration ``q`` (n,)."""
        q = as_vector(q, self.n, "q")
        model, data = self.model, self._tls.data
        pin.forwardKinematics(model, data, q)
        return pin.updateFramePlacement(model, data, self._tool_id).homogeneous

    def fk_all(self, q: Any) -> Array:
        """Return the (n, 4, 4) link frames ``T_world_i``, i = 1..n.

        For DH robots these are the DH frames (``T_0^i = A_1 ... A_i`` when the base
        is the identity); for URDF robots the joint frames.
        """
        q = as_vector(q, self.n, "q")
        model, data = self.model, self._tls.data
        pin.forwardKinematics(model, data, q)
        out = np.empty((self.n, 4, 4))
        for k, fid in enumerate(self._link_ids):
            out[k] = pin.updateFramePlacement(model, data, fid).homogeneous
        return out

    def jacobian(self, q: Any) -> Array:
        """Return the 6xn geometric Jacobian of the tool point.

        Rows ``[v; ω]`` (linear then angular velocity), expressed in the world/base
        frame: ``[v; ω] = J(q) q̇``.
        """
        q = as_vector(q, self.n, "q")
        J = pin.computeFrameJacobian(self.model, self._tls.data, q, self._tool_id, _LWA)
        return J.reshape(6, self.n)  # pinocchio returns (6,) for a 1-joint arm

    def fk_and_jacobian(self, q: Any) -> tuple[Array, Array]:
        """Return ``(fk(q), jacobian(q))`` with one kinematics pass (for IK loops)."""
        q = as_vector(q, self.n, "q")
        model, data = self.model, self._tls.data
        J = pin.computeFrameJacobian(model, data, q, self._tool_id, _LWA)
        T = pin.updateFramePlacement(model, data, self._tool_id).homogeneous
        return T, J.reshape(6, self.n)

    def singularity(self, q: Any, threshold: float | None = None) -> SingularityReport:
        """Return singularity measures of the tool Jacobian at ``q``.

        Args:
            q: configuration (n,).
            threshold: σ_min below which ``is_singular`` is True (default
                :data:`robots.singularity.SINGULAR_THRESHOLD`; units mix m/rad,
                as J's do).
        """
        q = as_vector(q, self.n, "q")
        thr = (
            SINGULAR_THRESHOLD
            if threshold is None
            else as_scalar(threshold, "threshold", positive=True)
        )
        return singularity_report(self, q, self.jacobian(q), thr)

    # ---------------------------------------------------------------- dynamics
    # The hot calls check their inputs with one call rather than through
    # as_vector: the call overhead alone would break the 1.5x floor over raw
    # pinocchio (benchmarks/bench_dynamics.py). ``_small(x, ...)``
    # (robots.validation.are_small_vectors, compiled in robots/_native.c) is true
    # only for 1-D float64 arrays in native byte order (pinocchio would misread
    # byte-swapped ones) whose combined norm is finite and below MAX_MAGNITUDE;
    # ``_vectors`` (are_vectors) checks the kind only. pinocchio raises on a
    # wrong length. Anything unusual goes to the validated path, which raises
    # the ArmtrackError. inverse/forward_dynamics check their result instead of
    # the magnitudes of their inputs, on both paths.
    # test_fast_and_validated_paths_agree (tests/robots/test_dynamics.py) checks
    # that both paths give the same numbers and errors.
    def mass_matrix(self, q: Any) -> Array:
        """Return the (n, n) joint-space inertia matrix D(q) (symmetric, PD)."""
        data = self._tls.data
        try:
            if _small(q):
                return _crba(self.model, data, q)
        except Exception:  # noqa: BLE001 - any oddity: validate properly below
            pass
        return _crba(self.model, data, as_vector(q, self.n, "q"))

    def coriolis(self, q: Any, qd: Any) -> Array:
        """Return the (n, n) Coriolis/centrifugal matrix C(q, q̇) (Christoffel form).

        ``C(q, q̇) @ q̇`` is the vector of Coriolis and centrifugal torques.
        """
        data = self._tls.data
        try:
            if _small(q, qd):
                return _coriolis(self.model, data, q, qd)
        except Exception:  # noqa: BLE001
            pass
        n = self.n
        return _coriolis(self.model, data, as_vector(q, n, "q"), as_vector(qd, n, "qd"))

    def christoffel(self, q: Any) -> Array:
        """Return the (n, n, n) Christoffel symbols, ``[i, j, k] = c_ijk(q)``.

        ``C_kj = Σ_i c_ijk q̇_i``; since C is linear in q̇, ``c_ijk`` is
        ``C(q, e_i)[k, j]``, evaluated with pinocchio's Coriolis matrix.
        """
        n = self.n
        q = as_vector(q, n, "q")
        model, data, eye = self.model, self._tls.data, np.eye(n)
        out = np.empty((n, n, n))
        for i in range(n):
            out[i] = _coriolis(model, data, q, eye[i]).T
        return out

    def gravity(self, q: Any) -> Array:
        """Return the (n,) gravity torques g(q) = ∂P/∂q [N·m or N]."""
        data = self._tls.data
        try:
            if _small(q):
                return _gravity(self.model, data, q)
        except Exception:  # noqa: BLE001
            pass
        return _gravity(self.model, data, as_vector(q, self.n, "q"))

    def inverse_dynamics(self, q: Any, qd: Any, qdd: Any) -> Array:
        """Return τ = D(q) q̈ + C(q, q̇) q̇ + g(q), (n,), by RNEA.

        Raises:
            InvalidArgument: an input that is not a finite (n,) vector, or
                ``|τ| >= MAX_MAGNITUDE`` (1e50; how huge velocities or
                accelerations show).
        """
        # RNEA carries any NaN/inf of its inputs into τ (NaN·0 = NaN) and huge
        # inputs into a huge τ, so one check of τ stands for three of the inputs;
        # the validated path below applies the same rule.
        tau = self._fast3(_rnea, q, qd, qdd)
        if tau is not None:
            return tau
        q, qd, qdd = self._unbounded(q=q, qd=qd, qdd=qdd)
        tau = _rnea(self.model, self._tls.data, q, qd, qdd)
        if not _small(tau):
            _blame("inverse_dynamics: τ", (q, "q"), (qd, "qd"), (qdd, "qdd"))
        return tau

    def forward_dynamics(self, q: Any, qd: Any, tau: Any) -> Array:
        """Return q̈ = D⁻¹(τ − C q̇ − g), (n,), by ABA.

        Raises:
            SingularMassMatrix: D(q) is singular (e.g. massless distal links with
                no motor inertia), so q̈ is undefined.
            InvalidArgument: an input that is not a finite (n,) vector, or q̈
                overflowing (``|q̈| >= MAX_MAGNITUDE``) for finite inputs.
        """
        qdd = self._fast3(_aba, q, qd, tau)
        if qdd is not None:
            return qdd
        q, qd, tau = self._unbounded(q=q, qd=qd, tau=tau)
        data = self._tls.data
        qdd = _aba(self.model, data, q, qd, tau)
        if not _small(qdd):
            self._raise_singular(data, q, qd, tau)
        return qdd

    def _fast3(self, fn: Any, a: Any, b: Any, c: Any) -> Array | None:
        """``fn(model, data, a, b, c)`` (RNEA, ABA) for three float64 (n,) arrays.

        None when an input is anything else (a list, another dtype or shape) or
        the result is not finite and below ``MAX_MAGNITUDE``: the caller then
        validates the inputs and names the bad one. (A NaN/inf or huge input
        shows in the result, so the one check stands for three.)
        """
        try:
            # a 1-D array of another length: pinocchio raises (the except below)
            if _vectors(a, b, c):
                out = fn(self.model, self._tls.data, a, b, c)
                if _small(out):
                    return out
        except Exception:  # noqa: BLE001 - any oddity: the caller validates
            pass
        return None

    def _unbounded(self, **vectors: Any) -> list[Array]:
        """The named inputs as finite (n,) float vectors (any magnitude)."""
        n = self.n
        return [as_vector(v, n, k, max_norm=math.inf) for k, v in vectors.items()]

    def _raise_singular(self, data: pin.Data, q: Array, qd: Array, tau: Array) -> None:
        n = self.n
        for v, name in ((q, "q"), (qd, "qd"), (tau, "tau")):
            as_vector(v, n, name)  # a huge input: named error
        D = _crba(self.model, data, q)
        eig = np.linalg.eigvalsh(D) if np.isfinite(D).all() else np.zeros(1)
        if eig[0] <= 1e-12 * max(1.0, float(eig[-1])):
            raise SingularMassMatrix(
                f"forward_dynamics: the mass matrix of {self.name!r} is singular "
                f"at q={q} (smallest eigenvalue {eig[0]:.3g}); give every moving "
                "link mass/inertia or a motor inertia",
                argument="q",
            )
        _blame("forward_dynamics: q̈", (tau, "tau"))

    def nonlinear_effects(self, q: Any, qd: Any) -> Array:
        """Return C(q, q̇) q̇ + g(q), (n,)."""
        n = self.n
        q = as_vector(q, n, "q")
        qd = as_vector(qd, n, "qd")
        return pin.nonLinearEffects(self.model, self._tls.data, q, qd)

    def kinetic_energy(self, q: Any, qd: Any) -> float:
        """Return ½ q̇ᵀ D(q) q̇ [J]."""
        qd = as_vector(qd, self.n, "qd")
        return 0.5 * float(qd @ self.mass_matrix(q) @ qd)

    def potential_energy(self, q: Any) -> float:
        """Return the gravitational potential energy P(q) = -Σ m_i gᵀ p_ci [J]."""
        q = as_vector(q, self.n, "q")
        return float(pin.computePotentialEnergy(self.model, self._tls.data, q))

    # ------------------------------------------------------------------- misc
    def copy(self) -> Robot:
        """Return an independent deep copy (own pinocchio Model and Data)."""
        new = _copy.copy(self)
        new.model = self.model.copy()
        new._tls = _ThreadData(new.model)
        new.links = None if self.links is None else list(self.links)
        for attr in ("base", "tool", "alim", "jlim", "default_q", "viscous", "coulomb"):
            if getattr(self, attr, None) is not None:
                setattr(new, attr, np.array(getattr(self, attr)))
        for attr in ("limits_source", "locked_joints"):
            if isinstance(getattr(self, attr, None), dict):
                setattr(new, attr, dict(getattr(self, attr)))
        return new

    def to_urdf(self, path: str | None = None) -> str:
        """Return (and optionally write) a URDF of this robot (robots.urdf_export)."""
        from .urdf_export import to_urdf

        return to_urdf(self, path)

    def __repr__(self) -> str:
        kinds = "".join("R" if t == "revolute" else "P" for t in self.joint_types)
        return (
            f"Robot(name={self.name!r}, n={self.n}, joints={kinds}, "
            f"convention={self.convention!r})"
        )


def _check_name(name: Any) -> str:
    if not isinstance(name, str) or len(name) > MAX_NAME_LENGTH:
        got = (
            f"{len(name)} characters starting {name[:40]!r}"
            if isinstance(name, str)
            else type(name).__name__
        )
        raise InvalidArgument(
            f"name must be a str of at most {MAX_NAME_LENGTH} characters, got {got}",
            argument="name",
        )
    return name


def _limit(values: Array | None, n: int) -> Array:
    return np.full(n, np.inf) if values is None else np.asarray(values, float).copy()


def _blame(what: str, *named: tuple[Array, str]) -> None:
    """Raise for a result of magnitude >= MAX_MAGNITUDE, naming the huge input."""
    for v, name in named:
        as_vector(v, v.size, name)  # raises naming the first input of norm >= 1e50
    raise InvalidArgument(
        f"{what} overflowed (magnitude >= {_BIG:.0e}) for inputs below "
        f"{_BIG:.0e}; check their magnitudes",
        argument=named[-1][1],
    )
