"""One Robot shared by threads, and robots through pickle (issue 15).

Oracle: the same calls made serially on one thread. A pinocchio Data is scratch
space every algorithm overwrites, so a Data shared between threads makes one
thread return another's pose; with a per-thread Data the results are bitwise
equal to the serial ones.
"""

from __future__ import annotations

import pickle
import sys
import threading

import numpy as np
import pytest

from robots import models, perturb

N_THREADS = 4
N_CALLS = 2000  # per thread and per method


def _calls(robot):
    """Name -> function of one random state (q, qd, qdd), for every public call."""
    return {
        "fk": lambda q, qd, qdd: robot.fk(q),
        "fk_all": lambda q, qd, qdd: robot.fk_all(q),
        "jacobian": lambda q, qd, qdd: robot.jacobian(q),
        "fk_and_jacobian": lambda q, qd, qdd: np.concatenate(
            [x.ravel() for x in robot.fk_and_jacobian(q)]
        ),
        "mass_matrix": lambda q, qd, qdd: robot.mass_matrix(q),
        "coriolis": lambda q, qd, qdd: robot.coriolis(q, qd),
        "christoffel": lambda q, qd, qdd: robot.christoffel(q),
        "gravity": lambda q, qd, qdd: robot.gravity(q),
        "inverse_dynamics": lambda q, qd, qdd: robot.inverse_dynamics(q, qd, qdd),
        "forward_dynamics": lambda q, qd, qdd: robot.forward_dynamics(q, qd, qdd),
        "nonlinear_effects": lambda q, qd, qdd: robot.nonlinear_effects(q, qd),
        "potential_energy": lambda q, qd, qdd: np.array(robot.potential_energy(q)),
    }


def _states(robot, seed, count):
    rng = np.random.default_rng(seed)
    return [
        (robot.random_q(rng), rng.normal(size=robot.n), rng.normal(size=robot.n))
        for _ in range(count)
    ]


@pytest.mark.parametrize("name", ["ur5", "panda"])
def test_one_robot_from_four_threads_gives_the_serial_results(name):
    robot = models.CATALOG[name]()
    calls = _calls(robot)
    states = [_states(robot, seed, N_CALLS) for seed in range(N_THREADS)]
    # serial oracle, computed first on this thread; copies because pinocchio may
    # hand back views of its Data
    expected = [
        {k: [np.array(f(*s)) for s in thread_states] for k, f in calls.items()}
        for thread_states in states
    ]
    got: list[dict] = [{} for _ in range(N_THREADS)]
    barrier = threading.Barrier(N_THREADS)

    def work(t):
        barrier.wait()
        for k, f in calls.items():
            got[t][k] = [np.array(f(*s)) for s in states[t]]

    old = sys.getswitchinterval()
    sys.setswitchinterval(1e-6)
    try:
        threads = [threading.Thread(target=work, args=(t,)) for t in range(N_THREADS)]
        for th in threads:
            th.start()
        for th in threads:
            th.join()
    finally:
        sys.setswitchinterval(old)
    wrong = {
        k: sum(
            not np.array_equal(a, b)
            for t in range(N_THREADS)
            for a, b in zip(got[t][k], expected[t][k], strict=True)
        )
        for k in calls
    }
    assert all(len(got[t]) == len(calls) for t in range(N_THREADS))
    assert wrong == dict.fromkeys(calls, 0)


def test_each_thread_has_its_own_pinocchio_data():
    robot = models.ur5()
    seen = []

    def grab():
        seen.append(robot.data)
        seen.append(robot.data)

    th = threading.Thread(target=grab)
    th.start()
    th.join()
    assert seen[0] is seen[1]  # one Data per thread, created once
    assert robot.data is robot.data
    assert seen[0] is not robot.data


@pytest.mark.parametrize("name", sorted(models.CATALOG))
def test_catalog_models_pickle_with_the_same_dynamics(name):
    model = models.CATALOG[name]()
    clone = pickle.loads(pickle.dumps(model))
    rng = np.random.default_rng(3)
    for _ in range(5):
        q = model.random_q(rng)
        qd, qdd = rng.normal(size=model.n), rng.normal(size=model.n)
        np.testing.assert_array_equal(clone.mass_matrix(q), model.mass_matrix(q))
        np.testing.assert_array_equal(clone.coriolis(q, qd), model.coriolis(q, qd))
        np.testing.assert_array_equal(clone.gravity(q), model.gravity(q))
        np.testing.assert_array_equal(
            clone.inverse_dynamics(q, qd, qdd), model.inverse_dynamics(q, qd, qdd)
        )
        if hasattr(model, "fk"):
            np.testing.assert_array_equal(clone.fk(q), model.fk(q))
            np.testing.assert_array_equal(clone.jacobian(q), model.jacobian(q))
    np.testing.assert_array_equal(clone.tau_lim, model.tau_lim)


def test_a_perturbed_robot_pickles_and_copies_keep_their_own_data():
    robot = models.puma560()  # has reflected motor inertia (pinocchio armature)
    heavy = perturb(robot, 1.2)
    clone = pickle.loads(pickle.dumps(heavy))
    q = robot.random_q(5)
    np.testing.assert_array_equal(clone.mass_matrix(q), heavy.mass_matrix(q))
    assert np.any(np.asarray(clone.model.armature) != 0)
    twin = robot.copy()
    assert twin.data is not robot.data
    np.testing.assert_array_equal(twin.fk(q), robot.fk(q))


def test_a_urdf_robot_with_collision_geometry_pickles():
    import warnings

    from robots import from_urdf
    from tests.robots.erd import robot_file

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # derived-limit notes
        robot = from_urdf(robot_file("ur_description/urdf/ur5_robot.urdf"))
    clone = pickle.loads(pickle.dumps(robot))
    q = robot.random_q(6)
    np.testing.assert_array_equal(clone.fk(q), robot.fk(q))
    np.testing.assert_array_equal(clone.mass_matrix(q), robot.mass_matrix(q))
    assert clone.collision_model.ngeoms == robot.collision_model.ngeoms > 0
    assert [g.name for g in clone.collision_model.geometryObjects] == [
        g.name for g in robot.collision_model.geometryObjects
    ]
