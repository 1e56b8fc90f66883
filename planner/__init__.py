"""armtrack ``planner``: IK, joint and Cartesian paths, time-optimal trajectories."""

from .errors import (
    IKFailure,
    InfeasibleTrajectory,
    PlanningError,
    SingularityWarning,
    SingularPath,
)
from .ik import IKResult, ik, ik_step
from .limits import Limits
from .path import circ, lin
from .ptp import ptp
from .tasks import Task, pick_and_place
from .through import through
from .trajectory import Trajectory
