"""armtrack ``planner``: IK, joint and Cartesian paths, time-optimal trajectories."""

from .cartesian import circ, lin
from .errors import (
    AspectCrossingRefused,
    EndpointInCollision,
    EndpointNearSingularity,
    GoalUnreachable,
    IKFailure,
    InfeasibleTrajectory,
    NoPathFound,
    PathInCollision,
    PlanningError,
    SingularityWarning,
    SingularPath,
    WorkLimitExceeded,
)
from .ik import IKResult, ik, ik_step
from .limits import Limits
from .plan import plan
from .ptp import ptp
from .tasks import Task, pick_and_place
from .through import through
from .trajectory import Trajectory
