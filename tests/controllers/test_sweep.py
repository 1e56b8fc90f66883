"""sweep: ranking, and the same answer serially, on threads and on Dask."""

import functools
from concurrent.futures import ThreadPoolExecutor

import distributed
import numpy as np
import pytest

from controllers import ComputedTorque, PDGravity, simulate, sweep
from robots import ArmtrackError, models
from tests.support.references import Sine


def make_pdg(model, kp, kd):
    return PDGravity(model, kp, kd)


GRID = {"kp": [50.0, 200.0, 800.0], "kd": [5.0, 20.0]}


@pytest.fixture(scope="module")
def setup():
    arm = models.planar_2r()
    return arm, Sine([0.3, 0.5], 0.3, 3.0, 0.6), functools.partial(make_pdg, arm)


def test_serial_sweep_ranks_by_the_rms_of_each_simulation(setup):
    arm, ref, make = setup
    out = sweep(GRID, make, arm, ref, q0=[0.25, 0.45])
    assert len(out.entries) == 6
    direct = {
        (p["kp"], p["kd"]): simulate(arm, make(**p), ref, q0=[0.25, 0.45]).rms_error
        for p in ({"kp": a, "kd": b} for a in GRID["kp"] for b in GRID["kd"])
    }
    for e in out.entries:
        assert e.rms_error == direct[(e.params["kp"], e.params["kd"])]
    assert [e.rank for e in out.entries] == list(range(6))
    assert out.best.rms_error == min(direct.values())
    scores = [e.score for e in out.entries]
    assert scores == sorted(scores)
    assert "rank" in out.table()


def test_thread_pool_gives_the_serial_answer(setup):
    arm, ref, make = setup
    serial = sweep(GRID, make, arm, ref)
    with ThreadPoolExecutor(max_workers=2) as pool:
        threaded = sweep(GRID, make, arm, ref, executor=pool)
    assert [e.params for e in threaded.entries] == [e.params for e in serial.entries]
    np.testing.assert_array_equal(
        [e.rms_error for e in threaded.entries], [e.rms_error for e in serial.entries]
    )


def test_dask_client_executor_gives_the_serial_answer():
    ur5 = models.ur5()
    ref = Sine(ur5.default_q, 0.2, 2.0, 0.3)
    grid = [{"kp": 100.0, "kd": 20.0}, {"kp": 25.0, "kd": 10.0}]
    make = functools.partial(ComputedTorque, ur5)
    serial = sweep(
        grid, make, ur5, ref, q0=ur5.default_q + 0.02, metric="tool_rms_error"
    )
    with (
        distributed.LocalCluster(
            n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        dask = sweep(
            grid,
            make,
            ur5,
            ref,
            executor=client.get_executor(),
            q0=ur5.default_q + 0.02,
            metric="tool_rms_error",
        )
    assert [e.params for e in dask.entries] == [e.params for e in serial.entries]
    np.testing.assert_allclose(
        [e.score for e in dask.entries], [e.score for e in serial.entries], rtol=1e-12
    )
    assert dask.best.params == {"kp": 100.0, "kd": 20.0}  # stiffer exact-model loop


def test_keep_results_and_max_metric(setup):
    arm, ref, make = setup
    out = sweep(
        [{"kp": 100.0, "kd": 10.0}],
        make,
        arm,
        ref,
        keep_results=True,
        metric="max_error",
    )
    e = out.best
    assert e.result is not None and e.score == e.result.max_error == e.max_error


@pytest.mark.parametrize(
    ("args", "kwargs", "match"),
    [
        ({}, {"metric": "median"}, "metric must be one of"),
        ({"grid": {}}, {}, "at least one gain set"),
        ({"grid": [1, 2]}, {}, "grid must be a mapping"),
        ({"grid": 5}, {}, "grid must be a mapping"),
        ({}, {"executor": object()}, "executor must be a concurrent.futures.Executor"),
        ({}, {"dt": -1.0}, "dt must be > 0"),
    ],
)
def test_bad_sweep_arguments_raise(setup, args, kwargs, match):
    arm, ref, make = setup
    with pytest.raises(ArmtrackError, match=match):
        sweep(args.get("grid", GRID), make, arm, ref, **kwargs)


def test_process_pool_sweep_on_a_ptp_reference_gives_the_serial_answer():
    # issue 15: a ptp Trajectory (lazily built from ruckig) crosses to processes
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    from planner import ptp

    arm = models.planar_2r()
    ref = ptp(arm, [0.0, 0.0], [0.5, -0.4])
    make = functools.partial(make_pdg, arm)
    grid = {"kp": [50.0, 400.0], "kd": [10.0]}
    serial = sweep(grid, make, arm, ref, keep_results=True)
    ctx = multiprocessing.get_context("spawn")  # no inherited state: a real pickle
    with ProcessPoolExecutor(max_workers=2, mp_context=ctx) as pool:
        par = sweep(grid, make, arm, ref, executor=pool, keep_results=True)
    assert [e.params for e in par.entries] == [e.params for e in serial.entries]
    for a, b in zip(par.entries, serial.entries, strict=True):
        np.testing.assert_array_equal(a.result.q, b.result.q)


def test_controllers_results_and_designs_pickle():
    import pickle

    from controllers import PD, tuning

    arm = models.planar_2r()
    ref = Sine([0.3, 0.5], 0.3, 3.0, 0.2)
    for ctrl in (
        PD(10.0, 1.0),
        PDGravity(arm, [10.0, 5.0], 1.0),
        ComputedTorque(arm, 100.0, 20.0),
    ):
        copy = pickle.loads(pickle.dumps(ctrl))
        a = simulate(arm, ctrl, ref, q0=[0.25, 0.45])
        b = simulate(arm, copy, ref, q0=[0.25, 0.45])
        np.testing.assert_array_equal(a.q, b.q)
        back = pickle.loads(pickle.dumps(a))
        np.testing.assert_array_equal(back.error, a.error)
    design = tuning.design_pd(arm, ref, wn=10.0)
    np.testing.assert_array_equal(pickle.loads(pickle.dumps(design)).kp, design.kp)
    ct = tuning.design_computed_torque(10.0)
    assert pickle.loads(pickle.dumps(ct)).step == ct.step
