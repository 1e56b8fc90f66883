"""Deferred certification of the smoothing shortcuts against dense sampling."""

import numpy as np
import pytest

from planner.plan.deferred import deferred_smoothing
from planner.plan.search import search
from planner.plan.validity import Validity
from robots.errors import InvalidArgument
from tests.support.arms import plate_scene


class _AcceptAll(Validity):
    """A lazy check that accepts every motion: every shortcut stays pending."""

    def motion(self, qa, qb, precheck=True):
        self.motions_checked += 1
        return True


def _sigma(robot, q):
    return np.linalg.svd(robot.jacobian(q), compute_uv=False)[-1]


def _setup():
    robot, scene = plate_scene()
    v = Validity(robot, scene, 0.01)
    # two valid ends whose straight segment the plate blocks (joint 1 swings
    # the arm through it), joined by a certified search path around it
    qa = np.array([0.297, -1.11, 1.924, -0.839, -1.662, 0.154])
    qb = qa.copy()
    qb[0] = -3.117
    assert v.state(qa) and v.state(qb) and not scene.check_motion(qa, qb)
    found = search(v, qa, qb, "RRTConnect", 5.0, 1)
    assert found.waypoints is not None and len(found.waypoints) > 3
    return robot, scene, v, found.waypoints


def _dense_ok(robot, scene, P, clearance):
    """Oracle: collision-free and σ_min ≥ clearance at 2 mrad joint steps."""
    for a, b in zip(P[:-1], P[1:], strict=True):
        m = max(2, int(np.max(np.abs(b - a)) / 2e-3))
        for s in np.linspace(0.0, 1.0, m + 1):
            q = a + s * (b - a)
            if scene.in_collision(q) or _sigma(robot, q) < clearance - 1e-9:
                return False
    return True


def test_deferred_shortcuts_keep_the_path_valid_when_the_lazy_check_lies():
    robot, scene, v, W = _setup()
    lazy = _AcceptAll(robot, scene, 0.01)
    for seed in range(4):
        out = deferred_smoothing(W, lazy, v, np.random.default_rng(seed)).resolve_all()
        np.testing.assert_array_equal(out[0], W[0])
        np.testing.assert_array_equal(out[-1], W[-1])
        assert np.all(np.linalg.norm(np.diff(out, axis=0), axis=1) > 1e-9)
        assert _dense_ok(robot, scene, out, 0.01)
        length = lambda P: np.linalg.norm(np.diff(P, axis=0), axis=1).sum()  # noqa: E731
        assert length(out) <= length(W) + 1e-9
    # some pending shortcuts were refuted: their fallbacks were used
    assert not all(v._known.values())


def test_deferred_shortcuts_with_the_search_checks_match_dense_sampling():
    robot, scene, v, W = _setup()
    lazy = Validity(robot, scene, 0.01, 0.35, lazy=True)
    out = deferred_smoothing(W, lazy, v, np.random.default_rng(7)).resolve_all()
    assert _dense_ok(robot, scene, out, 0.01)


def test_first_collision_is_the_first_row_in_collision():
    robot, scene, _, _ = _setup()
    rng = np.random.default_rng(8)
    Q = np.array([robot.random_q(rng) for _ in range(60)])
    hits = [scene.in_collision(q) for q in Q]
    assert any(hits) and not all(hits)
    expected = hits.index(True)
    assert scene.first_collision(Q) == expected
    free = Q[~np.array(hits)]
    assert scene.first_collision(free) == -1
    with pytest.raises(InvalidArgument, match="Q must be"):
        scene.first_collision(Q[:, :5])
    with pytest.raises(InvalidArgument, match="finite"):
        scene.first_collision(np.full((2, 6), np.nan))


def test_resolving_next_to_a_failure_keeps_the_crossing_flags_aligned():
    from planner.plan.api import _resolve_near
    from planner.plan.deferred import PendingPath

    robot, scene, v, W = _setup()
    lazy = _AcceptAll(robot, scene, 0.01)
    path = deferred_smoothing(W, lazy, v, np.random.default_rng(1))
    assert any(p is not None for p in path.pend)
    # a certified (crossing) segment joined at the end keeps its flag, last
    step = PendingPath.of(path.V[-1:] + np.array([[0.01, 0, 0, 0, 0, 0]]))
    path = PendingPath.join([path, step])
    relax = np.zeros(len(path.pend), dtype=bool)
    relax[-1] = True
    for _ in range(50):  # resolve everything, a neighbourhood at a time
        k = next((j for j, p in enumerate(path.pend) if p is not None), None)
        if k is None:
            break
        out = _resolve_near(path, relax, k)
        if out is not None:
            relax = out
        assert relax.shape == (len(path.pend),) and relax[-1] and relax.sum() == 1
    assert all(p is None for p in path.pend)
    assert _dense_ok(robot, scene, path.V, 0.01)


def test_search_steps_are_at_most_the_search_range():
    from planner.plan.search import SEARCH_RANGE

    robot, scene, v, W = _setup()  # a certified RRTConnect path around the plate
    steps = np.linalg.norm(np.diff(W, axis=0), axis=1)
    assert len(W) > 3 and steps.max() <= SEARCH_RANGE + 1e-9
