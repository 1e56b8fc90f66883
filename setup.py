"""Build hook for the two compiled modules; everything else is in pyproject.toml.

``planner/ik/_cstep.c`` is the damped least-squares step of the IK kernel and its
target check; ``robots/_native.c`` the input checks of ``Robot``'s dynamics calls.
Both are plain C on the Python C API (no other headers) and optional: without a
C compiler the install still succeeds and the Python forms of the same code run
(slower, same results).
"""

from setuptools import Extension, setup

setup(
    ext_modules=[
        Extension("planner.ik._cstep", ["planner/ik/_cstep.c"], optional=True),
        Extension("robots._native", ["robots/_native.c"], optional=True),
    ]
)
