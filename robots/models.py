"""The model catalog.

Serial chains are :class:`~robots.robot.Robot` instances built from DH tables;
the belt-driven and five-bar arms are Lagrangian models with the same dynamics
interface (``n``, ``mass_matrix``, ``coriolis``, ``christoffel``, ``gravity``,
``inverse_dynamics``, ``forward_dynamics``).

Names follow Spong, Hutchinson & Vidyasagar (*Robot Modeling and Control*):
``l1, l2, ...`` link lengths, ``lc1, ...`` distance of link i's centre of mass from
joint i along the link, ``m1, ...`` masses, ``I1, ...`` inertias about the COM
perpendicular to the plane of motion, ``g0`` the gravity magnitude. Planar arms
move in the vertical x0–y0 plane with gravity along −y0 and angles from +x0.
"""

from __future__ import annotations

import math

import numpy as np

from .dh import DHLink, from_dh
from .drives import five_bar, remote_2link
from .robot import Robot
from .validation import as_scalar

PI = math.pi


def _rod_inertia(mass: float, length: float, radius: float = 0.03) -> np.ndarray:
    """Inertia of a solid cylinder along x about its COM [kg·m²]."""
    ixx = 0.5 * mass * radius**2
    iyy = mass * (3 * radius**2 + length**2) / 12.0
    return np.diag([ixx, iyy, iyy])


def _table(a: list, alpha: list, d: list, **columns: object) -> list[DHLink]:
    """Revolute DH links (θ offset 0) from per-joint columns.

    ``a``, ``alpha``, ``d`` and every list in ``columns`` hold one entry per joint;
    any other column value (a number, a ``(lo, hi)`` tuple) applies to every joint.
    """
    n = len(a)
    cols = {k: v if isinstance(v, list) else [v] * n for k, v in columns.items()}
    return [
        DHLink(a[i], alpha[i], d[i], 0.0, **{k: v[i] for k, v in cols.items()})
        for i in range(n)
    ]


def _planar_link(l: float, lc: float, m: float, I: float) -> DHLink:
    # COM lies lc from joint i along the link, i.e. at x_i = lc - l in frame i.
    # A thin rod along x_i: moment I about z_i and y_i, none about its own axis.
    return DHLink(
        a=l,
        alpha=0.0,
        d=0.0,
        theta=0.0,
        mass=m,
        com=(lc - l, 0.0, 0.0),
        inertia=np.diag([0.0, I, I]),
        qlim=(-PI, PI),
        vlim=PI,
        alim=4 * PI,
        tau_lim=None,
    )


def planar_2r(
    l1: float = 1.0,
    l2: float = 1.0,
    lc1: float = 0.5,
    lc2: float = 0.5,
    m1: float = 1.0,
    m2: float = 1.0,
    I1: float = 1.0 / 12.0,
    I2: float = 1.0 / 12.0,
    g0: float = 9.81,
) -> Robot:
    """Return the direct-drive planar 2R arm (Spong §7.4.2), relative joint angles.

    DH rows ``(l1, 0, 0, q1)``, ``(l2, 0, 0, q2)``; vertical x0–y0 plane, gravity
    ``(0, -g0, 0)``. The task is the tool position (x, y): ``task_rows = (0, 1)``.
    Defaults: uniform 1 m, 1 kg rods (I = m l²/12).
    """
    vals = [
        as_scalar(v, n, positive=(n[0] in "lm"))
        for v, n in (
            (l1, "l1"),
            (l2, "l2"),
            (lc1, "lc1"),
            (lc2, "lc2"),
            (m1, "m1"),
            (m2, "m2"),
        )
    ]
    l1, l2, lc1, lc2, m1, m2 = vals
    I1 = as_scalar(I1, "I1", nonnegative=True)
    I2 = as_scalar(I2, "I2", nonnegative=True)
    g0 = as_scalar(g0, "g0")
    links = [_planar_link(l1, lc1, m1, I1), _planar_link(l2, lc2, m2, I2)]
    return from_dh(
        links,
        name="planar_2r",
        gravity=(0.0, -g0, 0.0),
        task_rows=(0, 1),
        structure="planar",
        default_q=np.array([0.3, 0.6]),
    )


def planar_3r(
    l1: float = 1.0,
    l2: float = 1.0,
    l3: float = 0.5,
    lc1: float = 0.5,
    lc2: float = 0.5,
    lc3: float = 0.25,
    m1: float = 1.0,
    m2: float = 1.0,
    m3: float = 0.5,
    I1: float = 1.0 / 12.0,
    I2: float = 1.0 / 12.0,
    I3: float = 0.5 * 0.25 / 12.0,
    g0: float = 9.81,
) -> Robot:
    """Return the planar 3R arm in the vertical x0–y0 plane (gravity along −y0).

    DH rows ``(l_i, 0, 0, q_i)``; the task is (x, y, φ): ``task_rows = (0, 1, 5)``.
    """
    ls = [
        as_scalar(v, n, positive=True) for v, n in ((l1, "l1"), (l2, "l2"), (l3, "l3"))
    ]
    lcs = [as_scalar(v, n) for v, n in ((lc1, "lc1"), (lc2, "lc2"), (lc3, "lc3"))]
    ms = [
        as_scalar(v, n, positive=True) for v, n in ((m1, "m1"), (m2, "m2"), (m3, "m3"))
    ]
    Is = [
        as_scalar(v, n, nonnegative=True)
        for v, n in ((I1, "I1"), (I2, "I2"), (I3, "I3"))
    ]
    g0 = as_scalar(g0, "g0")
    links = [_planar_link(ls[i], lcs[i], ms[i], Is[i]) for i in range(3)]
    return from_dh(
        links,
        name="planar_3r",
        gravity=(0.0, -g0, 0.0),
        task_rows=(0, 1, 5),
        structure="planar",
        default_q=np.array([0.3, 0.6, -0.4]),
    )


def cartesian_ppp(
    m1: float = 10.0, m2: float = 6.0, m3: float = 3.0, g0: float = 9.81
) -> Robot:
    """Return the Cartesian PPP arm of the source material.

    DH rows (a, α, d, θ): ``(0, -90°, d1, 0)``, ``(0, 90°, d2, 90°)``,
    ``(0, 0, d3, -90°)``; joint variables are ``d1, d2, d3`` in [0, 1] m. Link
    masses are point masses at the origins of their DH frames; gravity ``-g0``
    along z0. The task is the tool position: ``task_rows = (0, 1, 2)``.
    """
    ms = [
        as_scalar(v, n, positive=True) for v, n in ((m1, "m1"), (m2, "m2"), (m3, "m3"))
    ]
    g0 = as_scalar(g0, "g0")
    rows = [(-PI / 2, 0.0), (PI / 2, PI / 2), (0.0, -PI / 2)]
    links = [
        DHLink(
            0.0,
            alpha,
            0.0,
            theta,
            "prismatic",
            mass=m,
            qlim=(0.0, 1.0),
            vlim=1.0,
            alim=5.0,
            tau_lim=500.0,
        )
        for (alpha, theta), m in zip(rows, ms, strict=True)
    ]
    return from_dh(
        links,
        name="cartesian_ppp",
        gravity=(0.0, 0.0, -g0),
        task_rows=(0, 1, 2),
        structure="cartesian",
        default_q=np.array([0.5, 0.5, 0.5]),
    )


def elbow_6dof(a2: float = 0.5, a3: float = 0.5, d6: float = 0.1) -> Robot:
    """Return the elbow manipulator with spherical wrist (Spong, Example 3.6).

    DH rows (a, α, d, θ): ``(0, 90°, 0, θ1)``, ``(a2, 0, 0, θ2)``,
    ``(a3, 0, 0, θ3)``, ``(0, -90°, 0, θ4)``, ``(0, 90°, 0, θ5)``,
    ``(0, 0, d6, θ6)``; joint limits ±π. Inertial data are illustrative (solid
    aluminium-like cylinders), not from a real product; limits: 2 rad/s, 10 rad/s²,
    200 rad/s³ and 200/200/100/20/20/10 N·m. Collision radii: 40 mm for the arm
    links (the radius of the cylinders of the inertia model), 60 mm for the base
    joint, 35/35/30 mm for the wrist.
    """
    a2 = as_scalar(a2, "a2", positive=True)
    a3 = as_scalar(a3, "a3", positive=True)
    d6 = as_scalar(d6, "d6", nonnegative=True)
    masses = [4.0, 3.0, 2.5, 0.8, 0.6, 0.3]
    a = [0.0, a2, a3, 0.0, 0.0, 0.0]
    alpha = [PI / 2, 0.0, 0.0, -PI / 2, PI / 2, 0.0]
    d = [0.0, 0.0, 0.0, 0.0, 0.0, d6]
    com, inertia = [], []
    for i, (ai, m) in enumerate(zip(a, masses, strict=True)):
        if ai > 0:  # an aluminium-like rod along x of the DH frame
            com.append((-ai / 2, 0.0, 0.0))
            inertia.append(_rod_inertia(m, ai, 0.04))
        else:  # a compact joint housing
            com.append((0.0, 0.0, -0.02 if i < 5 else -d6 / 2))
            inertia.append(np.eye(3) * m * 0.003)
    links = _table(
        a,
        alpha,
        d,
        qlim=(-PI, PI),
        vlim=2.0,
        alim=10.0,
        jlim=200.0,
        tau_lim=[200.0, 200.0, 100.0, 20.0, 20.0, 10.0],
        mass=masses,
        com=com,
        inertia=inertia,
        motor_inertia=1e-4,
        gear_ratio=[50.0, 50.0, 50.0, 30.0, 30.0, 30.0],
        radius=[0.06, 0.04, 0.04, 0.035, 0.035, 0.03],
    )
    return from_dh(
        links,
        name="elbow_6dof",
        structure="elbow_spherical_wrist",
        default_q=np.array([0.0, 0.6, -1.2, 0.0, 0.8, 0.0]),
    )


def ur5() -> Robot:
    """Return the Universal Robots UR5 (CB3) from its published DH parameters.

    Source: Universal Robots, "DH parameters for calculations of kinematics and
    dynamics" (support article): d1 = 0.089159, a2 = -0.425, a3 = -0.39225,
    d4 = 0.10915, d5 = 0.09465, d6 = 0.0823 m; α = (90°, 0, 0, 90°, -90°, 0);
    masses 3.7, 8.393, 2.275, 1.219, 1.219, 0.1879 kg and the centres of mass
    given there (in the DH frame of each link). UR does not publish inertia
    tensors; they are approximated as solid cylinders of the link's length and
    radius, as ``ur_description`` does. Joint limits ±2π, speed π rad/s (UR5
    datasheet: 180°/s), torque 150/150/150/28/28/28 N·m (UR5 joint sizes 3/3/3/1/1/1);
    acceleration 15 rad/s² and jerk 150 rad/s³ are our defaults. Collision radii
    (capsules, :mod:`robots.collision`) are the same cylinder radii: 60/54/60 mm
    for the size-3 shoulder, upper arm and elbow housings, 40/40/37.5 mm for the
    size-1 wrists and the flange (UR5 housings are 120 mm and 80-90 mm across).
    """
    d = [0.089159, 0.0, 0.0, 0.10915, 0.09465, 0.0823]
    a = [0.0, -0.425, -0.39225, 0.0, 0.0, 0.0]
    alpha = [PI / 2, 0.0, 0.0, PI / 2, -PI / 2, 0.0]
    m = [3.7, 8.393, 2.275, 1.219, 1.219, 0.1879]
    com = [
        (0.0, -0.02561, 0.00193),
        (0.2125, 0.0, 0.11336),
        (0.15, 0.0, 0.0265),
        (0.0, -0.0018, 0.01634),
        (0.0, 0.0018, 0.01634),
        (0.0, 0.0, -0.001159),
    ]
    # cylinder approximations (radius r, length h, axis): shoulder/wrists along the
    # joint axis (local y after the α = ±90° twists), upper arm/forearm along x.
    r = [0.06, 0.054, 0.06, 0.04, 0.04, 0.0375]
    h = [0.15, 0.425, 0.39225, 0.12, 0.12, 0.0345]
    inertias = []
    for i in range(6):
        axial = 0.5 * m[i] * r[i] ** 2
        trans = m[i] * (3 * r[i] ** 2 + h[i] ** 2) / 12.0
        if i in (1, 2):
            inertias.append(np.diag([axial, trans, trans]))
        elif i in (0, 3, 4):
            inertias.append(np.diag([trans, axial, trans]))
        else:
            inertias.append(np.diag([trans, trans, axial]))
    links = _table(
        a,
        alpha,
        d,
        qlim=(-2 * PI, 2 * PI),
        vlim=PI,
        alim=15.0,
        jlim=150.0,
        tau_lim=[150.0, 150.0, 150.0, 28.0, 28.0, 28.0],
        mass=m,
        com=com,
        inertia=inertias,
        radius=r,
    )
    return from_dh(
        links,
        name="ur5",
        structure="ur",
        default_q=np.array([0.0, -1.57, 1.57, -1.57, -1.57, 0.0]),
    )


def puma560() -> Robot:
    """Return the Unimation PUMA 560 with the classic (standard) DH table.

    Source: the kinematic table and inertial parameters of Armstrong, Khatib &
    Burdick (1986) as tabulated in Corke's Robotics Toolbox ``Puma560``: a2 =
    0.4318, a3 = 0.0203, d3 = 0.15005, d4 = 0.4318 m; α = (90°, 0, -90°, 90°,
    -90°, 0); masses (0, 17.4, 4.8, 0.82, 0.34, 0.09) kg with their COMs and
    principal inertias, rotor inertias 200e-6/33e-6 kg·m² and gear ratios
    62.61, 107.82, 53.71, 76.04, 71.92, 76.69 (magnitudes). Link 1's inertia is
    only given about its joint axis (0.35 kg·m² about y1); we make it isotropic,
    which leaves the dynamics unchanged since link 1 only turns about that axis.
    Joint limits (deg): ±160, [-45, 225], [-225, 45], [-110, 170], ±100, ±266.

    Frame 0 is at the shoulder: d1 = 0. Robotics Toolbox's ``Puma560`` puts frame
    0 on the floor with the 0.67183 m pedestal in d1, so its poses are these
    raised by 0.67183 m along z0 (same orientations); to match it, rebuild with
    ``from_dh(puma560().links, base=T)`` where ``T`` translates by (0, 0, 0.67183)
    — only the FK positions change; the Jacobian, D, C and g are the same.

    Collision radii 100/80/60/50/40/30 mm: the trunk and shoulder housing (about
    0.2 m across), the upper arm (about 0.16 m deep), the elbow, the forearm tube
    (about 0.1 m) and the wrist (about 0.08 and 0.06 m).
    """
    deg = PI / 180
    a = [0.0, 0.4318, 0.0203, 0.0, 0.0, 0.0]
    d = [0.0, 0.0, 0.15005, 0.4318, 0.0, 0.0]
    alpha = [PI / 2, 0.0, -PI / 2, PI / 2, -PI / 2, 0.0]
    m = [0.0, 17.4, 4.8, 0.82, 0.34, 0.09]
    com = [
        (0, 0, 0),
        (-0.3638, 0.006, 0.2275),
        (-0.0203, -0.0141, 0.070),
        (0, 0.019, 0),
        (0, 0, 0),
        (0, 0, 0.032),
    ]
    inertia = [
        np.diag([0.35, 0.35, 0.35]),
        np.diag([0.13, 0.524, 0.539]),
        np.diag([0.066, 0.086, 0.0125]),
        np.diag([1.8e-3, 1.3e-3, 1.8e-3]),
        np.diag([0.3e-3, 0.4e-3, 0.3e-3]),
        np.diag([0.15e-3, 0.15e-3, 0.04e-3]),
    ]
    jm = [200e-6, 200e-6, 200e-6, 33e-6, 33e-6, 33e-6]
    gr = [62.6111, 107.815, 53.7063, 76.0364, 71.923, 76.686]
    qlim = [(-160, 160), (-45, 225), (-225, 45), (-110, 170), (-100, 100), (-266, 266)]
    links = _table(
        a,
        alpha,
        d,
        qlim=[(lo * deg, hi * deg) for lo, hi in qlim],
        vlim=[8.0, 10.0, 10.0, 5.0, 5.0, 5.0],
        alim=20.0,
        jlim=200.0,
        tau_lim=[97.6, 186.4, 89.4, 24.2, 20.1, 21.3],
        mass=m,
        com=com,
        inertia=inertia,
        motor_inertia=jm,
        gear_ratio=gr,
        radius=[0.10, 0.08, 0.06, 0.05, 0.04, 0.03],
    )
    return from_dh(
        links,
        name="puma560",
        structure="puma",
        default_q=np.array([0.0, PI / 4, -PI, 0.0, PI / 4, 0.0]),
    )


def panda() -> Robot:
    """Return the Franka Emika Panda (7 DOF, redundant) from Franka's modified DH.

    Source: Franka Control Interface documentation, "Robot and interface
    specifications" (modified DH a, d, α; flange d = 0.107 m as the tool; joint
    position, velocity, acceleration, jerk and torque limits). Inertial parameters:
    Gaz, Cognetti, Oliva, Robuffo Giordano & De Luca, "Dynamic Identification of
    the Franka Emika Panda Robot With Retrieval of Feasible Parameters Using
    Penalty-Based Optimization", IEEE RA-L 2019 (as used in franka_description),
    in the modified-DH link frames. Collision radii 60 mm for links 1-5, 50 and
    40 mm for links 6-7 (the radii of franka_description's collision cylinders
    and capsules: the arm's housings are about 0.12 m across).
    """
    a = [0.0, 0.0, 0.0, 0.0825, -0.0825, 0.0, 0.088]
    d = [0.333, 0.0, 0.316, 0.0, 0.384, 0.0, 0.0]
    alpha = [0.0, -PI / 2, PI / 2, PI / 2, -PI / 2, PI / 2, PI / 2]
    qlim = [
        (-2.8973, 2.8973),
        (-1.7628, 1.7628),
        (-2.8973, 2.8973),
        (-3.0718, -0.0698),
        (-2.8973, 2.8973),
        (-0.0175, 3.7525),
        (-2.8973, 2.8973),
    ]
    vlim = [2.1750, 2.1750, 2.1750, 2.1750, 2.6100, 2.6100, 2.6100]
    alim = [15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0]
    jlim = [7500.0, 3750.0, 5000.0, 6250.0, 7500.0, 10000.0, 10000.0]
    taus = [87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0]
    radii = [0.06, 0.06, 0.06, 0.06, 0.06, 0.05, 0.04]
    m = [4.970684, 0.646926, 3.228604, 3.587895, 1.225946, 1.666555, 0.735522]
    com = [
        (3.875e-03, 2.081e-03, -4.762e-02),
        (-3.141e-03, -2.872e-02, 3.495e-03),
        (2.7518e-02, 3.9252e-02, -6.6502e-02),
        (-5.317e-02, 1.04419e-01, 2.7454e-02),
        (-1.1953e-02, 4.1065e-02, -3.8437e-02),
        (6.0149e-02, -1.4117e-02, -1.0517e-02),
        (1.0517e-02, -4.252e-03, 6.1597e-02),
    ]
    # (ixx, ixy, ixz, iyy, iyz, izz)
    I6 = [
        (7.0337e-01, -1.3900e-04, 6.7720e-03, 7.0661e-01, 1.9169e-02, 9.1170e-03),
        (7.9620e-03, -3.9250e-03, 1.0254e-02, 2.8110e-02, 7.0400e-04, 2.5995e-02),
        (3.7242e-02, -4.7610e-03, -1.1396e-02, 3.6155e-02, -1.2805e-02, 1.0830e-02),
        (2.5853e-02, 7.7960e-03, -1.3320e-03, 1.9552e-02, 8.6410e-03, 2.8323e-02),
        (3.5549e-02, -2.1170e-03, -4.0370e-03, 2.9474e-02, 2.2900e-04, 8.6270e-03),
        (1.9640e-03, 1.0900e-04, -1.1580e-03, 4.3540e-03, 3.4100e-04, 5.4330e-03),
        (1.2516e-02, -4.2800e-04, -1.1960e-03, 1.0027e-02, -7.4100e-04, 4.8150e-03),
    ]
    inertia = [
        np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
        for xx, xy, xz, yy, yz, zz in I6
    ]
    links = _table(
        a,
        alpha,
        d,
        qlim=qlim,
        vlim=vlim,
        alim=alim,
        jlim=jlim,
        tau_lim=taus,
        mass=m,
        com=com,
        inertia=inertia,
        radius=radii,
    )
    tool = np.eye(4)
    tool[2, 3] = 0.107
    return from_dh(
        links,
        name="panda",
        convention="modified",
        tool=tool,
        structure="panda",
        default_q=np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]),
    )


CATALOG = {
    "planar_2r": planar_2r,
    "planar_3r": planar_3r,
    "remote_2link": remote_2link,
    "five_bar": five_bar,
    "cartesian_ppp": cartesian_ppp,
    "elbow_6dof": elbow_6dof,
    "ur5": ur5,
    "puma560": puma560,
    "panda": panda,
}

__all__ = list(CATALOG) + ["CATALOG"]
