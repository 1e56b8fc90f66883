"""Model-mismatch copies of robots: :func:`perturb`."""

from __future__ import annotations

from typing import Any

import numpy as np
import pinocchio as pin

from .errors import InvalidArgument
from .validation import as_scalar


def perturb(model: Any, mass: float = 1.10, *, inertia: float | None = None) -> Any:
    """Return a copy of ``model`` whose link masses and inertias are scaled.

    The centres of mass stay where they are; the original is untouched.

    Args:
        model: a :class:`~robots.Robot` or a Lagrangian catalog model (anything
            with a ``perturbed(mass=, inertia=)`` method).
        mass: factor on every link mass (> 0); 1.10 is a +10 % error.
        inertia: factor on every rotational inertia about the COM (default: the
            same as ``mass``, i.e. a uniformly denser arm).

    Raises:
        InvalidArgument: a factor that is not a positive finite number, or a model
            armtrack cannot perturb.
    """
    from .robot import Robot

    k_m = as_scalar(mass, "mass", positive=True)
    k_i = k_m if inertia is None else as_scalar(inertia, "inertia", positive=True)
    if isinstance(model, Robot):
        new = model.copy()
        for j in range(1, new.model.njoints):
            Y = new.model.inertias[j]
            new.model.inertias[j] = pin.Inertia(
                Y.mass * k_m, np.array(Y.lever), np.array(Y.inertia) * k_i
            )
        new.name = f"{model.name}*perturbed(mass={k_m:g}, inertia={k_i:g})"
        return new
    if hasattr(model, "perturbed"):
        return model.perturbed(mass=k_m, inertia=k_i)
    raise InvalidArgument(
        f"model must be a robots.Robot or a catalog Lagrangian model, got "
        f"{type(model).__name__}",
        argument="model",
    )
