"""The two C modules are built (setup.py; `make install` compiles them).

Without them armtrack still works (their Python forms run, slower), and the
tests comparing compiled and Python forms skip; this test then fails and says
why, so a build without them never passes for green.
"""

from __future__ import annotations

import importlib.util

import pytest


@pytest.mark.parametrize("name", ["planner.ik._cstep", "robots._native"])
def test_compiled_module_is_built(name):
    assert importlib.util.find_spec(name) is not None, (
        f"{name} is not built: run `make install` (needs a C compiler and "
        "Python's headers, e.g. apt-get install gcc python3-dev)"
    )
