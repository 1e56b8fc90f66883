"""Find example-robot-data's robot files (a cmeel package in the venv) or fail."""

from __future__ import annotations

import os
from importlib.metadata import PackageNotFoundError, distribution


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
