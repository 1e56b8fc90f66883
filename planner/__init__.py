"""armtrack ``planner``: IK, joint and Cartesian paths, time-optimal trajectories."""

from .errors import (
    AspectCrossingRefused,
    EndpointInCollision,
    EndpointNearSingularity,
    GoalUnreachable,
    IKFailure,
    InfeasibleTrajectory,
    NoPathFound,
    PlanningError,
    SingularityWarning,
    SingularPath,
)
from .ik import IKResult, ik, ik_step
from .limits import Limits
from .path import circ, lin
from .plan import plan
from .tasks import Task, pick_and_place
from .timing import ptp, through
from .trajectory import Trajectory
