"""armtrack ``planner``: IK, joint and Cartesian paths, time-optimal trajectories."""

from .errors import InfeasibleTrajectory, PlanningError, SingularPath
from .limits import Limits
from .ik import IKResult, ik, ik_step
from .trajectory import Trajectory
from .timing import ptp, through
