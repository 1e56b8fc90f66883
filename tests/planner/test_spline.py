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
