"""``armtrack demo``: the pick-and-place around a wall, with the scene in the HTML.

Checks: the stage table says the transfer was planned with the box held (the
straight move hitting the wall is tested in tests/planner/test_tasks_scene.py),
the printed clearance is positive and σ_min above the threshold, the scene boxes
sit where their closed-form placement says, and the output files exist.
"""

from __future__ import annotations

import re

import numpy as np

from armtrack.demo import PICK_XY, PLACE_XY, demo_scene, run_demo
from robots import models


def test_demo_runs_around_the_wall_and_reports_clearance(tmp_path, capsys):
    assert run_demo(tmp_path, quiet=True) == 0
    out = capsys.readouterr().out
    assert (tmp_path / "pick_and_place.html").stat().st_size > 10_000
    assert (tmp_path / "tracking.png").stat().st_size > 1_000
    rows = {line.split()[0]: line for line in out.splitlines() if line.strip()}
    assert "planned (OMPL) +box" in rows["transfer"]
    assert "+box" in rows["lift"] and "+box" in rows["lower"]
    assert "+box" not in rows["descend"] and "+box" not in rows["retreat"]
    m = re.search(r"smallest clearance to the obstacles: ([\d.]+) mm", out)
    assert m and float(m[1]) > 0.0
    m = re.search(r"smallest sigma_min along the motion: ([\d.]+)", out)
    assert m and float(m[1]) >= 0.01


def test_demo_scene_bins_sit_on_the_table_around_pick_and_place():
    scene = demo_scene(models.ur5())
    by_name = {o.name: o for o in scene.obstacles}
    for name, (cx, cy) in (("bin_a", PICK_XY), ("bin_b", PLACE_XY)):
        floor = by_name[f"{name}_floor"]
        assert np.allclose(floor.pose[:3, 3], [cx, cy, 0.005])
        walls = [by_name[f"{name}_wall{k}"] for k in range(1, 5)]
        centre = np.mean([w.pose[:3, 3] for w in walls], axis=0)
        assert np.allclose(centre, [cx, cy, 0.04])
    # the wall stands between the bins, on the table (bottom at z = 0)
    wall = by_name["wall"]
    assert min(PLACE_XY[1], PICK_XY[1]) < wall.pose[1, 3] < max(PICK_XY[1], PLACE_XY[1])
    assert wall.pose[2, 3] - wall.shape.size[2] / 2 == 0.0
