"""Writers put exactly one file at the given path and nothing anywhere else."""

from __future__ import annotations

import os

import numpy as np
import pytest

from robots import ArmtrackError, models
from robots.description import to_file


def _ptp():
    from planner import ptp

    robot = models.ur5()
    return ptp(robot, robot.default_q, robot.default_q + 0.2)


WRITERS = {
    "trajectory": lambda p: _ptp().save(p),
    "urdf": lambda p: models.ur5().to_urdf(p),
    "description": lambda p: to_file(models.ur5(), p),
    "viewer": lambda p: (
        __import__("robots.viz", fromlist=["Viewer"])
        .Viewer(models.planar_2r())
        .save_html(p)
    ),
    "trajectory_plot": lambda p: __import__("controllers").plot_trajectory(_ptp(), p),
}


@pytest.mark.parametrize("kind", list(WRITERS))
def test_writer_touches_only_the_given_path(kind, tmp_path):
    target = tmp_path / "sub" / "output_without_suffix"
    target.parent.mkdir()
    (tmp_path / "keep.txt").write_text("untouched")
    WRITERS[kind](str(target))
    assert sorted(os.listdir(target.parent)) == ["output_without_suffix"]
    assert sorted(os.listdir(tmp_path)) == ["keep.txt", "sub"]
    assert (tmp_path / "keep.txt").read_text() == "untouched"
    assert target.stat().st_size > 0


@pytest.mark.parametrize("kind", list(WRITERS))
def test_writer_rejects_a_missing_directory_and_a_directory(kind, tmp_path):
    with pytest.raises(ArmtrackError, match="path"):
        WRITERS[kind](str(tmp_path / "missing" / "f"))
    with pytest.raises(ArmtrackError, match="path"):
        WRITERS[kind](str(tmp_path))
    assert os.listdir(tmp_path) == []


def test_saved_trajectory_loads_back_exactly(tmp_path):
    from planner import Trajectory

    traj = _ptp()
    path = tmp_path / "t"
    traj.save(path)
    back = Trajectory.load(path)
    t = np.linspace(0, traj.duration, 101)
    for a, b in zip(traj.sample(t), back.sample(t), strict=True):
        np.testing.assert_array_equal(a, b)
