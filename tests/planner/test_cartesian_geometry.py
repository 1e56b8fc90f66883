"""planner.cartesian.geometry against scipy's rotations and dense sampling."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation, Slerp

from planner.cartesian.geometry import (
    ArcPath,
    LinePath,
    quaternions,
    rot_angles,
    rotvecs,
)
from planner.cartesian.geometry import Slerp as OurSlerp


def _rotations(rng, m=200):
    """Random rotations plus angles near 0 and near π (the hard cases)."""
    axes = rng.normal(size=(m, 3))
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    ang = np.concatenate(
        [
            rng.uniform(0.0, np.pi, m - 60),
            rng.uniform(0.0, 1e-7, 20),
            np.pi - rng.uniform(0.0, 1e-7, 20),
            np.full(20, np.pi),
        ]
    )
    return Rotation.from_rotvec(axes * ang[:, None]).as_matrix(), axes * ang[:, None]


def test_rotation_vectors_and_angles_match_scipy() -> None:
    R, rv = _rotations(np.random.default_rng(0))
    ref = Rotation.from_matrix(R)
    q = quaternions(R)
    # same rotation: q and -q are one, ours has w >= 0
    qs = ref.as_quat()
    np.testing.assert_allclose(np.abs(np.einsum("mi,mi->m", q, qs)), 1.0, atol=1e-12)
    np.testing.assert_allclose(rot_angles(R), np.linalg.norm(rv, axis=1), atol=1e-12)
    got = rotvecs(R)
    # at exactly π the vector's sign is arbitrary: compare the rotations
    np.testing.assert_allclose(
        Rotation.from_rotvec(got).as_matrix(), R, atol=1e-12, rtol=0
    )
    small = np.linalg.norm(rv, axis=1) < np.pi - 1e-3
    np.testing.assert_allclose(got[small], rv[small], atol=1e-12)


def test_slerp_matches_scipy() -> None:
    rng = np.random.default_rng(1)
    R, _ = _rotations(rng, 80)
    s = np.sort(rng.uniform(0.0, 1.0, 50))
    for R0, R1 in zip(R[:40], R[40:], strict=True):
        if rot_angles((R0.T @ R1)[None])[0] > np.pi - 1e-3:
            continue  # the geodesic is not unique at π
        ref = Slerp([0.0, 1.0], Rotation.from_matrix(np.stack([R0, R1])))(s)
        ours = OurSlerp(R0, R1)
        np.testing.assert_allclose(ours(s), ref.as_matrix(), atol=1e-12)


def _pose(rng, p):
    T = np.eye(4)
    T[:3, :3] = Rotation.from_rotvec(rng.normal(size=3)).as_matrix()
    T[:3, 3] = p
    return T


@pytest.mark.parametrize("kind", ["line", "arc"])
def test_nearest_point_matches_dense_sampling_of_the_window(kind) -> None:
    rng = np.random.default_rng(2)
    T0 = _pose(rng, [0.3, 0.1, 0.4])
    T1 = _pose(rng, [0.1, -0.2, 0.5])
    if kind == "line":
        path = LinePath(T0, T1)
    else:
        path = ArcPath(T0, _pose(rng, [0.35, -0.15, 0.3]), T1)
    m = 300
    lo = rng.uniform(0.0, 0.7, m)
    hi = lo + rng.uniform(0.01, 0.3, m)
    # points near the path (and some far from it, where the window clips)
    p = path.positions(rng.uniform(-0.2, 1.2, m)) + rng.normal(scale=0.05, size=(m, 3))
    R = np.broadcast_to(np.eye(3), (m, 3, 3))
    s = path.nearest(p, R, lo, hi)
    assert (s >= lo).all() and (s <= hi).all()
    d = np.linalg.norm(path.positions(s) - p, axis=1)
    grid = np.linspace(0.0, 1.0, 4001)
    for k in range(m):
        g = grid[(grid >= lo[k]) & (grid <= hi[k])]
        g = np.concatenate([[lo[k], hi[k]], g])
        dense = np.linalg.norm(path.positions(g) - p[k], axis=1).min()
        assert d[k] <= dense + 1e-12


def test_arc_passes_its_three_points_at_constant_radius() -> None:
    rng = np.random.default_rng(3)
    p0, pv, p1 = np.array([0.4, 0.0, 0.3]), np.array([0.3, 0.2, 0.35]), [0.1, 0.3, 0.3]
    arc = ArcPath(_pose(rng, p0), _pose(rng, pv), _pose(rng, p1))
    P = arc.positions(np.linspace(0.0, 1.0, 101))
    np.testing.assert_allclose(P[0], p0, atol=1e-12)
    np.testing.assert_allclose(P[-1], p1, atol=1e-12)
    r = np.linalg.norm(P - arc.centre, axis=1)
    np.testing.assert_allclose(r, arc.radius, atol=1e-12)
    # the via point lies on the swept part of the circle
    assert np.linalg.norm(P - pv, axis=1).min() < arc.radius * np.pi / 100
    # equal arc-length steps for equal s steps
    steps = np.linalg.norm(np.diff(P, axis=0), axis=1)
    np.testing.assert_allclose(steps, steps[0], rtol=1e-9)


def test_nearest_point_of_a_pure_rotation_is_found_by_orientation() -> None:
    rng = np.random.default_rng(4)
    T0 = _pose(rng, [0.3, 0.1, 0.4])
    T1 = T0.copy()
    T1[:3, :3] = T0[:3, :3] @ Rotation.from_rotvec([0.2, -0.5, 0.3]).as_matrix()
    line = LinePath(T0, T1)
    s = rng.uniform(0.0, 1.0, 50)
    P = line.poses(s)
    got = line.nearest(P[:, :3, 3], P[:, :3, :3], np.zeros(50), np.ones(50))
    np.testing.assert_allclose(got, s, atol=1e-9)
