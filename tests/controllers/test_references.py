"""Quintic reference: ends at rest, derivatives match finite differences."""

import numpy as np
import pytest

from controllers import Quintic
from robots import ArmtrackError


def test_ends_hold_and_derivatives_match_finite_differences():
    q0, q1 = np.array([0.1, -0.3, 2.0]), np.array([1.0, 0.2, -1.0])
    ref = Quintic(q0, q1, 1.7)
    for t, q in ((0.0, q0), (1.7, q1), (-1.0, q0), (5.0, q1)):
        qq, qd, qdd = ref.sample(t)
        np.testing.assert_allclose(qq, q, atol=1e-15)
        np.testing.assert_allclose(qd, 0, atol=1e-15)
        np.testing.assert_allclose(qdd, 0, atol=1e-12)
    t = np.linspace(0.05, 1.65, 50)
    h = 1e-6
    q, qd, qdd = ref.sample(t)
    assert q.shape == (50, 3)
    np.testing.assert_allclose(
        qd, (ref.sample(t + h)[0] - ref.sample(t - h)[0]) / (2 * h), atol=1e-7
    )
    np.testing.assert_allclose(
        qdd, (ref.sample(t + h)[1] - ref.sample(t - h)[1]) / (2 * h), atol=1e-6
    )


@pytest.mark.parametrize(
    "args, match",
    [
        (([0, 0], [1, 1, 1], 1.0), "q1 must have the length of q0"),
        (([0, np.nan], [1, 1], 1.0), "q0 must be finite"),
        (([0, 0], [1, 1], 0.0), "duration must be > 0"),
    ],
)
def test_bad_input(args, match):
    with pytest.raises(ArmtrackError, match=match):
        Quintic(*args)
