"""Bad input to robots: this package's part of the bad-input battery.

The harness and the conventions are in ``tests/bad_input_support.py``.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from robots import (
    ArmtrackError,
    DHLink,
    Scene,
    from_dh,
    from_file,
    from_urdf,
    models,
    perturb,
)
from robots.description import to_file
from robots.errors import (
    InvalidArgument,
    InvalidDescription,
    InvalidDHTable,
    InvalidURDF,
)
from tests.bad_input_arms import PANDA, Q_R2, Q_UR5, R2, TRAJ_R2, UR5
from tests.bad_input_support import (
    INF,
    NAN,
    URDF_OK,
    YAML_OK,
    BadShapeRef,
    Battery,
    NoSample,
    write,
    yaml_file,
)

BATTERY = Battery("robots")
case = BATTERY.case

# ------------------------------------------------------------------ fixtures


LINK = {"a": 0.5, "alpha": 0.0, "d": 0.0, "theta": 0.0, "mass": 1.0}


def _link(**kw):
    return DHLink(**{**LINK, **kw})


GOOD_LINKS = [_link(), _link()]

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


def _viewer():
    from robots.viz import Viewer

    return Viewer(R2)


# ------------------------------------------------------------------ the table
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
    lambda t: from_dh(
        GOOD_LINKS, tool=np.vstack([np.eye(4)[:3], [0.0, 0.0, 1.0, 1.0]])
    ),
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
#: (id, catalog factory, keyword, bad value, error): the error names the keyword
BAD_FACTORY_ARGS = [
    ("planar_2r-l1-negative", "planar_2r", "l1", -1.0, InvalidArgument),
    ("planar_2r-m2-nan", "planar_2r", "m2", NAN, InvalidArgument),
    ("planar_2r-I1-negative", "planar_2r", "I1", -0.1, InvalidArgument),
    ("planar_2r-g0-string", "planar_2r", "g0", "earth", InvalidArgument),
    ("planar_3r-l3-inf", "planar_3r", "l3", INF, InvalidArgument),
    ("remote_2link-m1-negative", "remote_2link", "m1", -1.0, ArmtrackError),
    ("five_bar-l1-nan", "five_bar", "l1", NAN, ArmtrackError),
    ("cartesian_ppp-m3-negative", "cartesian_ppp", "m3", -2.0, ArmtrackError),
    ("elbow_6dof-a2-string", "elbow_6dof", "a2", "half", ArmtrackError),
]
for _id, _factory, _key, _value, _error in BAD_FACTORY_ARGS:
    case(
        _id,
        lambda t, f=_factory, kw={_key: _value}: getattr(models, f)(**kw),
        _error,
        _key,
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
    lambda t: from_urdf(write(t, "junk.urdf", np.random.default_rng(1).bytes(512))),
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
#: (id, description file text, match): ``from_file`` must refuse the file
BAD_YAML = [
    ("yaml-syntax", "links: [ {a: 1, \n", "not valid YAML"),
    ("yaml-python-tag", "!!python/object/apply:os.system ['true']\n", "not valid YAML"),
    ("yaml-top-list", "- a\n- b\n", "top level must be a mapping"),
    ("yaml-unknown-key", YAML_OK + "colour: red\n", r"unknown key\(s\) \['colour'\]"),
    ("yaml-no-links", "name: x\nlinks: []\n", "links must be a non-empty list"),
    ("yaml-link-not-mapping", "links:\n  - 3\n", r"links\[0\]: must be a mapping"),
    (
        "yaml-unknown-field",
        YAML_OK.replace("mass: 1}", "mass: 1, colour: 2}", 1),
        r"links\[0\]: unknown field\(s\) \['colour'\]",
    ),
    (
        "yaml-missing-field",
        "links:\n  - {a: 1, alpha: 0}\n",
        r"links\[0\]: missing field\(s\) \['d'\]",
    ),
    (
        "yaml-joint-unknown",
        YAML_OK.replace("mass: 1}", "mass: 1, joint: ball}", 1),
        r"links\[0\]\.joint",
    ),
    (
        "yaml-mass-negative",
        YAML_OK.replace("mass: 1}", "mass: -3}"),
        r"links\[0\]\.mass",
    ),
    ("yaml-mass-nan", YAML_OK.replace("mass: 1}", "mass: .nan}"), r"links\[0\]\.mass"),
    (
        "yaml-inertia-indefinite",
        YAML_OK.replace("mass: 1}", "mass: 1, inertia: [1, -1, 1]}"),
        r"links\[0\]\.inertia",
    ),
    (
        "yaml-qlim-reversed",
        YAML_OK.replace("mass: 1}", "mass: 1, qlim: [2, -2]}"),
        r"links\[0\]\.qlim",
    ),
    (
        "yaml-alpha-string",
        YAML_OK.replace("alpha: 0", "alpha: ninety", 1),
        r"links\[0\]\.alpha: DHLink.alpha must be a real number",
    ),
    (
        "yaml-angle-unit",
        "angle_unit: grad\n" + YAML_OK,
        "angle_unit must be 'rad' or 'deg'",
    ),
    ("yaml-convention", "convention: craig\n" + YAML_OK, "convention"),
    ("yaml-gravity-length", "gravity: [0, -9.81]\n" + YAML_OK, "gravity"),
    (
        "yaml-base-scaled",
        "base: [[2,0,0,0],[0,2,0,0],[0,0,2,0],[0,0,0,1]]\n" + YAML_OK,
        "base",
    ),
]
for _id, _text, _match in BAD_YAML:
    case(
        _id,
        lambda t, text=_text: from_file(yaml_file(t, text)),
        InvalidDescription,
        _match,
    )
case(
    "yaml-binary-file",
    lambda t: from_file(write(t, "bin.yaml", b"\xff\xfe\x00\x81" * 64)),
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
    lambda t: _viewer().play(NoSample()),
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
    lambda t: _viewer().play(BadShapeRef()),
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


# ---- issue 15: output paths of the robots writers (as_output_path) --------
# (/dev/full is left out until to_file/to_urdf wrap their write in `writing`)
BATTERY.writer_cases("to_file", lambda p: to_file(R2, p), ArmtrackError)
BATTERY.writer_cases("to_urdf", UR5.to_urdf, ArmtrackError)
BATTERY.writer_cases("scene-to_file", Scene(UR5).to_file, ArmtrackError)


(
    test_bad_input_is_rejected_with_a_named_armtrack_error,
    test_battery_is_large_and_ids_are_unique,
) = BATTERY.tests(minimum=130)


def test_dh_replace_revalidates():
    # dataclasses.replace goes through __post_init__: a bad field cannot sneak in
    with pytest.raises(InvalidDHTable, match="mass"):
        replace(GOOD_LINKS[0], mass=-1.0)
