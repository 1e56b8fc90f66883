"""armtrack ``planner``: IK, joint and Cartesian paths, time-optimal trajectories."""

from .errors import InfeasibleTrajectory, PlanningError, SingularPath
from .ik import IKResult, ik, ik_step
from .limits import Limits
from .timing import ptp, through
from .trajectory import Trajectory
from .path import circ, lin
from .tasks import Task, pick_and_place
