"""controllers.plots: PNG files that exist, open, and are not blank."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest
from PIL import Image

import robots
from controllers import plots
from robots import ArmtrackError
from tests.support.processes import assert_prints_ok
from tests.support.references import SmoothMove

#: a blank (single-colour) PNG has std 0; a plot with axes, text and lines is far above
MIN_PIXEL_STD = 20.0


def assert_png_not_blank(path: str, expected: Path) -> np.ndarray:
    assert path == str(expected)
    assert expected.is_file() and expected.stat().st_size > 1000
    with Image.open(expected) as img:
        assert img.format == "PNG"
        pixels = np.asarray(img.convert("L"), dtype=float)
    assert pixels.shape[0] > 200 and pixels.shape[1] > 400
    assert pixels.std() > MIN_PIXEL_STD, f"blank-looking plot (std {pixels.std():.1f})"
    return pixels


def tracking_result(m: int = 200, n: int = 2) -> SimpleNamespace:
    t = np.linspace(0.0, 2.0, m)
    q_ref = np.column_stack([np.sin((j + 1) * t) for j in range(n)])
    q = q_ref - 0.01 * np.cos(3 * t)[:, None]
    tau = 5.0 * np.column_stack([np.cos((j + 1) * t) for j in range(n)])
    return SimpleNamespace(t=t, q=q, q_ref=q_ref, error=q_ref - q, tau=tau)


def test_plot_trajectory_writes_a_png_with_robot_limits(tmp_path: Path) -> None:
    robot = robots.models.ur5()
    traj = SmoothMove(robot.random_q(0), robot.random_q(1), 1.5)
    out = tmp_path / "traj.png"
    assert_png_not_blank(plots.plot_trajectory(traj, out, robot=robot), out)


def test_plot_trajectory_accepts_planner_limits_and_dicts(tmp_path: Path) -> None:
    from planner import Limits

    traj = SmoothMove([0.0, 0.0], [1.0, -0.5], 1.0)
    a = tmp_path / "limits.png"
    b = tmp_path / "dict.png"
    limits = Limits(velocity=[2.0, 2.0], acceleration=[8.0, 8.0])
    assert_png_not_blank(plots.plot_trajectory(traj, a, limits), a)
    as_dict = {"position": [[-1, 1], [-1, 1]], "velocity": 2.0, "acceleration": None}
    pb = assert_png_not_blank(plots.plot_trajectory(traj, b, as_dict), b)
    with Image.open(a) as img:
        pa = np.asarray(img.convert("L"), dtype=float)
    # different limits draw different pictures
    assert pa.shape != pb.shape or np.abs(pa - pb).mean() > 0.1


def test_plot_sigma_writes_a_png_with_the_threshold(tmp_path: Path) -> None:
    s = np.linspace(0.0, 1.0, 100)
    sigma = np.abs(np.sin(3.0 * s)) * 0.2
    out = tmp_path / "sigma.png"
    assert_png_not_blank(plots.plot_sigma(s, sigma, out, threshold=0.05), out)
    with_thr = np.asarray(Image.open(out).convert("RGB"), dtype=int)
    red = (with_thr[..., 0] > 180) & (with_thr[..., 1] < 80) & (with_thr[..., 2] < 80)
    assert red.sum() > 50  # the red threshold line and near-singular markers


def test_plot_tracking_writes_a_png(tmp_path: Path) -> None:
    out = tmp_path / "tracking.png"
    assert_png_not_blank(plots.plot_tracking(tracking_result(), out), out)


def test_plot_tracking_computes_the_error_when_absent(tmp_path: Path) -> None:
    res = tracking_result()
    as_dict = {"t": res.t, "q": res.q, "q_ref": res.q_ref, "tau": res.tau}
    out = tmp_path / "no_error.png"
    assert_png_not_blank(plots.plot_tracking(as_dict, out), out)


def test_controllers_plot_uses_plot_tracking(tmp_path: Path) -> None:
    import controllers

    out = tmp_path / "via_controllers.png"
    assert_png_not_blank(controllers.plot(tracking_result(), out), out)


def test_matplotlib_is_loaded_lazily_and_pyplot_never() -> None:
    code = (
        "import sys, controllers, controllers.plots as p, numpy as np\n"
        "assert 'matplotlib' not in sys.modules, 'matplotlib imported too early'\n"
        "t = np.linspace(0, 1, 10)\n"
        "import tempfile, os\n"
        "d = tempfile.mkdtemp()\n"
        "p.plot_sigma(t, t, os.path.join(d, 's.png'), threshold=0.2)\n"
        "assert 'matplotlib' in sys.modules\n"
        "assert 'matplotlib.pyplot' not in sys.modules\n"
        "print('ok')\n"
    )
    assert_prints_ok(code)


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (
            lambda d: plots.plot_sigma([0, 1], [1, 2], d / "missing" / "x.png"),
            "does not exist",
        ),
        (lambda d: plots.plot_sigma([0, 1, 2], [1, 2], d / "x.png"), "same length"),
        (lambda d: plots.plot_sigma([0, 1], [1, np.nan], d / "x.png"), "sigma"),
        (
            lambda d: plots.plot_sigma([0, 1], [1, 2], d / "x.png", threshold=-1),
            "threshold",
        ),
        (lambda d: plots.plot_trajectory(object(), d / "x.png"), "traj must have"),
        (
            lambda d: plots.plot_trajectory(
                SmoothMove([0, 0], [1, 1], 1.0), d / "x.png", {"position": [1, 2]}
            ),
            r"limits.position must be .*\(2, 2\)",
        ),
        (
            lambda d: plots.plot_trajectory(
                SmoothMove([0, 0], [1, 1], 1.0), d / "x.png", robot=robots.models.ur5()
            ),
            "robot has 6 joints",
        ),
        (
            lambda d: plots.plot_tracking(SimpleNamespace(t=[0, 1]), d / "x.png"),
            "q is missing",
        ),
        (
            lambda d: plots.plot_tracking(
                SimpleNamespace(
                    t=np.arange(3.0),
                    q=np.zeros((3, 2)),
                    q_ref=np.zeros((3, 2)),
                    tau=np.zeros((3, 3)),
                ),
                d / "x.png",
            ),
            r"result.tau must be an array of shape \(3, 2\)",
        ),
        (lambda d: plots.plot_tracking(tracking_result(), d), "directory"),
    ],
)
def test_bad_input_raises_armtrack_errors(
    call: Any, match: str, tmp_path: Path
) -> None:
    with pytest.raises(ArmtrackError, match=match):
        call(tmp_path)
