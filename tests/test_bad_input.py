"""Bad input over the whole public API (issue 8, API.md "Bad input").

One table of ``(id, call, expected, match)``: ``call(tmp)`` gets a fresh temporary
directory (for the file cases) and must raise ``expected`` — a
``robots.ArmtrackError`` subclass, hence a ``ValueError`` — with a message matching
``match``, which names the offending argument. CLI cases use the marker
:data:`EXIT2`: ``armtrack.cli.main([...])`` must *return* 2 and print one
``armtrack: error: ...`` line matching ``match`` on stderr. Every case must fail
fast (``FAIL_FAST_S``).

A second, smaller table holds expected outcomes that are data, not exceptions
(an unreachable IK target gives ``success=False`` and a message about reach).
"""

from __future__ import annotations

import contextlib
import io
import math
import time
import zipfile
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

import controllers
from armtrack import cli
from controllers import PD, ComputedTorque, PDGravity, simulate
from planner import (
    Limits,
    Trajectory,
    circ,
    ik,
    ik_step,
    lin,
    pick_and_place,
    ptp,
    through,
)
from planner.errors import InfeasibleTrajectory, PlanningError
from planner.trajectory import TrajectoryFileError
from robots import ArmtrackError, DHLink, from_dh, from_file, from_urdf, models, perturb
from robots.description import to_file
from robots.errors import (
    InvalidArgument,
    InvalidDescription,
    InvalidDHTable,
    InvalidURDF,
)

FAIL_FAST_S = 5.0  # every bad input must be rejected well within this [s]
EXIT2 = "exit-2"  # marker: a CLI case, main() must return 2

# ------------------------------------------------------------------ fixtures
UR5 = models.ur5()
R2 = models.planar_2r()
PANDA = models.panda()
ELBOW = models.elbow_6dof()
Q_UR5 = np.array([0.1, -1.2, 1.3, -1.6, -1.5, 0.2])
Q_R2 = np.array([0.3, 0.6])
T_UR5 = UR5.fk(Q_UR5)
TRAJ_R2 = ptp(R2, [0.0, 0.0], [0.4, -0.3])
NAN = float("nan")
INF = float("inf")


def _with(T: np.ndarray, fn) -> np.ndarray:
    M = np.array(T, dtype=float)
    fn(M)
    return M


def _scaled(M):
    M[:3, :3] *= 1.5


def _sheared(M):
    M[0, 1] += 0.3


def _last_row(M):
    M[3] = [0.0, 0.0, 1.0, 1.0]


def _mirrored(M):
    M[:3, 0] *= -1.0


def _nan(M):
    M[1, 3] = NAN


T_SCALED = _with(T_UR5, _scaled)
T_SHEARED = _with(T_UR5, _sheared)
T_LAST_ROW = _with(T_UR5, _last_row)
T_MIRROR = _with(T_UR5, _mirrored)
T_NAN = _with(T_UR5, _nan)
T_3X3 = T_UR5[:3, :3].copy()
T_INF = _with(T_UR5, lambda M: M.__setitem__((0, 3), INF))

LINK = {"a": 0.5, "alpha": 0.0, "d": 0.0, "theta": 0.0, "mass": 1.0}


def _link(**kw):
    return DHLink(**{**LINK, **kw})


GOOD_LINKS = [_link(), _link()]

URDF_OK = """<?xml version="1.0"?>
<robot name="two">
  <link name="base"/>
  <link name="l1"><inertial><mass value="1"/><origin xyz="0.25 0 0"/>
    <inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="l2"><inertial><mass value="1"/><origin xyz="0.25 0 0"/>
    <inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="10" velocity="2"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/>
    <origin xyz="0.5 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="10" velocity="2"/></joint>
</robot>
"""

URDF_FLOATING = URDF_OK.replace(
    'name="j1" type="revolute"', 'name="j1" type="floating"'
)
URDF_FIXED_ONLY = """<robot name="stiff"><link name="a"/><link name="b"/>
<joint name="j" type="fixed"><parent link="a"/><child link="b"/></joint></robot>"""
URDF_BRANCH = URDF_OK.replace(
    '<joint name="j2" type="revolute"><parent link="l1"/>',
    '<joint name="j2" type="revolute"><parent link="base"/>',
)
URDF_MISSING_LINK = URDF_OK.replace('<child link="l2"/>', '<child link="ghost"/>')

YAML_OK = """name: two
links:
  - {a: 0.5, alpha: 0, d: 0, theta: 0, mass: 1}
  - {a: 0.5, alpha: 0, d: 0, theta: 0, mass: 1}
"""


def _write(tmp: Path, name: str, text: str | bytes) -> Path:
    p = tmp / name
    if isinstance(text, bytes):
        p.write_bytes(text)
    else:
        p.write_text(text, encoding="utf-8")
    return p


def _yaml(tmp: Path, text: str) -> Path:
    return _write(tmp, "robot.yaml", text)


def _saved_traj(tmp: Path) -> Path:
    p = tmp / "traj.npz"
    TRAJ_R2.save(p)
    return p


def _truncated(tmp: Path) -> Path:
    data = _saved_traj(tmp).read_bytes()
    return _write(tmp, "trunc.npz", data[: len(data) // 2])


def _pickled(tmp: Path) -> Path:
    p = tmp / "pickled.npz"
    obj = np.empty(2, dtype=object)
    obj[0] = {"evil": "payload"}
    obj[1] = [1, 2, 3]
    good = np.load(_saved_traj(tmp))
    arrays = {k: good[k] for k in good.files}
    arrays["breaks"] = obj  # the one array load() reads first
    with open(p, "wb") as fh:
        np.savez(fh, allow_pickle=True, **arrays)
    return p


def _rewritten(tmp: Path, **replace_arrays) -> Path:
    good = np.load(_saved_traj(tmp))
    arrays = {k: good[k] for k in good.files}
    for k, v in replace_arrays.items():
        if v is None:
            arrays.pop(k)
        else:
            arrays[k] = v
    p = tmp / "edited.npz"
    with open(p, "wb") as fh:
        np.savez(fh, **arrays)
    return p


def _run_cli(argv: list[str]) -> tuple[int, str]:
    err = io.StringIO()
    out = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(out):
        rc = cli.main(argv)
    return rc, err.getvalue()


class _NoSample:
    duration = 1.0


class _BadShapeRef:
    duration = 0.5

    def sample(self, t):
        t = np.atleast_1d(t)
        return (np.zeros((t.size, 5)),) * 3


def _viewer():
    from robots.viz import Viewer

    return Viewer(R2)


def _sim(**kw):
    ctrl = kw.pop("ctrl", PD(50.0, 10.0))
    plant = kw.pop("plant", R2)
    ref = kw.pop("ref", TRAJ_R2)
    return simulate(plant, ctrl, ref, **kw)


# ------------------------------------------------------------------ the table
CASES: list[tuple[str, object, type | str, str]] = []


def case(id_: str, call, expected, match: str) -> None:
    CASES.append((id_, call, expected, match))


# ---- DH rows ------------------------------------------------------------
case("dh-joint-unknown", lambda t: _link(joint="spherical"), InvalidDHTable, "joint")
case("dh-joint-none", lambda t: _link(joint=None), InvalidDHTable, "joint")
case("dh-mass-nan", lambda t: _link(mass=NAN), InvalidDHTable, "mass")
case("dh-mass-negative", lambda t: _link(mass=-1.0), InvalidDHTable, "mass")
case("dh-mass-string", lambda t: _link(mass="heavy"), InvalidDHTable, "mass")
case(
    "dh-inertia-nonsymmetric",
    lambda t: _link(inertia=[[1, 0.5, 0], [0, 1, 0], [0, 0, 1]]),
    InvalidDHTable,
    "inertia.*symmetric",
)
case(
    "dh-inertia-indefinite",
    lambda t: _link(inertia=np.diag([1.0, -0.5, 1.0])),
    InvalidDHTable,
    "inertia.*positive semi-definite",
)
case("dh-inertia-2x2", lambda t: _link(inertia=np.eye(2)), InvalidDHTable, "inertia")
case(
    "dh-inertia-nan",
    lambda t: _link(inertia=np.full((3, 3), NAN)),
    InvalidDHTable,
    "inertia",
)
case("dh-inertia-string", lambda t: _link(inertia="big"), InvalidDHTable, "inertia")
case(
    "dh-qlim-min-gt-max",
    lambda t: _link(qlim=(1.0, -1.0)),
    InvalidDHTable,
    "qlim.*min <= max",
)
case("dh-qlim-nan", lambda t: _link(qlim=(NAN, 1.0)), InvalidDHTable, "qlim")
case("dh-qlim-three", lambda t: _link(qlim=(0, 1, 2)), InvalidDHTable, "qlim")
case("dh-vlim-zero", lambda t: _link(vlim=0.0), InvalidDHTable, "vlim")
case("dh-vlim-negative", lambda t: _link(vlim=-2.0), InvalidDHTable, "vlim")
case("dh-alim-nan", lambda t: _link(alim=NAN), InvalidDHTable, "alim")
case("dh-jlim-negative", lambda t: _link(jlim=-5.0), InvalidDHTable, "jlim")
case("dh-tau-lim-zero", lambda t: _link(tau_lim=0.0), InvalidDHTable, "tau_lim")
case("dh-a-string", lambda t: _link(a="long"), InvalidDHTable, r"DHLink\.a ")
case("dh-alpha-inf", lambda t: _link(alpha=INF), InvalidDHTable, "alpha")
case("dh-d-none", lambda t: _link(d=None), InvalidDHTable, r"DHLink\.d ")
case("dh-offset-nan", lambda t: _link(offset=NAN), InvalidDHTable, "offset")
case("dh-com-length", lambda t: _link(com=(0.0, 0.0)), InvalidDHTable, "com")
case("dh-com-nan", lambda t: _link(com=(0.0, NAN, 0.0)), InvalidDHTable, "com")
case(
    "dh-motor-inertia-neg",
    lambda t: _link(motor_inertia=-1e-3),
    InvalidDHTable,
    "motor_inertia",
)
case(
    "dh-gear-ratio-zero", lambda t: _link(gear_ratio=0.0), InvalidDHTable, "gear_ratio"
)

# ---- from_dh ------------------------------------------------------------
case("from_dh-empty", lambda t: from_dh([]), InvalidDHTable, "links")
case("from_dh-string", lambda t: from_dh("revolute"), InvalidDHTable, "links")
case("from_dh-not-links", lambda t: from_dh([1.0, 2.0]), InvalidDHTable, r"links\[0\]")
case("from_dh-none", lambda t: from_dh(None), InvalidDHTable, "links")
case(
    "from_dh-convention",
    lambda t: from_dh(GOOD_LINKS, convention="craig"),
    InvalidArgument,
    "convention",
)
case(
    "from_dh-gravity-length",
    lambda t: from_dh(GOOD_LINKS, gravity=(0, -9.81)),
    InvalidArgument,
    "gravity",
)
case(
    "from_dh-gravity-nan",
    lambda t: from_dh(GOOD_LINKS, gravity=(0, NAN, 0)),
    InvalidArgument,
    "gravity",
)
case(
    "from_dh-base-scaled",
    lambda t: from_dh(GOOD_LINKS, base=2 * np.eye(4)),
    InvalidArgument,
    "base",
)
case(
    "from_dh-tool-3x3",
    lambda t: from_dh(GOOD_LINKS, tool=np.eye(3)),
    InvalidArgument,
    "tool",
)
case(
    "from_dh-tool-last-row",
    lambda t: from_dh(GOOD_LINKS, tool=_with(np.eye(4), _last_row)),
    InvalidArgument,
    "tool.*last row",
)

# ---- Robot methods ------------------------------------------------------
case(
    "fk-short",
    lambda t: UR5.fk(np.zeros(5)),
    InvalidArgument,
    "q must be a vector of length 6",
)
case("fk-nan", lambda t: UR5.fk(np.full(6, NAN)), InvalidArgument, "q must be finite")
case(
    "fk-inf",
    lambda t: UR5.fk([0, 0, INF, 0, 0, 0]),
    InvalidArgument,
    "q must be finite",
)
case("fk-string", lambda t: UR5.fk("zeros"), InvalidArgument, "q must be")
case("fk-none", lambda t: UR5.fk(None), InvalidArgument, "q must be")
case(
    "fk-empty", lambda t: UR5.fk([]), InvalidArgument, "q must be a vector of length 6"
)
case(
    "fk-column",
    lambda t: UR5.fk(np.zeros((6, 1))),
    InvalidArgument,
    "q must be a vector",
)
case("fk-strings-list", lambda t: UR5.fk(["a"] * 6), InvalidArgument, "q must be")
case("fk-complex", lambda t: UR5.fk(np.zeros(6) + 1j), InvalidArgument, "q must be")
case("fk_all-nan", lambda t: UR5.fk_all([NAN] * 6), InvalidArgument, "q must be finite")
case(
    "jacobian-long",
    lambda t: UR5.jacobian(np.zeros(7)),
    InvalidArgument,
    "q must be a vector of length 6",
)
case(
    "jacobian-nan",
    lambda t: UR5.jacobian(np.array([NAN] * 6)),
    InvalidArgument,
    "q must be finite",
)
case(
    "jacobian-float32-nan",
    lambda t: R2.jacobian(np.array([NAN, 0], np.float32)),
    InvalidArgument,
    "q must be finite",
)
case("mass_matrix-string", lambda t: UR5.mass_matrix("q"), InvalidArgument, "q must be")
case(
    "mass_matrix-inf",
    lambda t: PANDA.mass_matrix(np.full(7, INF)),
    InvalidArgument,
    "q must be finite",
)
case(
    "coriolis-qd-short",
    lambda t: UR5.coriolis(Q_UR5, np.zeros(3)),
    InvalidArgument,
    "qd must be a vector of length 6",
)
case(
    "coriolis-qd-nan",
    lambda t: UR5.coriolis(Q_UR5, np.full(6, NAN)),
    InvalidArgument,
    "qd must be finite",
)
case(
    "christoffel-nan",
    lambda t: R2.christoffel([NAN, 0.0]),
    InvalidArgument,
    "q must be finite",
)
case(
    "gravity-inf",
    lambda t: UR5.gravity(np.full(6, -INF)),
    InvalidArgument,
    "q must be finite",
)
case(
    "gravity-matrix",
    lambda t: R2.gravity(np.zeros((2, 2))),
    InvalidArgument,
    "q must be a vector",
)
case(
    "inverse_dynamics-qdd-nan",
    lambda t: UR5.inverse_dynamics(Q_UR5, np.zeros(6), np.full(6, NAN)),
    InvalidArgument,
    "qdd must be finite",
)
case(
    "inverse_dynamics-qd-none",
    lambda t: UR5.inverse_dynamics(Q_UR5, None, np.zeros(6)),
    InvalidArgument,
    "qd must be",
)
case(
    "forward_dynamics-tau-shape",
    lambda t: UR5.forward_dynamics(Q_UR5, np.zeros(6), np.zeros(2)),
    InvalidArgument,
    "tau must be a vector of length 6",
)
case(
    "forward_dynamics-tau-inf",
    lambda t: R2.forward_dynamics(Q_R2, np.zeros(2), [INF, 0.0]),
    InvalidArgument,
    "tau must be finite",
)
case(
    "singularity-nan",
    lambda t: UR5.singularity(np.full(6, NAN)),
    InvalidArgument,
    "q must be finite",
)
case(
    "singularity-threshold-string",
    lambda t: UR5.singularity(Q_UR5, threshold="low"),
    ArmtrackError,
    "threshold",
)
case(
    "singularity-threshold-nan",
    lambda t: UR5.singularity(Q_UR5, threshold=NAN),
    ArmtrackError,
    "threshold",
)
case(
    "singularity-threshold-negative",
    lambda t: UR5.singularity(Q_UR5, threshold=-1.0),
    ArmtrackError,
    "threshold",
)
case(
    "within_limits-nan",
    lambda t: UR5.within_limits(np.full(6, NAN)),
    InvalidArgument,
    "q must be finite",
)
case(
    "potential_energy-short",
    lambda t: R2.potential_energy([0.0]),
    InvalidArgument,
    "q must be a vector of length 2",
)
case(
    "kinetic_energy-qd-nan",
    lambda t: R2.kinetic_energy(Q_R2, [NAN, 0]),
    InvalidArgument,
    "qd must be finite",
)

# ---- perturb and catalog parameters -------------------------------------
case(
    "perturb-mass-zero",
    lambda t: perturb(UR5, mass=0.0),
    InvalidArgument,
    "mass must be > 0",
)
case(
    "perturb-mass-nan",
    lambda t: perturb(UR5, mass=NAN),
    InvalidArgument,
    "mass must be finite",
)
case(
    "perturb-inertia-negative",
    lambda t: perturb(UR5, inertia=-1.0),
    InvalidArgument,
    "inertia must be > 0",
)
case("perturb-model-string", lambda t: perturb("ur5"), InvalidArgument, "model must be")
case(
    "planar_2r-l1-negative", lambda t: models.planar_2r(l1=-1.0), InvalidArgument, "l1"
)
case("planar_2r-m2-nan", lambda t: models.planar_2r(m2=NAN), InvalidArgument, "m2")
case(
    "planar_2r-I1-negative", lambda t: models.planar_2r(I1=-0.1), InvalidArgument, "I1"
)
case(
    "planar_2r-g0-string", lambda t: models.planar_2r(g0="earth"), InvalidArgument, "g0"
)
case("planar_3r-l3-inf", lambda t: models.planar_3r(l3=INF), InvalidArgument, "l3")
case(
    "remote_2link-m1-negative",
    lambda t: models.remote_2link(m1=-1.0),
    ArmtrackError,
    "m1",
)
case("five_bar-l1-nan", lambda t: models.five_bar(l1=NAN), ArmtrackError, "l1")
case(
    "cartesian_ppp-m3-negative",
    lambda t: models.cartesian_ppp(m3=-2.0),
    ArmtrackError,
    "m3",
)
case(
    "elbow_6dof-a2-string", lambda t: models.elbow_6dof(a2="half"), ArmtrackError, "a2"
)
case(
    "remote_2link-mass_matrix-nan",
    lambda t: models.remote_2link().mass_matrix([NAN, 0.0]),
    InvalidArgument,
    "q must be finite",
)
case(
    "five_bar-forward_dynamics-shape",
    lambda t: models.five_bar().forward_dynamics([0.1, 1.2], [0.0, 0.0], [1.0]),
    InvalidArgument,
    "tau must be a vector of length 2",
)

# ---- URDF ---------------------------------------------------------------
case(
    "urdf-missing-file",
    lambda t: from_urdf(str(t / "nope.urdf")),
    InvalidURDF,
    "path: no URDF file",
)
case(
    "urdf-not-xml",
    lambda t: from_urdf("<robot name='x'><link"),
    InvalidURDF,
    "path: URDF does not parse",
)
case(
    "urdf-wrong-root",
    lambda t: from_urdf("<model><link name='a'/></model>"),
    InvalidURDF,
    "path: URDF root element must be <robot>",
)
case(
    "urdf-floating",
    lambda t: from_urdf(URDF_FLOATING),
    InvalidURDF,
    "path: joint 'j1' is floating",
)
case(
    "urdf-no-movable-joint",
    lambda t: from_urdf(URDF_FIXED_ONLY),
    InvalidURDF,
    "path: the URDF has no movable joint",
)
case(
    "urdf-branching",
    lambda t: from_urdf(URDF_BRANCH, joints=["j1", "j2"]),
    InvalidURDF,
    "joints: 'j1' and 'j2' are on different branches",
)
case(
    "urdf-missing-link",
    lambda t: from_urdf(URDF_MISSING_LINK),
    InvalidURDF,
    "path: joint 'j2': names link 'ghost', which is not a <link>",
)
case(
    "urdf-random-bytes-file",
    lambda t: from_urdf(_write(t, "junk.urdf", np.random.default_rng(1).bytes(512))),
    InvalidURDF,
    "path: cannot read URDF file",
)
case(
    "urdf-path-int",
    lambda t: from_urdf(42),
    InvalidURDF,
    "path must be a URDF file path",
)
case(
    "urdf-path-none",
    lambda t: from_urdf(None),
    InvalidURDF,
    "path must be a URDF file path",
)
case(
    "urdf-tip-frame",
    lambda t: from_urdf(URDF_OK, tip_frame="hand"),
    InvalidURDF,
    "tip_frame 'hand'",
)
case(
    "urdf-gravity-nan",
    lambda t: from_urdf(URDF_OK, gravity=(0, 0, NAN)),
    InvalidArgument,
    "gravity",
)

# ---- description files --------------------------------------------------
case(
    "yaml-missing",
    lambda t: from_file(t / "none.yaml"),
    InvalidDescription,
    "no such description file",
)
case(
    "yaml-path-int",
    lambda t: from_file(3),
    InvalidDescription,
    "path must be a file path",
)
case(
    "yaml-directory",
    lambda t: from_file(t),
    InvalidDescription,
    "no such description file",
)
case(
    "yaml-syntax",
    lambda t: from_file(_yaml(t, "links: [ {a: 1, \n")),
    InvalidDescription,
    "not valid YAML",
)
case(
    "yaml-python-tag",
    lambda t: from_file(_yaml(t, "!!python/object/apply:os.system ['true']\n")),
    InvalidDescription,
    "not valid YAML",
)
case(
    "yaml-top-list",
    lambda t: from_file(_yaml(t, "- a\n- b\n")),
    InvalidDescription,
    "top level must be a mapping",
)
case(
    "yaml-unknown-key",
    lambda t: from_file(_yaml(t, YAML_OK + "colour: red\n")),
    InvalidDescription,
    r"unknown key\(s\) \['colour'\]",
)
case(
    "yaml-no-links",
    lambda t: from_file(_yaml(t, "name: x\nlinks: []\n")),
    InvalidDescription,
    "links must be a non-empty list",
)
case(
    "yaml-link-not-mapping",
    lambda t: from_file(_yaml(t, "links:\n  - 3\n")),
    InvalidDescription,
    r"links\[0\]: must be a mapping",
)
case(
    "yaml-unknown-field",
    lambda t: from_file(
        _yaml(t, YAML_OK.replace("mass: 1}", "mass: 1, colour: 2}", 1))
    ),
    InvalidDescription,
    r"links\[0\]: unknown field\(s\) \['colour'\]",
)
case(
    "yaml-missing-field",
    lambda t: from_file(_yaml(t, "links:\n  - {a: 1, alpha: 0}\n")),
    InvalidDescription,
    r"links\[0\]: missing field\(s\) \['d'\]",
)
case(
    "yaml-joint-unknown",
    lambda t: from_file(
        _yaml(t, YAML_OK.replace("mass: 1}", "mass: 1, joint: ball}", 1))
    ),
    InvalidDescription,
    r"links\[0\]\.joint",
)
case(
    "yaml-mass-negative",
    lambda t: from_file(_yaml(t, YAML_OK.replace("mass: 1}", "mass: -3}"))),
    InvalidDescription,
    r"links\[0\]\.mass",
)
case(
    "yaml-mass-nan",
    lambda t: from_file(_yaml(t, YAML_OK.replace("mass: 1}", "mass: .nan}"))),
    InvalidDescription,
    r"links\[0\]\.mass",
)
case(
    "yaml-inertia-indefinite",
    lambda t: from_file(
        _yaml(t, YAML_OK.replace("mass: 1}", "mass: 1, inertia: [1, -1, 1]}"))
    ),
    InvalidDescription,
    r"links\[0\]\.inertia",
)
case(
    "yaml-qlim-reversed",
    lambda t: from_file(
        _yaml(t, YAML_OK.replace("mass: 1}", "mass: 1, qlim: [2, -2]}"))
    ),
    InvalidDescription,
    r"links\[0\]\.qlim",
)
case(
    "yaml-alpha-string",
    lambda t: from_file(_yaml(t, YAML_OK.replace("alpha: 0", "alpha: ninety", 1))),
    InvalidDescription,
    r"links\[0\]\.alpha: DHLink.alpha must be a real number",
)
case(
    "yaml-angle-unit",
    lambda t: from_file(_yaml(t, "angle_unit: grad\n" + YAML_OK)),
    InvalidDescription,
    "angle_unit must be 'rad' or 'deg'",
)
case(
    "yaml-convention",
    lambda t: from_file(_yaml(t, "convention: craig\n" + YAML_OK)),
    InvalidDescription,
    "convention",
)
case(
    "yaml-gravity-length",
    lambda t: from_file(_yaml(t, "gravity: [0, -9.81]\n" + YAML_OK)),
    InvalidDescription,
    "gravity",
)
case(
    "yaml-base-scaled",
    lambda t: from_file(
        _yaml(t, "base: [[2,0,0,0],[0,2,0,0],[0,0,2,0],[0,0,0,1]]\n" + YAML_OK)
    ),
    InvalidDescription,
    "base",
)
case(
    "yaml-binary-file",
    lambda t: from_file(_write(t, "bin.yaml", b"\xff\xfe\x00\x81" * 64)),
    InvalidDescription,
    "not valid YAML",
)
case(
    "to_file-urdf-robot",
    lambda t: to_file(from_urdf(URDF_OK), t / "r.yaml"),
    InvalidDescription,
    "robot: only DH robots can be written",
)
case(
    "to_file-missing-dir",
    lambda t: to_file(R2, t / "no" / "such" / "r.yaml"),
    InvalidDescription,
    "path: directory",
)

# ---- ik -----------------------------------------------------------------
case(
    "ik-target-scaled",
    lambda t: ik(UR5, T_SCALED),
    InvalidArgument,
    "target must be a rigid transform",
)
case(
    "ik-target-sheared",
    lambda t: ik(UR5, T_SHEARED),
    InvalidArgument,
    "target must be a rigid transform",
)
case(
    "ik-target-last-row",
    lambda t: ik(UR5, T_LAST_ROW),
    InvalidArgument,
    "target must be a rigid transform.*last row",
)
case(
    "ik-target-mirror",
    lambda t: ik(UR5, T_MIRROR),
    InvalidArgument,
    "target must be a rigid transform",
)
case("ik-target-3x3", lambda t: ik(UR5, T_3X3), InvalidArgument, "target must be")
case(
    "ik-target-nan", lambda t: ik(UR5, T_NAN), InvalidArgument, "target must be finite"
)
case(
    "ik-target-inf", lambda t: ik(UR5, T_INF), InvalidArgument, "target must be finite"
)
case("ik-target-string", lambda t: ik(UR5, "home"), InvalidArgument, "target must be")
case("ik-target-none", lambda t: ik(UR5, None), InvalidArgument, "target must be")
case("ik-target-empty", lambda t: ik(UR5, []), InvalidArgument, "target must be")
case(
    "ik-q0-short",
    lambda t: ik(UR5, T_UR5, np.zeros(5)),
    InvalidArgument,
    "q0 must be a vector of length 6",
)
case(
    "ik-q0-nan",
    lambda t: ik(UR5, T_UR5, np.full(6, NAN)),
    InvalidArgument,
    "q0 must be finite",
)
case("ik-q0-string", lambda t: ik(UR5, T_UR5, "zero"), InvalidArgument, "q0 must be")
case(
    "ik-tol_pos-zero",
    lambda t: ik(UR5, T_UR5, tol_pos=0.0),
    InvalidArgument,
    "tol_pos must be > 0",
)
case(
    "ik-tol_rot-negative",
    lambda t: ik(UR5, T_UR5, tol_rot=-1e-6),
    InvalidArgument,
    "tol_rot must be > 0",
)
case(
    "ik-tol_pos-nan",
    lambda t: ik(UR5, T_UR5, tol_pos=NAN),
    InvalidArgument,
    "tol_pos must be finite",
)
case(
    "ik-max_iter-zero",
    lambda t: ik(UR5, T_UR5, max_iter=0),
    InvalidArgument,
    "max_iter must be an integer >= 1",
)
case(
    "ik-max_iter-float",
    lambda t: ik(UR5, T_UR5, max_iter=2.5),
    InvalidArgument,
    "max_iter",
)
case(
    "ik-restarts-negative",
    lambda t: ik(UR5, T_UR5, restarts=-1),
    InvalidArgument,
    "restarts must be an integer >= 0",
)
case(
    "ik-damping-unknown",
    lambda t: ik(UR5, T_UR5, damping="heavy"),
    InvalidArgument,
    "damping must be one of",
)
case(
    "ik-max_step-zero",
    lambda t: ik(UR5, T_UR5, max_step=0.0),
    InvalidArgument,
    "max_step must be > 0",
)
case(
    "ik-time_budget-negative",
    lambda t: ik(UR5, T_UR5, time_budget=-1.0),
    InvalidArgument,
    "time_budget must be > 0",
)
case(
    "ik-singular_threshold-nan",
    lambda t: ik(UR5, T_UR5, singular_threshold=NAN),
    InvalidArgument,
    "singular_threshold",
)
case(
    "ik-lam-negative",
    lambda t: ik(UR5, T_UR5, damping="fixed", lam=-0.1),
    InvalidArgument,
    "lam must be >= 0",
)
case(
    "ik-mask-length",
    lambda t: ik(UR5, T_UR5, mask=[True] * 3),
    InvalidArgument,
    "mask must be 6 booleans",
)
case(
    "ik-2r-target-scaled",
    lambda t: ik(R2, _with(R2.fk(Q_R2), _scaled)),
    InvalidArgument,
    "target must be a rigid transform",
)

# ---- ik_step ------------------------------------------------------------
case(
    "ik_step-q-short",
    lambda t: ik_step(UR5, np.zeros(4), np.zeros(6), 0.01),
    InvalidArgument,
    "q must be a vector of length 6",
)
case(
    "ik_step-twist-nan",
    lambda t: ik_step(UR5, Q_UR5, np.full(6, NAN), 0.01),
    InvalidArgument,
    "twist must be finite",
)
case(
    "ik_step-twist-3",
    lambda t: ik_step(UR5, Q_UR5, np.zeros(3), 0.01),
    InvalidArgument,
    "twist must be a vector of length 6",
)
case(
    "ik_step-dt-zero",
    lambda t: ik_step(UR5, Q_UR5, np.zeros(6), 0.0),
    InvalidArgument,
    "dt must be > 0",
)
case(
    "ik_step-dt-negative",
    lambda t: ik_step(UR5, Q_UR5, np.zeros(6), -0.01),
    InvalidArgument,
    "dt must be > 0",
)
case(
    "ik_step-dt-nan",
    lambda t: ik_step(UR5, Q_UR5, np.zeros(6), NAN),
    InvalidArgument,
    "dt must be finite",
)
case(
    "ik_step-solver",
    lambda t: ik_step(UR5, Q_UR5, np.zeros(6), 0.01, solver="cplex9"),
    InvalidArgument,
    "solver must be one of",
)
case(
    "ik_step-damping-negative",
    lambda t: ik_step(UR5, Q_UR5, np.zeros(6), 0.01, damping=-1.0),
    InvalidArgument,
    "damping must be >= 0",
)
case(
    "ik_step-limits-dict",
    lambda t: ik_step(UR5, Q_UR5, np.zeros(6), 0.01, limits={"velocity": 1}),
    InvalidArgument,
    "limits must be a planner.Limits",
)
case(
    "ik_step-limits-velocity-zero",
    lambda t: ik_step(UR5, Q_UR5, np.zeros(6), 0.01, limits=Limits(velocity=0.0)),
    InvalidArgument,
    r"limits\.velocity must be > 0",
)

# ---- Limits and ptp -----------------------------------------------------
Z6 = np.zeros(6)
G6 = np.full(6, 0.5)
case(
    "ptp-q_start-short",
    lambda t: ptp(UR5, np.zeros(5), G6),
    InvalidArgument,
    "q_start must be a vector of length 6",
)
case(
    "ptp-q_goal-nan",
    lambda t: ptp(UR5, Z6, np.full(6, NAN)),
    InvalidArgument,
    "q_goal must be finite",
)
case(
    "ptp-q_goal-string",
    lambda t: ptp(UR5, Z6, "home"),
    InvalidArgument,
    "q_goal must be",
)
case(
    "ptp-q_goal-outside-qlim",
    lambda t: ptp(UR5, Z6, np.full(6, 7.0)),
    InvalidArgument,
    "q_goal",
)
case(
    "ptp-q_start-outside-qlim",
    lambda t: ptp(R2, [4.0, 0.0], [0.0, 0.0]),
    InvalidArgument,
    "q_start",
)
case(
    "ptp-q_goal-panda-qlim",
    lambda t: ptp(PANDA, PANDA.default_q, np.zeros(7)),
    InvalidArgument,
    "q_goal",
)
case(
    "ptp-velocity-zero",
    lambda t: ptp(UR5, Z6, G6, Limits(velocity=0.0)),
    InvalidArgument,
    r"limits\.velocity must be > 0",
)
case(
    "ptp-velocity-negative",
    lambda t: ptp(UR5, Z6, G6, Limits(velocity=-1.0)),
    InvalidArgument,
    r"limits\.velocity must be > 0",
)
case(
    "ptp-acceleration-zero",
    lambda t: ptp(UR5, Z6, G6, Limits(acceleration=[1, 1, 0, 1, 1, 1])),
    InvalidArgument,
    r"limits\.acceleration must be > 0.*joint 2",
)
case(
    "ptp-jerk-negative",
    lambda t: ptp(UR5, Z6, G6, Limits(jerk=-10.0)),
    InvalidArgument,
    r"limits\.jerk must be > 0",
)
case(
    "ptp-velocity-nan",
    lambda t: ptp(UR5, Z6, G6, Limits(velocity=NAN)),
    InvalidArgument,
    r"limits\.velocity must not contain NaN",
)
case(
    "ptp-velocity-length",
    lambda t: ptp(UR5, Z6, G6, Limits(velocity=[1.0, 2.0])),
    InvalidArgument,
    r"limits\.velocity must be a number or a vector of length 6",
)
case(
    "ptp-velocity-string",
    lambda t: ptp(UR5, Z6, G6, Limits(velocity="fast")),
    InvalidArgument,
    r"limits\.velocity must be a number",
)
case(
    "ptp-jerk-none-array",
    lambda t: ptp(UR5, Z6, G6, Limits(jerk=[None] * 6)),
    InvalidArgument,
    r"limits\.jerk",
)
case(
    "ptp-all-infinite",
    lambda t: ptp(UR5, Z6, G6, Limits(velocity=INF, acceleration=INF, jerk=INF)),
    InvalidArgument,
    r"limits\.acceleration must be finite for every joint .* joint 1 \(index 0\)",
)
case(
    "ptp-limits-tuple",
    lambda t: ptp(UR5, Z6, G6, (1.0, 2.0, 3.0)),
    InvalidArgument,
    "limits must be a planner.Limits",
)
case(
    "ptp-v_goal-too-fast",
    lambda t: ptp(UR5, Z6, G6, v_goal=np.full(6, 100.0)),
    InfeasibleTrajectory,
    "limits: ruckig rejected.*target velocity",
)
case(
    "ptp-v_start-nan",
    lambda t: ptp(UR5, Z6, G6, v_start=np.full(6, NAN)),
    InvalidArgument,
    "v_start must be finite",
)

# ---- through ------------------------------------------------------------
W_UR5 = np.array([Z6, G6, -G6])
case(
    "through-width",
    lambda t: through(UR5, np.zeros((3, 5))),
    InvalidArgument,
    r"waypoints must be an array of shape \(m, 6\)",
)
case(
    "through-one-row",
    lambda t: through(UR5, np.zeros((1, 6))),
    InvalidArgument,
    "waypoints must be an array of shape .* m >= 2",
)
case(
    "through-empty",
    lambda t: through(UR5, np.zeros((0, 6))),
    InvalidArgument,
    "waypoints",
)
case(
    "through-1d",
    lambda t: through(UR5, np.zeros(6)),
    InvalidArgument,
    "waypoints must be an array of shape",
)
case(
    "through-nan",
    lambda t: through(UR5, _with(W_UR5, lambda M: M.__setitem__((1, 2), NAN))),
    InvalidArgument,
    "waypoints must be finite",
)
case(
    "through-string",
    lambda t: through(UR5, "a,b,c"),
    InvalidArgument,
    "waypoints must be",
)
case("through-none", lambda t: through(UR5, None), InvalidArgument, "waypoints must be")
case(
    "through-outside-qlim",
    lambda t: through(R2, [[0.0, 0.0], [3.5, 0.0], [0.0, 1.0]]),
    InvalidArgument,
    r"waypoints\[1\]",
)
case(
    "through-panda-outside-qlim",
    lambda t: through(PANDA, [PANDA.default_q, np.zeros(7)]),
    InvalidArgument,
    r"waypoints\[1\]",
)
case(
    "through-all-identical",
    lambda t: through(UR5, [G6, G6, G6]),
    InvalidArgument,
    "waypoints must contain at least two distinct",
)
case(
    "through-torque-below-gravity",
    lambda t: through(UR5, W_UR5, Limits(torque=1e-3)),
    InfeasibleTrajectory,
    r"limits: .*gravity torque on joint 2 \(index 1\) .* above its limit",
)
case(
    "through-torque-below-gravity-2r",
    lambda t: through(R2, [[0.0, 0.0], [0.5, 0.5]], Limits(torque=[0.5, 0.5])),
    InfeasibleTrajectory,
    r"limits: .*gravity torque on joint 1 \(index 0\) .* above its limit 0.5",
)
case(
    "through-torque-zero",
    lambda t: through(UR5, W_UR5, Limits(torque=0.0)),
    InvalidArgument,
    r"limits\.torque must be > 0",
)
case(
    "through-acceleration-negative",
    lambda t: through(UR5, W_UR5, Limits(acceleration=-1.0)),
    InvalidArgument,
    r"limits\.acceleration must be > 0",
)
case(
    "through-n_grid-zero",
    lambda t: through(UR5, W_UR5, n_grid=0),
    InvalidArgument,
    "n_grid must be > 0",
)
case(
    "through-tol-zero",
    lambda t: through(UR5, W_UR5, tol=0.0),
    InvalidArgument,
    "tol must be > 0",
)
case(
    "through-jerk-zero",
    lambda t: through(UR5, W_UR5, Limits(jerk=0.0), jerk_limited=True),
    InvalidArgument,
    r"limits\.jerk must be > 0",
)

# ---- lin / circ / pick_and_place ----------------------------------------
T_ABOVE = UR5.fk(Q_UR5)
T_ABOVE2 = T_ABOVE.copy()
T_ABOVE2[:3, 3] += [0.05, 0.0, 0.0]
T_ABOVE3 = T_ABOVE.copy()
T_ABOVE3[:3, 3] += [0.1, 0.0, 0.0]
case(
    "lin-target-scaled",
    lambda t: lin(UR5, Q_UR5, _with(T_ABOVE2, _scaled)),
    InvalidArgument,
    "target must be a rigid transform",
)
case(
    "lin-target-3x3",
    lambda t: lin(UR5, Q_UR5, T_3X3),
    InvalidArgument,
    "target must be",
)
case(
    "lin-q_start-short",
    lambda t: lin(UR5, Q_UR5[:3], T_ABOVE2),
    InvalidArgument,
    "q_start must be a vector of length 6",
)
case(
    "lin-q_start-nan",
    lambda t: lin(UR5, np.full(6, NAN), T_ABOVE2),
    InvalidArgument,
    "q_start must be finite",
)
case(
    "lin-on_singularity",
    lambda t: lin(UR5, Q_UR5, T_ABOVE2, on_singularity="ignore"),
    InvalidArgument,
    "on_singularity",
)
case(
    "circ-via-sheared",
    lambda t: circ(UR5, Q_UR5, _with(T_ABOVE2, _sheared), T_ABOVE3),
    InvalidArgument,
    "via",
)
case(
    "circ-target-last-row",
    lambda t: circ(UR5, Q_UR5, T_ABOVE2, _with(T_ABOVE3, _last_row)),
    InvalidArgument,
    "target",
)
case(
    "circ-collinear",
    lambda t: circ(UR5, Q_UR5, T_ABOVE2, T_ABOVE3),
    InvalidArgument,
    "collinear",
)
case(
    "pick_and_place-approach-zero",
    lambda t: pick_and_place(UR5, T_ABOVE2, T_ABOVE3, approach=0.0),
    InvalidArgument,
    "approach must be > 0",
)
case(
    "pick_and_place-pick-scaled",
    lambda t: pick_and_place(UR5, T_SCALED, T_ABOVE3),
    InvalidArgument,
    "pick must be a rigid transform",
)
case(
    "pick_and_place-place-nan",
    lambda t: pick_and_place(UR5, T_ABOVE2, T_NAN),
    InvalidArgument,
    "place must be finite",
)
case(
    "pick_and_place-unreachable",
    lambda t: pick_and_place(
        UR5, _with(T_ABOVE2, lambda M: M.__setitem__((0, 3), 5.0)), T_ABOVE3
    ),
    PlanningError,
    "approach",
)
case(
    "pick_and_place-transfer",
    lambda t: pick_and_place(UR5, T_ABOVE2, T_ABOVE3, transfer="teleport"),
    InvalidArgument,
    "transfer",
)
case(
    "pick_and_place-q_start-short",
    lambda t: pick_and_place(UR5, T_ABOVE2, T_ABOVE3, q_start=[0.0]),
    InvalidArgument,
    "q_start",
)

# ---- Trajectory ---------------------------------------------------------
case(
    "traj-sample-nan",
    lambda t: TRAJ_R2.sample(NAN),
    InvalidArgument,
    "t must be finite",
)
case(
    "traj-sample-inf-array",
    lambda t: TRAJ_R2.sample(np.array([0.0, INF])),
    InvalidArgument,
    "t must be a finite",
)
case(
    "traj-sample-2d",
    lambda t: TRAJ_R2.sample(np.zeros((2, 2))),
    InvalidArgument,
    r"t must be a finite scalar or an array of shape \(m,\)",
)
case(
    "traj-sample-string",
    lambda t: TRAJ_R2.sample("start"),
    InvalidArgument,
    "t must be",
)
case("traj-sample-none", lambda t: TRAJ_R2.sample(None), InvalidArgument, "t must be")
case(
    "traj-breaks-short",
    lambda t: Trajectory([0.0], np.zeros((0, 4, 2))),
    InvalidArgument,
    "breaks",
)
case(
    "traj-coeffs-shape",
    lambda t: Trajectory([0.0, 1.0], np.zeros((2, 4))),
    InvalidArgument,
    "coeffs must be an array of shape",
)
case(
    "traj-breaks-decreasing",
    lambda t: Trajectory([0.0, 2.0, 1.0], np.zeros((2, 4, 2))),
    InvalidArgument,
    "breaks must start at 0 and increase",
)
case(
    "traj-coeffs-nan",
    lambda t: Trajectory([0.0, 1.0], np.full((1, 4, 2), NAN)),
    InvalidArgument,
    "coeffs",
)
case(
    "traj-end_state-shape",
    lambda t: Trajectory(
        [0.0, 1.0],
        np.zeros((1, 4, 2)),
        end_state=(np.zeros(3), np.zeros(2), np.zeros(2)),
    ),
    InvalidArgument,
    "end_state",
)
case(
    "traj-segment-unknown",
    lambda t: TRAJ_R2.segment("dance"),
    InvalidArgument,
    "label must be one of",
)
case(
    "traj-save-metadata",
    lambda t: Trajectory(
        [0.0, 1.0], np.zeros((1, 4, 2)), metadata={"f": object()}
    ).save(t / "m.npz"),
    InvalidArgument,
    "metadata must be JSON-serialisable",
)
case(
    "traj-load-missing",
    lambda t: Trajectory.load(t / "nope.npz"),
    TrajectoryFileError,
    "path must name an armtrack trajectory",
)
case(
    "traj-load-random-bytes",
    lambda t: Trajectory.load(
        _write(t, "rnd.npz", np.random.default_rng(0).bytes(4096))
    ),
    TrajectoryFileError,
    "path must name an armtrack trajectory",
)
case(
    "traj-load-truncated",
    lambda t: Trajectory.load(_truncated(t)),
    TrajectoryFileError,
    "path must name an armtrack trajectory",
)
case(
    "traj-load-pickled",
    lambda t: Trajectory.load(_pickled(t)),
    TrajectoryFileError,
    "path must name .*allow_pickle=False",
)
case(
    "traj-load-text",
    lambda t: Trajectory.load(_write(t, "t.npz", "breaks,coeffs\n1,2\n")),
    TrajectoryFileError,
    "path must name an armtrack trajectory",
)
case(
    "traj-load-empty-file",
    lambda t: Trajectory.load(_write(t, "e.npz", b"")),
    TrajectoryFileError,
    "path must name an armtrack trajectory",
)
case(
    "traj-load-missing-key",
    lambda t: Trajectory.load(_rewritten(t, coeffs=None)),
    TrajectoryFileError,
    "path must name an armtrack trajectory",
)
case(
    "traj-load-foreign-format",
    lambda t: Trajectory.load(_rewritten(t, meta=np.array('{"format": "other/9"}'))),
    TrajectoryFileError,
    "path must name an armtrack trajectory file of format",
)
case(
    "traj-load-nan-coeffs",
    lambda t: Trajectory.load(
        _rewritten(t, coeffs=np.full((1, 4, 2), NAN), breaks=np.array([0.0, 1.0]))
    ),
    TrajectoryFileError,
    "path must name a.* armtrack trajectory",
)
case(
    "traj-load-zip-not-npz",
    lambda t: Trajectory.load(_zip_of_text(t)),
    TrajectoryFileError,
    "path must name a.* armtrack trajectory",
)


def _zip_of_text(tmp: Path) -> Path:
    p = tmp / "z.npz"
    with zipfile.ZipFile(p, "w") as z:
        z.writestr("breaks.npy", "not an npy file")
    return p


# ---- controllers --------------------------------------------------------
case("PD-kp-negative", lambda t: PD(-1.0, 1.0), InvalidArgument, "kp must be >= 0")
case("PD-kd-nan", lambda t: PD(1.0, NAN), InvalidArgument, "kd must be finite")
case("PD-kp-string", lambda t: PD("stiff", 1.0), InvalidArgument, "kp must be")
case("PD-kp-none", lambda t: PD(None, 1.0), InvalidArgument, "kp must be")
case(
    "PD-kp-nonsymmetric",
    lambda t: PD([[1.0, 2.0], [0.0, 1.0]], 1.0),
    InvalidArgument,
    "kp must be a symmetric",
)
case(
    "PD-kd-indefinite",
    lambda t: PD(1.0, [[1.0, 0.0], [0.0, -2.0]]),
    InvalidArgument,
    "kd must be positive semidefinite",
)
case(
    "PD-kp-3d",
    lambda t: PD(np.ones((2, 2, 2)), 1.0),
    InvalidArgument,
    "kp must be a scalar",
)
case(
    "PD-kp-nonsquare",
    lambda t: PD(np.ones((2, 3)), 1.0),
    InvalidArgument,
    "kp must be a scalar",
)
case(
    "PD-gain-lengths",
    lambda t: PD([1.0, 2.0], [1.0, 2.0, 3.0]),
    InvalidArgument,
    "kp and kd must have the same joint count",
)
case(
    "PD-tau_limit-negative",
    lambda t: PD(1.0, 1.0, tau_limit=[-1.0, 1.0]),
    InvalidArgument,
    "tau_limit must be > 0",
)
case(
    "PDGravity-model",
    lambda t: PDGravity("ur5", 1.0, 1.0),
    InvalidArgument,
    "model must be a robots.Robot",
)
case(
    "PDGravity-kp-length",
    lambda t: PDGravity(UR5, [1.0, 2.0], 1.0),
    InvalidArgument,
    "kp must be a scalar, a vector of length 6",
)
case(
    "ComputedTorque-kd-negative",
    lambda t: ComputedTorque(UR5, 100.0, -20.0),
    InvalidArgument,
    "kd must be >= 0",
)
case(
    "ComputedTorque-tau_limit-zero",
    lambda t: ComputedTorque(UR5, 100.0, 20.0, tau_limit=0.0),
    InvalidArgument,
    "tau_limit must be > 0",
)
case(
    "ComputedTorque-tau_limit-string",
    lambda t: ComputedTorque(UR5, 100.0, 20.0, tau_limit="max"),
    InvalidArgument,
    "tau_limit must be",
)
case(
    "torque-q-short",
    lambda t: PDGravity(R2, 10.0, 2.0).torque([0.0], Q_R2, Q_R2, Q_R2, Q_R2),
    InvalidArgument,
    "q must be a vector of length 2",
)
case(
    "torque-qdd_ref-nan",
    lambda t: ComputedTorque(R2, 10.0, 2.0).torque(Q_R2, Q_R2, Q_R2, Q_R2, [NAN, 0.0]),
    InvalidArgument,
    "qdd_ref must be finite",
)
case("simulate-dt-zero", lambda t: _sim(dt=0.0), InvalidArgument, "dt must be > 0")
case(
    "simulate-dt-negative", lambda t: _sim(dt=-1e-3), InvalidArgument, "dt must be > 0"
)
case("simulate-dt-nan", lambda t: _sim(dt=NAN), InvalidArgument, "dt must be finite")
case(
    "simulate-dt-string",
    lambda t: _sim(dt="1ms"),
    InvalidArgument,
    "dt must be a real number",
)
case(
    "simulate-dt-above-duration", lambda t: _sim(dt=100.0), InvalidArgument, "duration"
)
case(
    "simulate-q0-long",
    lambda t: _sim(q0=np.zeros(3)),
    InvalidArgument,
    "q0 must be a vector of length 2",
)
case(
    "simulate-q0-nan",
    lambda t: _sim(q0=[NAN, 0.0]),
    InvalidArgument,
    "q0 must be finite",
)
case(
    "simulate-qd0-inf",
    lambda t: _sim(qd0=[0.0, INF]),
    InvalidArgument,
    "qd0 must be finite",
)
case(
    "simulate-controller",
    lambda t: _sim(ctrl=lambda *a: 0.0),
    InvalidArgument,
    "controller must be",
)
case(
    "simulate-controller-n",
    lambda t: _sim(ctrl=PD(np.ones(6), np.ones(6))),
    InvalidArgument,
    "controller is for 6 joints",
)
case(
    "simulate-plant",
    lambda t: _sim(plant="planar_2r"),
    InvalidArgument,
    "plant must be",
)
case(
    "simulate-reference-no-sample",
    lambda t: _sim(ref=_NoSample()),
    InvalidArgument,
    "reference must have `duration`",
)
case(
    "simulate-reference-shape",
    lambda t: _sim(ref=_BadShapeRef()),
    InvalidArgument,
    r"reference\.sample\(t\) q must be an array of shape",
)
case(
    "simulate-integrator",
    lambda t: _sim(integrator="euler"),
    InvalidArgument,
    "integrator must be",
)
case(
    "simulate-tau_limit-negative",
    lambda t: _sim(tau_limit=-1.0),
    InvalidArgument,
    "tau_limit must be > 0",
)
case(
    "simulate-duration-zero",
    lambda t: _sim(duration=0.0),
    InvalidArgument,
    "duration must be > 0",
)
case(
    "simulate-friction-negative",
    lambda t: _sim(friction_viscous=-0.1),
    InvalidArgument,
    "friction_viscous",
)
case("simulate-noise-nan", lambda t: _sim(noise_std=NAN), InvalidArgument, "noise_std")
case(
    "simulate-disturbance-shape",
    lambda t: _sim(disturbance=np.zeros(5)),
    InvalidArgument,
    "disturbance",
)
case(
    "simulate-progress",
    lambda t: _sim(progress="yes"),
    InvalidArgument,
    "progress must be",
)
case(
    "tuning-wn-zero",
    lambda t: controllers.tuning.design_computed_torque(0.0),
    InvalidArgument,
    "wn must be > 0",
)
case(
    "tuning-zeta-nan",
    lambda t: controllers.tuning.design_computed_torque(10.0, NAN),
    InvalidArgument,
    "zeta must be finite",
)
case(
    "tuning-method",
    lambda t: controllers.tuning.design_computed_torque(10.0, method="pole"),
    InvalidArgument,
    "method",
)

# ---- viewer -------------------------------------------------------------
case(
    "viewer-robot-string",
    lambda t: __import__("robots.viz").viz.Viewer("ur5"),
    InvalidArgument,
    "robot must be a robots.Robot",
)
case(
    "viewer-radius-negative",
    lambda t: __import__("robots.viz").viz.Viewer(R2, radius=-0.1),
    InvalidArgument,
    "radius must be > 0",
)
case(
    "viewer-show-nan",
    lambda t: _viewer().show([NAN, 0.0]),
    InvalidArgument,
    "q must be finite",
)
case(
    "viewer-show-long",
    lambda t: _viewer().show(np.zeros(6)),
    InvalidArgument,
    "q must be a vector of length 2",
)
case(
    "viewer-play-no-sample",
    lambda t: _viewer().play(_NoSample()),
    InvalidArgument,
    "traj must have a duration",
)
case(
    "viewer-play-fps-zero",
    lambda t: _viewer().play(TRAJ_R2, fps=0.0),
    InvalidArgument,
    "fps must be > 0",
)
case(
    "viewer-play-fps-nan",
    lambda t: _viewer().play(TRAJ_R2, fps=NAN),
    InvalidArgument,
    "fps must be finite",
)
case(
    "viewer-play-repetitions",
    lambda t: _viewer().play(TRAJ_R2, repetitions=0),
    InvalidArgument,
    "repetitions must be an integer >= 1",
)
case(
    "viewer-play-wrong-width",
    lambda t: _viewer().play(_BadShapeRef()),
    InvalidArgument,
    r"traj\.sample\(t\) must return q of shape \(2,\)",
)
case(
    "viewer-draw_path-2d-points",
    lambda t: _viewer().draw_path(np.zeros((5, 2))),
    InvalidArgument,
    r"points must be an array of shape \(m, 3\)",
)
case(
    "viewer-draw_path-one-point",
    lambda t: _viewer().draw_path(np.zeros((1, 3))),
    InvalidArgument,
    "points must be .* m >= 2",
)
case(
    "viewer-draw_path-nan",
    lambda t: _viewer().draw_path(np.full((3, 3), NAN)),
    InvalidArgument,
    "points must be finite",
)
case(
    "viewer-draw_path-values",
    lambda t: _viewer().draw_path(np.zeros((4, 3)), values=np.ones(3)),
    InvalidArgument,
    "values must be a vector of length 4",
)
case(
    "viewer-draw_path-name",
    lambda t: _viewer().draw_path(np.zeros((4, 3)), name="../../etc"),
    InvalidArgument,
    "name",
)
case(
    "viewer-draw_path-color",
    lambda t: _viewer().draw_path(np.zeros((4, 3)), color="red"),
    InvalidArgument,
    "color",
)
case(
    "viewer-add_target-scaled",
    lambda t: _viewer().add_target(2 * np.eye(4)),
    InvalidArgument,
    "T must be a rigid transform",
)
case(
    "viewer-save_html-missing-dir",
    lambda t: _viewer().save_html(t / "no" / "v.html"),
    InvalidArgument,
    "path: directory",
)
case(
    "viewer-save_html-int",
    lambda t: _viewer().save_html(7),
    InvalidArgument,
    "path must be a file path",
)
case(
    "viewer-save_html-directory",
    lambda t: _viewer().save_html(t),
    InvalidArgument,
    "path must be a file path, got the directory",
)


# ---- CLI (main returns 2, one error line) --------------------------------
def _csv(tmp: Path, text: str) -> str:
    return str(_write(tmp, "wp.csv", text))


case(
    "cli-info-unknown-robot",
    lambda t: _run_cli(["info", "robby"]),
    EXIT2,
    "robot 'robby' is neither a catalog name",
)
case(
    "cli-info-bad-yaml",
    lambda t: _run_cli(["info", str(_yaml(t, "links: [ {a: 1,\n"))]),
    EXIT2,
    "not valid YAML",
)
case(
    "cli-info-bad-urdf",
    lambda t: _run_cli(["info", str(_write(t, "bad.urdf", "<robot><link"))]),
    EXIT2,
    "path: URDF does not parse",
)
case(
    "cli-derive-urdf",
    lambda t: _run_cli(["derive", str(_write(t, "ok.urdf", URDF_OK))]),
    EXIT2,
    "derive needs a DH robot",
)
case(
    "cli-ik-nan-target",
    lambda t: _run_cli(["ik", "ur5", "--xyz", "nan", "0", "0.5"]),
    EXIT2,
    "target must be finite",
)
case(
    "cli-ik-q0-length",
    lambda t: _run_cli(["ik", "ur5", "--xyz", "0.3", "0.1", "0.4", "--q0", "0", "0"]),
    EXIT2,
    "q0 must be a vector of length 6",
)
case(
    "cli-plan-missing-csv",
    lambda t: _run_cli(
        ["plan", "ur5", "--waypoints", str(t / "no.csv"), "--out", str(t / "o.npz")]
    ),
    EXIT2,
    "--waypoints: no such file",
)
case(
    "cli-plan-csv-width",
    lambda t: _run_cli(
        [
            "plan",
            "planar_2r",
            "--waypoints",
            _csv(t, "0,0,0\n1,1,1\n"),
            "--out",
            str(t / "o.npz"),
        ]
    ),
    EXIT2,
    r"waypoints must be an array of shape \(m, 2\)",
)
case(
    "cli-plan-csv-text",
    lambda t: _run_cli(
        [
            "plan",
            "planar_2r",
            "--waypoints",
            _csv(t, "a,b\nc,d\n"),
            "--out",
            str(t / "o.npz"),
        ]
    ),
    EXIT2,
    "--waypoints: .* must be a CSV of numbers",
)
case(
    "cli-plan-outside-qlim",
    lambda t: _run_cli(
        [
            "plan",
            "planar_2r",
            "--waypoints",
            _csv(t, "0,0\n9,0\n"),
            "--out",
            str(t / "o.npz"),
        ]
    ),
    EXIT2,
    r"waypoints\[1\]",
)
case(
    "cli-plan-nan-csv",
    lambda t: _run_cli(
        [
            "plan",
            "planar_2r",
            "--waypoints",
            _csv(t, "0,0\nnan,0\n"),
            "--out",
            str(t / "o.npz"),
        ]
    ),
    EXIT2,
    "waypoints must be finite",
)


@pytest.mark.parametrize(
    ("call", "expected", "match"),
    [pytest.param(c, e, m, id=i) for i, c, e, m in CASES],
)
def test_bad_input_is_rejected_with_a_named_armtrack_error(
    tmp_path, call, expected, match
):
    start = time.perf_counter()
    if expected == EXIT2:
        rc, err = call(tmp_path)
        elapsed = time.perf_counter() - start
        assert rc == 2, f"main returned {rc}, stderr {err!r}"
        lines = err.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("armtrack: error: "), err
        assert __import__("re").search(match, lines[0]), (match, lines[0])
    else:
        assert issubclass(expected, ArmtrackError) and issubclass(expected, ValueError)
        with pytest.raises(expected, match=match) as info:
            call(tmp_path)
        elapsed = time.perf_counter() - start
        assert isinstance(info.value, ArmtrackError)
        assert isinstance(info.value, ValueError)
        assert str(info.value).strip(), "the message must not be empty"
    assert elapsed < FAIL_FAST_S, f"took {elapsed:.2f} s to reject bad input"


def test_battery_is_large_and_ids_are_unique():
    ids = [c[0] for c in CASES]
    assert len(ids) == len(set(ids))
    assert len(ids) >= 120, len(ids)


# ------------------------------------------------ expected outcomes are data
def _far(robot, q, distance):
    T = robot.fk(q).copy()
    T[:3, 3] = T[:3, 3] / np.linalg.norm(T[:3, 3]) * distance
    return T


OUTCOMES = [
    ("ur5-far", UR5, _far(UR5, Q_UR5, 3.0)),
    ("elbow-far", ELBOW, _far(ELBOW, np.full(6, 0.3), 5.0)),
    ("panda-far", PANDA, _far(PANDA, PANDA.default_q, 4.0)),
    (
        "planar_2r-far",
        R2,
        _with(R2.fk(Q_R2), lambda M: M.__setitem__((slice(0, 3), 3), [2.5, 1.0, 0.0])),
    ),
]


@pytest.mark.parametrize(
    ("robot", "target"), [pytest.param(r, T, id=i) for i, r, T in OUTCOMES]
)
def test_unreachable_ik_target_is_a_result_not_an_exception(robot, target):
    start = time.perf_counter()
    res = ik(robot, target, seed=0)
    elapsed = time.perf_counter() - start
    assert res.success is False
    assert "reach" in res.message, res.message
    assert np.isfinite(res.q).all()
    assert np.all(res.q >= robot.qlim[:, 0]) and np.all(res.q <= robot.qlim[:, 1])
    assert math.isfinite(res.pos_error) and res.pos_error > 0.1
    assert elapsed < FAIL_FAST_S


def test_unreachable_ik_in_cli_is_exit_1_not_an_error():
    rc, err = _run_cli(["ik", "ur5", "--xyz", "3", "0", "0"])
    assert rc == 1, err
    assert err == ""


def test_pickled_trajectory_file_is_never_unpickled(tmp_path, monkeypatch):
    import pickle

    calls = []
    real = pickle.loads
    monkeypatch.setattr(
        pickle, "loads", lambda *a, **k: calls.append(a) or real(*a, **k)
    )
    with pytest.raises(TrajectoryFileError, match="path"):
        Trajectory.load(_pickled(tmp_path))
    assert calls == []


def test_dh_replace_revalidates():
    # dataclasses.replace goes through __post_init__: a bad field cannot sneak in
    with pytest.raises(InvalidDHTable, match="mass"):
        replace(GOOD_LINKS[0], mass=-1.0)
