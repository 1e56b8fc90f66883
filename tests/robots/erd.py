"""Find example-robot-data's robot files (a cmeel package in the venv) or fail."""

from __future__ import annotations

import glob
import os
import site
import sys

ROBOTS_SUBDIR = os.path.join("cmeel.prefix", "share", "example-robot-data", "robots")


def share_dir() -> str:
    """Return the ``.../cmeel.prefix/share`` folder (the package:// root).

    Raises:
        AssertionError: example-robot-data is not installed (it is in the dev
            extra: ``pip install -e .[dev]``); the tests never skip for it.
    """
    roots = [*site.getsitepackages(), *sys.path]
    for root in roots:
        hits = glob.glob(os.path.join(root, ROBOTS_SUBDIR))
        if hits:
            return os.path.dirname(os.path.dirname(hits[0]))
    raise AssertionError(
        "example-robot-data is not installed (looked for "
        f"{ROBOTS_SUBDIR} under {roots}); install the dev extra"
    )


def robot_file(relative: str) -> str:
    """Return the path of ``relative`` under example-robot-data/robots, or fail."""
    path = os.path.join(share_dir(), "example-robot-data", "robots", relative)
    assert os.path.isfile(path), f"example-robot-data file missing: {path}"
    return path
