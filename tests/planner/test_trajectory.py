"""Trajectory: exact piecewise-polynomial sampling, clamping, I/O, concatenation."""

from __future__ import annotations

import math
import pickle
import zipfile

import numpy as np
import pytest

from planner import Trajectory, ptp
from planner.trajectory import SigmaProfile, TrajectoryFileError
from robots import ArmtrackError, models

EXACT = 1e-12


def _cubic_traj() -> tuple[Trajectory, np.ndarray]:
    # q(t) = 1 + 2 t - t^2 + 0.5 t^3 (joint 0), -t^2 (joint 1) on [0, 2] in 2 pieces
    # written in local time of each piece
    c = np.array([1.0, 2.0, -1.0, 0.5])

    def local(t0: float) -> np.ndarray:
        # Taylor coefficients of the cubic at t0
        p = np.polynomial.Polynomial(c)
        d = [p.deriv(k)(t0) / math.factorial(k) if k else p(t0) for k in range(4)]
        return np.array(d)

    coeffs = np.zeros((2, 4, 2))
    for k, t0 in enumerate((0.0, 0.7)):
        coeffs[k, :, 0] = local(t0)
        coeffs[k, :, 1] = [-(t0**2), -2 * t0, -1.0, 0.0]
    return Trajectory([0.0, 0.7, 2.0], coeffs), c


def test_sample_matches_closed_form_polynomial() -> None:
    traj, c = _cubic_traj()
    t = np.linspace(0.0, 2.0, 2001)
    q, qd, qdd = traj.sample(t)
    p = np.polynomial.Polynomial(c)
    np.testing.assert_allclose(q[:, 0], p(t), atol=1e-12)
    np.testing.assert_allclose(qd[:, 0], p.deriv()(t), atol=1e-12)
    np.testing.assert_allclose(qdd[:, 0], p.deriv(2)(t), atol=1e-12)
    np.testing.assert_allclose(q[:, 1], -(t**2), atol=1e-12)
    np.testing.assert_allclose(qdd[:, 1], -2.0, atol=1e-12)


def test_sample_shapes_scalar_and_array() -> None:
    traj, _ = _cubic_traj()
    q, qd, qdd = traj.sample(0.3)
    assert q.shape == qd.shape == qdd.shape == (2,)
    q, qd, qdd = traj.sample(np.array([0.1, 0.2, 0.3]))
    assert q.shape == qd.shape == qdd.shape == (3, 2)
    q0, _, _ = traj.sample(np.float64(0.3))
    assert q0.shape == (2,)


def test_sampling_clamps_to_boundary_states_exactly() -> None:
    robot = models.ur5()
    q0 = np.array([0.1, -1.0, 1.2, 0.3, -0.4, 0.5])
    q1 = np.array([-0.5, -0.6, 0.9, 0.8, 0.2, -0.3])
    traj = ptp(robot, q0, q1)
    for t in (-1.0, 0.0):
        q, qd, qdd = traj.sample(t)
        assert np.array_equal(q, q0)
        assert not qd.any() and not qdd.any()
    for t in (traj.duration, traj.duration + 5.0):
        q, qd, qdd = traj.sample(t)
        assert np.array_equal(q, q1)
        assert not qd.any() and not qdd.any()
    q, qd, _ = traj.sample(np.array([-3.0, traj.duration, 99.0]))
    assert np.array_equal(q[0], q0) and np.array_equal(q[2], q1)
    assert np.array_equal(q[1], q1) and not qd.any()


def test_save_load_round_trip(tmp_path) -> None:
    traj, _ = _cubic_traj()
    traj = traj.with_labels(
        segments=[("a", 0.0, 0.7), ("b", 0.7, 2.0)],
        events=[("grasp", 0.7)],
        metadata={"deviation": 1e-4, "note": "x"},
    )
    traj.sigma = SigmaProfile(
        np.array([0.0, 1.0]), np.array([0.0, 1.0]), np.array([0.2, 0.1])
    )
    path = tmp_path / "traj.npz"
    traj.save(path)
    back = Trajectory.load(path)
    t = np.linspace(-0.5, 2.5, 777)
    for a, b in zip(traj.sample(t), back.sample(t), strict=True):
        np.testing.assert_array_equal(a, b)
    assert [(s.label, s.start, s.end) for s in back.segments] == [
        ("a", 0.0, 0.7),
        ("b", 0.7, 2.0),
    ]
    assert [(e.name, e.time) for e in back.events] == [("grasp", 0.7)]
    assert back.metadata == {"deviation": 1e-4, "note": "x"}
    np.testing.assert_array_equal(back.sigma.sigma_min, [0.2, 0.1])
    assert back.duration == traj.duration


def test_load_rejects_pickled_corrupted_and_missing_files(tmp_path) -> None:
    pickled = tmp_path / "pickled.npz"
    with open(pickled, "wb") as fh:
        np.savez(
            fh,
            breaks=np.array([0.0, 1.0]),
            coeffs=np.zeros((1, 1, 1)),
            start=np.zeros((3, 1)),
            end=np.zeros((3, 1)),
            meta=np.array([{"format": "armtrack.trajectory/1"}], dtype=object),
        )
    with pytest.raises(TrajectoryFileError, match="path must name"):
        Trajectory.load(pickled)
    raw = tmp_path / "raw.npz"
    raw.write_bytes(pickle.dumps({"breaks": [0, 1]}))
    with pytest.raises(TrajectoryFileError, match="path must name"):
        Trajectory.load(raw)
    good = tmp_path / "good.npz"
    _cubic_traj()[0].save(good)
    data = bytearray(good.read_bytes())
    data[len(data) // 2 : len(data) // 2 + 64] = b"\x00" * 64
    bad = tmp_path / "bad.npz"
    bad.write_bytes(bytes(data))
    with pytest.raises(ArmtrackError, match="path must name"):
        Trajectory.load(bad)
    with pytest.raises(TrajectoryFileError, match="path must name"):
        Trajectory.load(tmp_path / "missing.npz")
    other = tmp_path / "other.npz"
    with zipfile.ZipFile(other, "w") as zf:
        zf.writestr("hello.txt", "not numpy")
    with pytest.raises(TrajectoryFileError, match="path must name"):
        Trajectory.load(other)


def test_concatenation_is_continuous_and_shifts_labels() -> None:
    robot = models.ur5()
    a = np.zeros(6)
    b = np.array([0.5, -0.5, 0.5, 0.2, 0.1, 0.0])
    c = np.array([-0.2, 0.3, 0.1, 0.0, 0.4, 1.0])
    t1, t2 = ptp(robot, a, b), ptp(robot, b, c)
    both = t1 + t2
    assert both.duration == pytest.approx(t1.duration + t2.duration, abs=1e-12)
    assert [s.label for s in both.segments] == ["ptp", "ptp"]
    assert both.segments[1].start == pytest.approx(t1.duration)
    t = np.linspace(0.0, t2.duration, 300)
    for x, y in zip(both.sample(t + t1.duration), t2.sample(t), strict=True):
        np.testing.assert_allclose(x, y, atol=1e-9)
    q, qd, _ = both.sample(t1.duration)
    np.testing.assert_allclose(q, b, atol=1e-9)
    np.testing.assert_allclose(qd, 0.0, atol=1e-9)
    three = Trajectory.concatenate([t1, t2, ptp(robot, c, a)])
    assert three.duration > both.duration
    np.testing.assert_array_equal(three.sample(three.duration)[0], a)


def test_concatenation_rejects_a_jump() -> None:
    robot = models.ur5()
    t1 = ptp(robot, np.zeros(6), np.full(6, 0.3))
    t2 = ptp(robot, np.full(6, 0.31), np.zeros(6))
    with pytest.raises(ArmtrackError, match="trajectories must be continuous"):
        _ = t1 + t2
    with pytest.raises(ArmtrackError, match="trajectories must be"):
        Trajectory.concatenate([])


@pytest.mark.parametrize(
    ("breaks", "coeffs", "match"),
    [
        ([0.0, 1.0, 1.0], np.zeros((2, 2, 1)), "breaks must start at 0"),
        ([0.5, 1.0], np.zeros((1, 2, 1)), "breaks must start at 0"),
        ([0.0, 1.0], np.zeros((2, 2, 1)), "coeffs must be an array of shape"),
        ([0.0], np.zeros((0, 2, 1)), "breaks must be an array of shape"),
        ([0.0, 1.0], np.full((1, 2, 1), np.nan), "finite"),
    ],
)
def test_bad_construction(breaks, coeffs, match) -> None:
    with pytest.raises(ArmtrackError, match=match):
        Trajectory(breaks, coeffs)


def test_bad_sample_times() -> None:
    traj, _ = _cubic_traj()
    with pytest.raises(ArmtrackError, match="t must be finite"):
        traj.sample(float("nan"))
    with pytest.raises(ArmtrackError, match=r"t must be a finite scalar or an array"):
        traj.sample(np.zeros((2, 2)))
    with pytest.raises(ArmtrackError, match="t must be a number"):
        traj.sample("soon")
    with pytest.raises(ArmtrackError, match="label must be one of"):
        traj.segment("nope")


# ----------------------------------------------------------- issue 15 items
def test_every_trajectory_pickles_and_samples_identically() -> None:
    # ptp builds its pieces lazily (a closure over ruckig's result); the pickle
    # carries the built pieces, so the copy samples bit-for-bit the same
    robot = models.ur5()
    traj = ptp(robot, np.zeros(6), np.full(6, 0.4))
    copy = pickle.loads(pickle.dumps(traj))
    t = np.linspace(0.0, traj.duration, 257)
    for a, b in zip(traj.sample(t), copy.sample(t), strict=True):
        np.testing.assert_array_equal(a, b)
    assert copy.duration == traj.duration and copy.segments == traj.segments


def test_decompression_bomb_is_refused_before_inflating(tmp_path, monkeypatch):
    import planner.trajectory_file as mod

    # a real deflate bomb (64 MiB of zeros in ~64 KiB) against a 1 MiB bound
    monkeypatch.setattr(mod, "MAX_FILE_BYTES", 1 << 20)
    p = tmp_path / "bomb.npz"
    with zipfile.ZipFile(p, "w", compression=zipfile.ZIP_DEFLATED) as z:
        z.writestr("breaks.npy", bytes(64 << 20))
    assert p.stat().st_size < 1 << 20
    calls = []
    monkeypatch.setattr(np, "load", lambda *a, **k: calls.append(a))
    with pytest.raises(TrajectoryFileError, match="declares 67108864 bytes"):
        Trajectory.load(p)
    assert calls == []  # nothing was read


def test_a_file_at_the_bound_still_loads(tmp_path, monkeypatch):
    import planner.trajectory_file as mod

    traj, _ = _cubic_traj()
    p = tmp_path / "t.npz"
    traj.save(p)
    with zipfile.ZipFile(p) as z:
        total = sum(i.file_size for i in z.infolist())
    monkeypatch.setattr(mod, "MAX_FILE_BYTES", total)
    back = Trajectory.load(p)
    np.testing.assert_array_equal(back.coeffs, traj.coeffs)
    monkeypatch.setattr(mod, "MAX_FILE_BYTES", total - 1)
    with pytest.raises(TrajectoryFileError, match=f"declares {total} bytes"):
        Trajectory.load(p)


def test_metadata_nested_to_the_bound_round_trips(tmp_path):
    from planner.trajectory import MAX_METADATA_DEPTH

    deep: list = []
    for _ in range(MAX_METADATA_DEPTH - 2):  # dict + list levels within the bound
        deep = [deep]
    traj, _ = _cubic_traj()
    traj = traj.with_labels(metadata={"a": deep})
    traj.save(tmp_path / "m.npz")
    assert Trajectory.load(tmp_path / "m.npz").metadata == {"a": deep}
    with pytest.raises(ArmtrackError, match="nested at most"):
        traj.with_labels(metadata={"a": [deep, [[[deep]]]]})


def test_large_but_representable_coefficients_are_kept() -> None:
    # the magnitude bound is Σ|c_d| h^d per derivative: 1e49 over [0, 1] passes
    c = np.zeros((1, 2, 1))
    c[0, 0, 0] = 1e49
    q, qd, _ = Trajectory([0.0, 1.0], c).sample(0.5)
    assert q[0] == 1e49 and qd[0] == 0.0


def test_bytes_path_writes_the_decoded_name(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    traj, _ = _cubic_traj()
    traj.save(b"out.npz")
    assert sorted(x.name for x in tmp_path.iterdir()) == ["out.npz"]
    np.testing.assert_array_equal(Trajectory.load("out.npz").coeffs, traj.coeffs)


def test_concatenate_with_zero_atol_accepts_exact_continuity() -> None:
    robot = models.planar_2r()
    a = ptp(robot, [0.0, 0.0], [0.4, -0.3])
    b = ptp(robot, [0.4, -0.3], [0.1, 0.2])
    joined = Trajectory.concatenate([a, b], atol=0.0)
    np.testing.assert_allclose(joined.duration, a.duration + b.duration, rtol=1e-15)
