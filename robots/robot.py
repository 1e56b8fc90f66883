r"""The :class:`Robot`: kinematics and dynamics of a serial chain on pinocchio.

Conventions (tested in ``tests/robots``):

* joint vectors are 1-D float64 arrays of length ``n``; SI units, radians;
* poses are 4x4 homogeneous arrays, ``fk(q) = T_world_tool`` where the world frame
  is the frame in which ``base`` (the pose of DH frame 0) is given — with the
  default ``base = I`` it is the robot's base frame 0;
* Jacobians are 6xn with rows ``[linear; angular]``, expressed in the world/base
  frame, for the velocity of the tool point (origin of the tool frame);
* dynamics ``D(q) q̈ + C(q, q̇) q̇ + g(q) = τ`` with C built from the Christoffel
  symbols ``c_ijk = ½(∂d_kj/∂q_i + ∂d_ki/∂q_j − ∂d_ij/∂q_k)``,
  ``C_kj = Σ_i c_ijk q̇_i`` so that ``Ḋ − 2C`` is skew-symmetric. D includes the
  reflected motor inertia ``motor_inertia · gear_ratio²`` on its diagonal.
"""

from __future__ import annotations

import copy as _copy
import math
from collections.abc import Sequence
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from .dh import DHLink, as_links
from .errors import InvalidArgument, SingularMassMatrix
from .singularity import SingularityReport, singularity_report
from .validation import MAX_MAGNITUDE, as_scalar, as_transform, as_vector

Array = NDArray[np.float64]

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
_crba = pin.crba
_frame_jacobian = pin.computeFrameJacobian
_rnea = pin.rnea
_aba = pin.aba
_coriolis = pin.computeCoriolisMatrix
_gravity = pin.computeGeneralizedGravity
_sum = sum
_isfinite = math.isfinite
_hypot = math.hypot
_f64 = np.dtype(np.float64)
_BIG = MAX_MAGNITUDE


def _se3(T: Array) -> pin.SE3:
    return pin.SE3(np.ascontiguousarray(T[:3, :3]), np.ascontiguousarray(T[:3, 3]))


def _rot_x(alpha: float) -> pin.SE3:
    c, s = math.cos(alpha), math.sin(alpha)
    return pin.SE3(
        np.array([[1, 0, 0], [0, c, -s], [0, s, c]], dtype=float), np.zeros(3)
    )


def _rot_z(theta: float) -> pin.SE3:
    c, s = math.cos(theta), math.sin(theta)
    return pin.SE3(
        np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]], dtype=float), np.zeros(3)
    )


def _trans(x: float = 0.0, y: float = 0.0, z: float = 0.0) -> pin.SE3:
    return pin.SE3(np.eye(3), np.array([x, y, z], dtype=float))


class Robot:
    """A serial manipulator: FK, Jacobians, singularity measures and dynamics.

    Build one with :func:`robots.from_dh`, :func:`robots.from_urdf` or the catalog
    :mod:`robots.models`. The pinocchio ``model`` and ``data`` are exposed for
    users who need more; armtrack never re-implements rigid-body algorithms.

    Attributes:
        n: number of joints (= pinocchio ``nq`` = ``nv``).
        name: robot name.
        links: the DH table (list of :class:`DHLink`) or None for URDF robots.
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
        model, data: the pinocchio Model and Data.
    """

    def __init__(
        self,
        model: pin.Model,
        *,
        tool_frame_id: int,
        link_frame_ids: Sequence[int],
        joint_types: Sequence[str],
        name: str = "",
        links: list[DHLink] | None = None,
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
        self.model: pin.Model = model
        self.data: pin.Data = model.createData()
        self.n: int = int(model.nq)
        if model.nq != model.nv:
            raise InvalidArgument(
                "armtrack handles chains of 1-DOF joints only (nq == nv); this model "
                f"has nq={model.nq}, nv={model.nv}",
                argument="model",
            )
        self.name = name or model.name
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
        self.alim = (
            np.full(n, np.inf) if alim is None else np.asarray(alim, float).copy()
        )
        self.jlim = (
            np.full(n, np.inf) if jlim is None else np.asarray(jlim, float).copy()
        )
        self.default_q = (
            np.zeros(n) if default_q is None else np.asarray(default_q, float).copy()
        )
        self._zeros = np.zeros(n)
        self._shape = (n,)
        self._singular_threshold = 1e-3
        self._eye = np.eye(n)
        self._n_gt1 = n > 1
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

    def within_limits(self, q: Any, tol: float = 0.0) -> bool:
        """Return True when ``q`` is inside ``qlim`` (widened by ``tol``)."""
        q = as_vector(q, self.n, "q")
        lim = self.qlim
        return bool(np.all(q >= lim[:, 0] - tol) and np.all(q <= lim[:, 1] + tol))

    def random_q(self, rng: np.random.Generator | int | None = None) -> Array:
        """Return a uniformly random configuration within the limits.

        Unlimited revolute joints sample [-π, π]; unlimited prismatic [-1, 1] m.
        """
        rng = np.random.default_rng(rng)
        lo, hi = self.sampling_bounds()
        return rng.uniform(lo, hi)

    def sampling_bounds(self) -> tuple[Array, Array]:
        """Return finite (lo, hi) bounds: qlim, or ±π / ±1 m where unlimited."""
        lim = self.qlim
        default = np.array(
            [math.pi if t == "revolute" else 1.0 for t in self.joint_types]
        )
        lo = np.where(np.isfinite(lim[:, 0]), lim[:, 0], -default)
        hi = np.where(np.isfinite(lim[:, 1]), lim[:, 1], default)
        return lo, hi

    # -------------------------------------------------------------- kinematics
    def fk(self, q: Any) -> Array:
        """Return the 4x4 tool pose ``T_world_tool`` at configuration ``q`` (n,)."""
        q = as_vector(q, self.n, "q")
        pin.forwardKinematics(self.model, self.data, q)
        return pin.updateFramePlacement(
            self.model, self.data, self._tool_id
        ).homogeneous

    def fk_all(self, q: Any) -> Array:
        """Return the (n, 4, 4) link frames ``T_world_i``, i = 1..n.

        For DH robots these are the DH frames (``T_0^i = A_1 ... A_i`` when the base
        is the identity); for URDF robots the joint frames.
        """
        q = as_vector(q, self.n, "q")
        pin.forwardKinematics(self.model, self.data, q)
        out = np.empty((self.n, 4, 4))
        for k, fid in enumerate(self._link_ids):
            out[k] = pin.updateFramePlacement(self.model, self.data, fid).homogeneous
        return out

    def jacobian(self, q: Any) -> Array:
        """Return the 6xn geometric Jacobian of the tool point.

        Rows ``[v; ω]`` (linear then angular velocity), expressed in the world/base
        frame: ``[v; ω] = J(q) q̇``.
        """
        try:
            if self._n_gt1 and q.dtype is _f64 and _hypot(*q.tolist()) < _BIG:
                return _frame_jacobian(self.model, self.data, q, self._tool_id, _LWA)
        except Exception:  # noqa: BLE001 - validate properly below
            pass
        q = as_vector(q, self.n, "q")
        J = _frame_jacobian(self.model, self.data, q, self._tool_id, _LWA)
        return J.reshape(6, self.n)  # pinocchio returns (6,) for a 1-joint arm

    def fk_and_jacobian(self, q: Any) -> tuple[Array, Array]:
        """Return ``(fk(q), jacobian(q))`` with one kinematics pass (for IK loops)."""
        q = as_vector(q, self.n, "q")
        J = pin.computeFrameJacobian(self.model, self.data, q, self._tool_id, _LWA)
        T = pin.updateFramePlacement(self.model, self.data, self._tool_id).homogeneous
        return T, J.reshape(6, self.n)

    def singularity(self, q: Any, threshold: float | None = None) -> SingularityReport:
        """Return singularity measures of the tool Jacobian at ``q``.

        Args:
            q: configuration (n,).
            threshold: σ_min below which ``is_singular`` is True (default 1e-3;
                units mix m/rad, as J's do).
        """
        q = as_vector(q, self.n, "q")
        thr = (
            self._singular_threshold
            if threshold is None
            else as_scalar(threshold, "threshold", positive=True)
        )
        return singularity_report(self, q, self.jacobian(q), thr)

    # ---------------------------------------------------------------- dynamics
    # Hot calls use a fast path: ``hypot(*x.tolist())`` (which never overflows) is
    # below MAX_MAGNITUDE only for a 1-D array of finite, sane numbers (a 2-D
    # array makes it raise); the dtype test rejects byte-swapped arrays, which
    # pinocchio would misread; pinocchio raises ValueError on a wrong length.
    # Anything unusual falls through to the full validation, which raises the
    # ArmtrackError. This keeps the overhead over the raw pinocchio call small
    # (benchmarks/bench_dynamics.py).
    def mass_matrix(self, q: Any) -> Array:
        """Return the (n, n) joint-space inertia matrix D(q) (symmetric, PD)."""
        try:
            if q.dtype is _f64 and _hypot(*q.tolist()) < _BIG:
                return _crba(self.model, self.data, q)
        except Exception:  # noqa: BLE001 - any oddity: validate properly below
            pass
        q = as_vector(q, self.n, "q")
        return _crba(self.model, self.data, q)

    def coriolis(self, q: Any, qd: Any) -> Array:
        """Return the (n, n) Coriolis/centrifugal matrix C(q, q̇) (Christoffel form).

        ``C(q, q̇) @ q̇`` is the vector of Coriolis and centrifugal torques.
        """
        try:
            if (
                q.dtype is _f64
                and qd.dtype is _f64
                and _hypot(*q.tolist(), *qd.tolist()) < _BIG
            ):
                return _coriolis(self.model, self.data, q, qd)
        except Exception:  # noqa: BLE001
            pass
        q = as_vector(q, self.n, "q")
        qd = as_vector(qd, self.n, "qd")
        return _coriolis(self.model, self.data, q, qd)

    def christoffel(self, q: Any) -> Array:
        """Return the (n, n, n) Christoffel symbols, ``[i, j, k] = c_ijk(q)``.

        ``C_kj = Σ_i c_ijk q̇_i``; since C is linear in q̇, ``c_ijk`` is
        ``C(q, e_i)[k, j]``, evaluated with pinocchio's Coriolis matrix.
        """
        n = self.n
        q = as_vector(q, n, "q")
        out = np.empty((n, n, n))
        m, d, eye = self.model, self.data, self._eye
        for i in range(n):
            out[i] = _coriolis(m, d, q, eye[i]).T
        return out

    def gravity(self, q: Any) -> Array:
        """Return the (n,) gravity torques g(q) = ∂P/∂q [N·m or N]."""
        try:
            if q.dtype is _f64 and _hypot(*q.tolist()) < _BIG:
                return _gravity(self.model, self.data, q)
        except Exception:  # noqa: BLE001
            pass
        q = as_vector(q, self.n, "q")
        return _gravity(self.model, self.data, q)

    def inverse_dynamics(self, q: Any, qd: Any, qdd: Any) -> Array:
        """Return τ = D(q) q̈ + C(q, q̇) q̇ + g(q), (n,), by RNEA."""
        # RNEA carries any NaN/inf of its inputs into τ (NaN·0 = NaN), so one
        # check of the output stands for three of the inputs on the fast path.
        shp = self._shape
        try:
            if (
                q.dtype is _f64
                and qd.dtype is _f64
                and qdd.dtype is _f64
                and q.shape == shp
                and qd.shape == shp
                and qdd.shape == shp
            ):
                tau = _rnea(self.model, self.data, q, qd, qdd)
                if _hypot(*tau.tolist()) < _BIG:
                    return tau
        except Exception:  # noqa: BLE001
            pass
        n = self.n
        q = as_vector(q, n, "q")
        qd = as_vector(qd, n, "qd")
        qdd = as_vector(qdd, n, "qdd")
        return self._finite(
            _rnea(self.model, self.data, q, qd, qdd), "inverse_dynamics"
        )

    def forward_dynamics(self, q: Any, qd: Any, tau: Any) -> Array:
        """Return q̈ = D⁻¹(τ − C q̇ − g), (n,), by ABA.

        Raises:
            SingularMassMatrix: D(q) is singular (e.g. massless distal links with
                no motor inertia), so q̈ is undefined.
        """
        shp = self._shape
        try:
            if (
                q.dtype is _f64
                and qd.dtype is _f64
                and tau.dtype is _f64
                and q.shape == shp
                and qd.shape == shp
                and tau.shape == shp
            ):
                qdd = _aba(self.model, self.data, q, qd, tau)
                if _hypot(*qdd.tolist()) < _BIG:
                    return qdd
        except Exception:  # noqa: BLE001
            pass
        n = self.n
        q = as_vector(q, n, "q")
        qd = as_vector(qd, n, "qd")
        tau = as_vector(tau, n, "tau")
        qdd = _aba(self.model, self.data, q, qd, tau)
        if not _hypot(*qdd.tolist()) < _BIG:
            D = _crba(self.model, self.data, q)
            eig = np.linalg.eigvalsh(D) if np.isfinite(D).all() else np.zeros(1)
            if eig[0] <= 1e-12 * max(1.0, float(eig[-1])):
                raise SingularMassMatrix(
                    f"forward_dynamics: the mass matrix of {self.name!r} is singular "
                    f"at q={q} (smallest eigenvalue {eig[0]:.3g}); give every moving "
                    "link mass/inertia or a motor inertia",
                    argument="q",
                )
            raise InvalidArgument(
                "forward_dynamics: q̈ overflowed for finite inputs (|q̈| >= "
                f"{_BIG:.0e}); check the magnitudes of qd and tau",
                argument="tau",
            )
        return qdd

    def _finite(self, out: Array, what: str) -> Array:
        if not np.isfinite(out).all():
            raise InvalidArgument(
                f"{what} overflowed (non-finite result) for finite inputs; check the "
                "magnitudes of the arguments",
                argument="q",
            )
        return out

    def nonlinear_effects(self, q: Any, qd: Any) -> Array:
        """Return C(q, q̇) q̇ + g(q), (n,)."""
        n = self.n
        q = as_vector(q, n, "q")
        qd = as_vector(qd, n, "qd")
        return pin.nonLinearEffects(self.model, self.data, q, qd)

    def kinetic_energy(self, q: Any, qd: Any) -> float:
        """Return ½ q̇ᵀ D(q) q̇ [J]."""
        qd = as_vector(qd, self.n, "qd")
        return 0.5 * float(qd @ self.mass_matrix(q) @ qd)

    def potential_energy(self, q: Any) -> float:
        """Return the gravitational potential energy P(q) = -Σ m_i gᵀ p_ci [J]."""
        q = as_vector(q, self.n, "q")
        return float(pin.computePotentialEnergy(self.model, self.data, q))

    # ------------------------------------------------------------------- misc
    def copy(self) -> Robot:
        """Return an independent deep copy (own pinocchio Model and Data)."""
        new = _copy.copy(self)
        new.model = self.model.copy()
        new.data = new.model.createData()
        new.links = None if self.links is None else list(self.links)
        for attr in ("base", "tool", "alim", "jlim", "default_q"):
            setattr(new, attr, np.array(getattr(self, attr)))
        return new

    def to_urdf(self, path: str | None = None) -> str:
        """Return (and optionally write) a URDF of this robot (see robots.urdf)."""
        from .urdf import to_urdf

        return to_urdf(self, path)

    def __repr__(self) -> str:
        kinds = "".join("R" if t == "revolute" else "P" for t in self.joint_types)
        return (
            f"Robot(name={self.name!r}, n={self.n}, joints={kinds}, "
            f"convention={self.convention!r})"
        )


def from_dh(
    links: Sequence[DHLink],
    *,
    name: str = "",
    gravity: Any = (0.0, 0.0, -9.81),
    base: Any = None,
    tool: Any = None,
    convention: str = "standard",
    structure: str | None = None,
    default_q: Any = None,
    task_rows: Sequence[int] | None = None,
) -> Robot:
    """Build a :class:`Robot` from a Denavit–Hartenberg table.

    Args:
        links: the DH rows, joint 1 first (see :mod:`robots.dh` for conventions).
        name: robot name.
        gravity: (3,) gravity vector in the world frame [m/s²].
        base: 4x4 pose of DH frame 0 in the world frame (default identity).
        tool: 4x4 transform from the last DH frame (flange) to the tool frame.
        convention: ``"standard"`` (Spong, default) or ``"modified"`` (Craig).
        structure: optional structure tag used to name singularities
            (``"elbow_spherical_wrist"``, ``"ur"``...).
        default_q: a home configuration (n,), default zeros.
        task_rows: rows of the 6xn Jacobian that form the task (default all six);
            e.g. ``(0, 1)`` for a planar arm positioning its tool in x-y. IK and
            singularity measures use these rows.

    Returns:
        The robot; its pinocchio model has one 1-DOF joint per row, frames
        ``dh1..dhn`` at the DH frames and ``tool`` at the tool.

    Raises:
        InvalidDHTable: an element is not a DHLink, or the table is empty.
        InvalidArgument: bad gravity, base, tool or convention.
    """
    rows = as_links(links)
    if convention not in ("standard", "modified"):
        raise InvalidArgument(
            f"convention must be 'standard' or 'modified', got {convention!r}",
            argument="convention",
        )
    g = as_vector(gravity, 3, "gravity")
    T_base = np.eye(4) if base is None else as_transform(base, "base")
    T_tool = np.eye(4) if tool is None else as_transform(tool, "tool")

    model = pin.Model()
    model.name = name or "dh_robot"
    model.gravity = pin.Motion(np.concatenate([g, np.zeros(3)]))
    parent = 0
    parent_frame = 0
    pre = _se3(T_base)
    link_frames: list[int] = []
    armature = []
    posts: list[pin.SE3] = []
    for i, L in enumerate(rows):
        if convention == "standard":
            post = _trans(x=L.a) * _rot_x(L.alpha)
            fixed_pre = pre
        else:
            fixed_pre = pre * _rot_x(L.alpha) * _trans(x=L.a)
            post = pin.SE3.Identity()
        if L.is_revolute:
            placement = fixed_pre * _rot_z(L.theta + L.offset) * _trans(z=L.d)
            jmodel = pin.JointModelRZ()
        else:
            placement = fixed_pre * _rot_z(L.theta) * _trans(z=L.d + L.offset)
            jmodel = pin.JointModelPZ()
        lo, hi = L.qlim if L.qlim is not None else (-np.inf, np.inf)
        vmax = L.vlim if L.vlim is not None else np.inf
        tmax = L.tau_lim if L.tau_lim is not None else np.inf
        jid = model.addJoint(
            parent,
            jmodel,
            placement,
            f"joint{i + 1}",
            np.array([tmax]),
            np.array([vmax]),
            np.array([lo]),
            np.array([hi]),
        )
        inertia_i = pin.Inertia(L.mass, np.array(L.com), np.array(L.inertia))
        model.appendBodyToJoint(jid, post.act(inertia_i), pin.SE3.Identity())
        jframe = model.addJointFrame(jid, parent_frame)
        body = model.addFrame(
            pin.Frame(
                f"link{i + 1}", jid, jframe, pin.SE3.Identity(), pin.FrameType.BODY
            )
        )
        fid = model.addFrame(
            pin.Frame(f"dh{i + 1}", jid, body, post, pin.FrameType.OP_FRAME)
        )
        parent_frame = body
        link_frames.append(fid)
        armature.append(L.motor_inertia * L.gear_ratio**2)
        posts.append(post)
        parent = jid
        pre = post if convention == "standard" else pin.SE3.Identity()
    tool_fid = model.addFrame(
        pin.Frame(
            "tool",
            parent,
            link_frames[-1],
            posts[-1] * _se3(T_tool),
            pin.FrameType.OP_FRAME,
        )
    )
    model.armature = np.array(armature, dtype=float)

    def _lim(attr: str) -> Array:
        return np.array(
            [getattr(L, attr) if getattr(L, attr) is not None else np.inf for L in rows]
        )

    return Robot(
        model,
        tool_frame_id=tool_fid,
        link_frame_ids=link_frames,
        joint_types=[L.joint for L in rows],
        name=name or "dh_robot",
        links=rows,
        convention=convention,
        base=T_base,
        tool=T_tool,
        alim=_lim("alim"),
        jlim=_lim("jlim"),
        structure=structure,
        default_q=default_q,
        task_rows=task_rows,
    )
