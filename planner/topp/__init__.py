"""TOPP-RA time parameterisation of a joint path (see :mod:`.solve` for the maths).

* :mod:`.stages`: the closed-form stage lines of every grid interval;
* :mod:`.passes`: the backward (controllable sets) and forward passes;
* :mod:`.dynamics`: torque terms a(s), b(s), c(s) by batched RNEA;
* :mod:`.check`: the continuous limit check and the tightening of the stages;
* :mod:`.solve`: :func:`topp` and :class:`ToppResult`;
* :mod:`.compose`: ``q(s(t))`` as a :class:`~planner.trajectory.Trajectory`.
"""

from .compose import path_trajectory
from .solve import MAX_GRID, ToppResult, topp

__all__ = ["MAX_GRID", "ToppResult", "path_trajectory", "topp"]
