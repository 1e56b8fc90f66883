"""Build hook for the one compiled piece; everything else is in pyproject.toml.

``planner/ik/_cstep.c`` is the damped least-squares step of the IK kernel (plain
C and the Python C API, no other headers). It is optional: without a C compiler
the install still succeeds and ``planner.ik`` runs its Python form of the same
step (slower, same results).
"""

from setuptools import Extension, setup

setup(
    ext_modules=[Extension("planner.ik._cstep", ["planner/ik/_cstep.c"], optional=True)]
)
