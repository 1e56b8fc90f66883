"""controllers.base.as_gain: what a gain may be (oracle: the documented forms)."""

from __future__ import annotations

import numpy as np
import pytest

from controllers.base import as_gain
from robots.errors import InvalidArgument


@pytest.mark.parametrize("k", [np.array([1 + 2j, 1.0, 1.0]), [1j, 0, 0], 2j])
def test_complex_gains_are_refused(k):
    # (they used to lose their imaginary part with only a numpy ComplexWarning)
    with pytest.raises(InvalidArgument, match="kp must be .*real numbers") as e:
        as_gain(k, 3, "kp")
    assert e.value.argument == "kp"


def test_gains_are_fresh_read_only_copies():
    k = np.array([1.0, 2.0, 3.0])
    g = as_gain(k, 3, "kp")
    assert g is not k and k.flags.writeable and not g.flags.writeable
    np.testing.assert_array_equal(g, k)


def test_model_controllers_repr_names_class_model_and_gains():
    from controllers import ComputedTorque, PDGravity
    from robots import models

    robot = models.ur5()
    for cls in (PDGravity, ComputedTorque):
        text = repr(cls(robot, kp=3.0, kd=[1, 2, 3, 4, 5, 6]))
        assert text.startswith(f"{cls.__name__}(model='ur5', kp=array([3., 3.")
        assert "kd=array([1., 2., 3., 4., 5., 6.])" in text
