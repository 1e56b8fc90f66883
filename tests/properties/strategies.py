"""Hypothesis strategies for random serial robots and their states.

A drawn :class:`RobotCase` keeps the DH table, convention, base and tool next to
the built :class:`robots.Robot`, so that tests can rebuild the kinematics from
elementary transforms without trusting the robot's own bookkeeping.

Inertias are physically valid by construction: principal moments
``(b + c, a + c, a + b)`` with ``a, b, c > 0`` (the moments of a body whose mass
distribution has second moments a, b, c along its principal axes, so they are
positive and satisfy the triangle inequality), rotated as ``R diag(p) Rᵀ`` with
R drawn from a uniformly random unit quaternion.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np
from hypothesis import HealthCheck, Phase, settings
from hypothesis import strategies as st

from robots import DHLink, Robot, from_dh

# Angles that real DH tables are full of; exact multiples of pi/2 make axes exactly
# parallel or perpendicular, which is where rounding and URDF rpy (gimbal lock at
# pitch ±pi/2) are most fragile.
SPECIAL_ANGLES = (0.0, math.pi / 2, -math.pi / 2, math.pi, -math.pi)


def bounded(
    max_examples: int,
    *,
    shrink: bool = True,
    suppress: tuple[HealthCheck, ...] = (
        HealthCheck.too_slow,
        HealthCheck.data_too_large,
    ),
) -> settings:
    """Return reproducible, bounded hypothesis settings.

    ``derandomize`` fixes the examples for a given test function; ``database=None``
    keeps the shared tree free of ``.hypothesis`` directories. Robot construction
    draws many numbers, so ``too_slow``/``data_too_large`` would fire on 7-joint
    chains although each example is only a few milliseconds (the default
    ``suppress``). ``shrink=False`` runs only the explicit and generated examples:
    for tests whose examples are slow and whose failure message already prints the
    whole example.
    """
    phases = {} if shrink else {"phases": (Phase.explicit, Phase.generate)}
    return settings(
        max_examples=max_examples,
        deadline=None,
        derandomize=True,
        database=None,
        suppress_health_check=list(suppress),
        **phases,
    )


def finite(lo: float, hi: float) -> st.SearchStrategy[float]:
    """Floats in [lo, hi], never NaN/inf (hypothesis also tries the ends)."""
    return st.floats(lo, hi, allow_nan=False, allow_infinity=False)


angles = st.one_of(st.sampled_from(SPECIAL_ANGLES), finite(-math.pi, math.pi))


@st.composite
def rotations(draw: st.DrawFn) -> np.ndarray:
    """Return a random 3x3 rotation matrix (from a normalised quaternion)."""
    w, x, y, z = (draw(finite(-1.0, 1.0)) for _ in range(4))
    norm = math.sqrt(w * w + x * x + y * y + z * z)
    if norm < 1e-3:
        return np.eye(3)
    w, x, y, z = w / norm, x / norm, y / norm, z / norm
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


@st.composite
def inertias(draw: st.DrawFn, scale: float = 1.0) -> np.ndarray:
    """Return a physically valid inertia ``R diag(p) Rᵀ`` [kg·m²] (× scale²)."""
    a, b, c = (draw(finite(1e-3, 0.5)) for _ in range(3))
    p = np.array([b + c, a + c, a + b]) * scale**2
    R = draw(rotations())
    inertia = R @ np.diag(p) @ R.T
    return 0.5 * (inertia + inertia.T)


@st.composite
def transforms(draw: st.DrawFn, scale: float = 1.0) -> np.ndarray:
    """Return a random rigid transform with translation within ±scale."""
    T = np.eye(4)
    T[:3, :3] = draw(rotations())
    T[:3, 3] = [draw(finite(-scale, scale)) for _ in range(3)]
    return T


@st.composite
def dh_links(
    draw: st.DrawFn,
    *,
    scale: float = 1.0,
    motor: bool = True,
    joint: str | None = None,
    massless: bool = False,
) -> DHLink:
    """Return one random DH row with random inertial data.

    Lengths (a, d, prismatic offset, COM) are within ±scale metres; the inertia
    scales with scale² so that a scaled robot is a geometrically similar one.
    """
    kind = joint or draw(st.sampled_from(["revolute", "prismatic"]))
    length = finite(-scale, scale)
    offset = angles if kind == "revolute" else finite(-0.5 * scale, 0.5 * scale)
    if massless:
        mass, com, inertia = 0.0, (0.0, 0.0, 0.0), np.zeros((3, 3))
    else:
        mass = draw(finite(0.1, 10.0))
        com = tuple(draw(length) for _ in range(3))
        inertia = draw(inertias(scale))
    motor_inertia, gear_ratio = 0.0, 1.0
    if motor and draw(st.booleans()):
        motor_inertia = draw(finite(1e-6, 1e-3))
        gear_ratio = draw(finite(1.0, 100.0))
    return DHLink(
        a=draw(length),
        alpha=draw(angles),
        d=draw(length),
        theta=draw(angles),
        joint=kind,
        offset=draw(offset),
        mass=mass,
        com=com,
        inertia=inertia,
        motor_inertia=motor_inertia,
        gear_ratio=gear_ratio,
    )


@dataclass(frozen=True)
class RobotCase:
    """A random robot together with the data it was built from."""

    links: list[DHLink]
    convention: str
    base: np.ndarray
    tool: np.ndarray
    gravity: np.ndarray
    scale: float = 1.0
    robot: Robot = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "robot", self.build())

    def build(self, **overrides: object) -> Robot:
        """Build the robot (again), optionally with other links/convention/..."""
        kw = dict(
            links=self.links,
            convention=self.convention,
            base=self.base,
            tool=self.tool,
            gravity=self.gravity,
        )
        kw.update(overrides)
        links = kw.pop("links")
        return from_dh(links, name="random", **kw)  # type: ignore[arg-type]

    def with_links(self, links: list[DHLink]) -> RobotCase:
        """Return the same case with another DH table."""
        return replace(self, links=list(links))

    @property
    def n(self) -> int:
        """Number of joints."""
        return len(self.links)

    @property
    def is_prismatic(self) -> np.ndarray:
        """(n,) bool mask of prismatic joints."""
        return np.array([L.joint == "prismatic" for L in self.links])

    @property
    def has_motor_inertia(self) -> bool:
        """True if some link reflects a motor inertia onto D's diagonal."""
        return any(L.motor_inertia > 0 for L in self.links)

    def reach(self, q: np.ndarray) -> float:
        """Return an upper bound on any frame's distance from the base [m].

        Sum of every length in the chain at q (a, d, prismatic travel) plus the
        base and tool translations; the natural unit for FK/Jacobian tolerances.
        """
        total = float(np.abs(self.base[:3, 3]).sum() + np.abs(self.tool[:3, 3]).sum())
        for L, qi in zip(self.links, q, strict=True):
            total += abs(L.a) + abs(L.d)
            if L.joint == "prismatic":
                total += abs(L.offset) + abs(qi)
        return max(total, self.scale)

    def total_mass(self) -> float:
        """Sum of link masses [kg]."""
        return float(sum(L.mass for L in self.links))


@st.composite
def robot_cases(
    draw: st.DrawFn,
    *,
    min_n: int = 1,
    max_n: int = 7,
    convention: str | None = None,
    motor: bool = True,
    scale: float = 1.0,
    base_and_tool: bool = True,
    joints: st.SearchStrategy[str] | None = None,
) -> RobotCase:
    """Return a random DH robot: 1-7 joints, mixed types, random inertia.

    Args:
        convention: "standard"/"modified", or None to draw one.
        motor: allow optional motor inertia and gear ratio per link.
        scale: characteristic length [m] of the chain.
        base_and_tool: draw random base and tool transforms (else identity).
        joints: strategy for the joint types (default: revolute or prismatic).
    """
    n = draw(st.integers(min_n, max_n))
    conv = convention or draw(st.sampled_from(["standard", "modified"]))
    kinds = joints or st.sampled_from(["revolute", "prismatic"])
    links = [
        draw(dh_links(scale=scale, motor=motor, joint=draw(kinds))) for _ in range(n)
    ]
    if base_and_tool and draw(st.booleans()):
        base, tool = draw(transforms(scale)), draw(transforms(scale))
    else:
        base, tool = np.eye(4), np.eye(4)
    direction = draw(st.sampled_from([(0, 0, -1), (0, -1, 0), (1, 0.5, -2)]))
    g = 9.81 * np.asarray(direction, float) / np.linalg.norm(direction)
    return RobotCase(links, conv, base, tool, g, scale)


@st.composite
def configurations(
    draw: st.DrawFn, case: RobotCase, revolute_range: float = math.pi
) -> np.ndarray:
    """Return q: revolute in ±revolute_range [rad], prismatic in ±scale [m]."""
    return np.array(
        [
            draw(finite(-case.scale, case.scale))
            if L.joint == "prismatic"
            else draw(finite(-revolute_range, revolute_range))
            for L in case.links
        ]
    )


def vectors(n: int, bound: float) -> st.SearchStrategy[np.ndarray]:
    """Return a strategy of (n,) float vectors within ±bound."""
    return st.lists(finite(-bound, bound), min_size=n, max_size=n).map(np.array)


@st.composite
def states(
    draw: st.DrawFn, case: RobotCase
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return (q, qd, qdd): qd within ±2 (rad or m)/s, qdd within ±5 /s²."""
    return (
        draw(configurations(case)),
        draw(vectors(case.n, 2.0)),
        draw(vectors(case.n, 5.0)),
    )


@st.composite
def robots_with_states(
    draw: st.DrawFn, **kwargs: object
) -> tuple[RobotCase, np.ndarray, np.ndarray, np.ndarray]:
    """Return (case, q, qd, qdd) for a random robot (kwargs go to robot_cases)."""
    case = draw(robot_cases(**kwargs))  # type: ignore[arg-type]
    q, qd, qdd = draw(states(case))
    return case, q, qd, qdd


def seeded_case(
    n: int, seed: int, *, convention: str = "standard", scale: float = 1.0
) -> RobotCase:
    """Return a reproducible random robot drawn with numpy (for plain pytest tests).

    Joint types alternate R, P, R, R, P, ... so every n >= 2 mixes both kinds.
    """
    rng = np.random.default_rng(seed)
    links = []
    for i in range(n):
        kind = "prismatic" if i % 3 == 1 else "revolute"
        a, b, c = rng.uniform(1e-3, 0.5, 3)
        Q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        inertia = Q @ np.diag([b + c, a + c, a + b]) @ Q.T * scale**2
        links.append(
            DHLink(
                a=rng.uniform(-scale, scale),
                alpha=rng.uniform(-math.pi, math.pi),
                d=rng.uniform(-scale, scale),
                theta=rng.uniform(-math.pi, math.pi),
                joint=kind,
                offset=rng.uniform(-0.5, 0.5) * (scale if kind == "prismatic" else 1),
                mass=rng.uniform(0.1, 10.0),
                com=tuple(rng.uniform(-scale, scale, 3)),
                inertia=0.5 * (inertia + inertia.T),
            )
        )
    g = np.array([0.0, 0.0, -9.81])
    return RobotCase(links, convention, np.eye(4), np.eye(4), g, scale)
