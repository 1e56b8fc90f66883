"""The robots, configurations and trajectory the bad-input batteries call with.

Built once at import and shared by the battery files (``tests/bad_input_support.py``
describes the battery).
"""

from __future__ import annotations

import numpy as np

from planner import ptp
from robots import models

UR5 = models.ur5()
R2 = models.planar_2r()
PANDA = models.panda()
ELBOW = models.elbow_6dof()
Q_UR5 = np.array([0.1, -1.2, 1.3, -1.6, -1.5, 0.2])
Q_R2 = np.array([0.3, 0.6])
T_UR5 = UR5.fk(Q_UR5)
TRAJ_R2 = ptp(R2, [0.0, 0.0], [0.4, -0.3])
