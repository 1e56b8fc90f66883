"""planner.spline: the clamped cubic spline against scipy and its own identities."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.interpolate import CubicSpline

from planner.spline import JointPath, clamped_coeffs


@pytest.mark.parametrize("m", [2, 3, 4, 7, 30])
def test_clamped_coeffs_equal_scipy_cubic_spline(m) -> None:
    rng = np.random.default_rng(m)
    W = rng.uniform(-2.0, 2.0, (m, 5))
    knots = np.concatenate([[0.0], np.cumsum(rng.uniform(0.05, 3.0, m - 1))])
    ref = CubicSpline(knots, W, bc_type="clamped")
    c = clamped_coeffs(knots, W)
    np.testing.assert_allclose(
        c, np.transpose(ref.c[::-1], (1, 0, 2)), rtol=1e-11, atol=1e-11
    )


def test_joint_path_interpolates_clamped_and_c2() -> None:
    rng = np.random.default_rng(4)
    W = rng.uniform(-2.0, 2.0, (9, 6))
    path = JointPath(W)
    q, dq, _ = path.evaluate(path.knots)
    np.testing.assert_allclose(q, W, atol=1e-12)
    np.testing.assert_allclose(dq[[0, -1]], 0.0, atol=1e-12)
    # continuity of q, q', q'' across interior knots: evaluate each piece at its end
    c = path.coeffs
    h = np.diff(path.knots)[:-1, None]
    end = [
        c[:-1, 0] + h * (c[:-1, 1] + h * (c[:-1, 2] + h * c[:-1, 3])),
        c[:-1, 1] + h * (2 * c[:-1, 2] + 3 * h * c[:-1, 3]),
        2 * c[:-1, 2] + 6 * h * c[:-1, 3],
    ]
    start = [c[1:, 0], c[1:, 1], 2 * c[1:, 2]]
    for a, b in zip(end, start, strict=True):
        np.testing.assert_allclose(a, b, atol=1e-10)


def test_qlim_check_of_the_spline_agrees_with_dense_sampling() -> None:
    # the enclosure shortcut and the exact extrema against 20 001 samples per path
    from planner import InfeasibleTrajectory
    from planner.through import check_path_within_qlim
    from robots import models

    robot = models.ur5()
    lo, hi = robot.qlim[:, 0], robot.qlim[:, 1]
    rng = np.random.default_rng(8)
    seen = {True: 0, False: 0}
    for _ in range(60):
        W = rng.uniform(0.9 * lo, 0.9 * hi, (5, 6))
        path = JointPath(W)
        q, _, _ = path.evaluate(np.linspace(0.0, path.length, 20001))
        over = max((q - hi).max(), (lo - q).max())
        if abs(over) < 1e-6:
            continue  # too close to call by sampling
        try:
            check_path_within_qlim(path, robot)
            refused = False
        except InfeasibleTrajectory:
            refused = True
        assert refused == (over > 0), over
        seen[refused] += 1
    assert seen[True] >= 5 and seen[False] >= 5
