"""Find example-robot-data's robot files (a cmeel package in the venv) or fail.

Also loads the arms that several test folders share from those files.
"""

from __future__ import annotations

import os
import warnings
from importlib.metadata import PackageNotFoundError, distribution

from robots import Robot, from_urdf


def share_dir() -> str:
    """Return the ``.../cmeel.prefix/share`` folder (the package:// root).

    Raises:
        AssertionError: example-robot-data is not installed (it is in the dev
            extra: ``pip install -e .[dev]``); the tests never skip for it.
    """
    try:
        share = str(
            distribution("example-robot-data").locate_file("cmeel.prefix/share")
        )
    except PackageNotFoundError as err:
        raise AssertionError(
            "example-robot-data is not installed; install the dev extra"
        ) from err
    robots = os.path.join(share, "example-robot-data", "robots")
    assert os.path.isdir(robots), f"example-robot-data has no robots folder: {robots}"
    return share


def robot_file(relative: str) -> str:
    """Return the path of ``relative`` under example-robot-data/robots, or fail."""
    path = os.path.join(share_dir(), "example-robot-data", "robots", relative)
    assert os.path.isfile(path), f"example-robot-data file missing: {path}"
    return path


#: the seven joints of Baxter's left arm, base to flange
BAXTER_LEFT = [f"left_{j}" for j in ("s0", "s1", "e0", "e1", "w0", "w1", "w2")]


def baxter_left_arm() -> Robot:
    """Return Baxter's left arm (7 revolute joints) with its meshes' package root.

    The file gives no acceleration/jerk limits; the derived-limits warning is
    silenced.
    """
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the derived-limits warning
        return from_urdf(
            robot_file("baxter_description/urdf/baxter.urdf"),
            package_dirs=[share_dir()],
            joints=BAXTER_LEFT,
        )
