"""armtrack ``robots``: robot models — kinematics, singularity measures, dynamics.

Public API: :class:`DHLink`, :class:`Robot`, :func:`from_dh`, :func:`from_urdf`,
:mod:`models`, :func:`perturb`, :class:`ArmtrackError`; collision scenes:
:class:`Scene` with the shapes :class:`Box`, :class:`Sphere`, :class:`Cylinder`,
:class:`Capsule`, :class:`Mesh`.
"""

from __future__ import annotations

from . import models
from .description import from_file, to_file
from .dh import DHLink, from_dh
from .errors import ArmtrackError
from .perturb import perturb
from .robot import Robot
from .scene import Scene
from .shapes import Box, Capsule, Cylinder, Mesh, Sphere
from .singularity import SingularityReport
from .urdf import from_urdf, to_urdf

__version__ = "0.1.0"

__all__ = [
    "ArmtrackError",
    "Box",
    "Capsule",
    "Cylinder",
    "Mesh",
    "Scene",
    "Sphere",
    "DHLink",
    "Robot",
    "SingularityReport",
    "from_dh",
    "from_file",
    "to_file",
    "from_urdf",
    "models",
    "perturb",
    "to_urdf",
]
