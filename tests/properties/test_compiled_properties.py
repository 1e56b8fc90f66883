"""Randomised properties of the compiled modules against their Python forms.

``planner.ik._cstep.step`` against ``planner.ik.damping.solve_damped`` (LAPACK)
and the cap/bound rules; ``_cstep.rigid`` against ``kernel.is_rigid``;
``robots._native.small``/``vectors`` against the Python forms in
``robots.validation``. Hypothesis draws the shapes, magnitudes, layouts and
special values.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from planner.ik import kernel
from planner.ik.damping import solve_damped
from robots import validation

pytestmark = pytest.mark.skipif(
    kernel._c_step is None or validation.are_vectors is validation._are_vectors,
    reason="compiled modules not built (tests/test_compiled_modules.py says why)",
)

_floats = st.floats(-1e3, 1e3, allow_nan=False, allow_infinity=False)


@settings(max_examples=300, deadline=None)
@given(
    m=st.integers(1, 8),
    n=st.integers(1, 10),
    seed=st.integers(0, 2**32 - 1),
    log_lam=st.floats(-8, 2),
    fortran=st.booleans(),
)
def test_step_is_the_damped_step_and_its_rules(m, n, seed, log_lam, fortran):
    rng = np.random.default_rng(seed)
    J = rng.normal(size=(m, n)) * 10.0 ** rng.uniform(-2, 2)
    if fortran:
        J = np.asfortranarray(J)
    e = rng.normal(size=m)
    q = rng.uniform(-3, 3, n)
    lam2 = 10.0**log_lam
    dq = solve_damped(np.ascontiguousarray(J), e, lam2)
    s2 = float(dq @ dq)
    lo = q + dq - rng.uniform(-0.1, 1.0, n)  # some bounds cut the step
    hi = q + dq + rng.uniform(-0.1, 1.0, n)
    cap = s2 * rng.uniform(0.5, 2.0)
    out = np.empty(n)
    status = kernel._c_step(J, e, lam2, q, lo, hi, cap, out)
    if cap < s2 * (1 - 1e-9):
        assert status == 2
        return
    if cap > s2 * (1 + 1e-9):
        inside = bool(np.all(q + dq >= lo) and np.all(q + dq <= hi))
        margin = np.minimum(q + dq - lo, hi - q - dq)
        if np.abs(margin).min() > 1e-9:  # (away from a bound's rounding)
            assert status == (0 if inside else 3)
        if status in (0, 3):
            G = J @ J.T if n > m else J.T @ J
            cond = (np.linalg.eigvalsh(G).max() + lam2) / lam2
            err = np.abs(out - (q + dq)).max()
            assert err <= 1e-13 * max(1.0, cond) * (np.abs(dq).max() + 1.0)


def _matrix(draw_rot, draw_t, noise, last, flip):
    from scipy.spatial.transform import Rotation

    T = np.eye(4)
    T[:3, :3] = Rotation.from_rotvec(draw_rot).as_matrix()
    T[:3, 3] = draw_t
    T[:3, :3] += noise
    T[3] += last
    if flip:
        T[:3, 0] *= -1
    return T


@settings(max_examples=400, deadline=None)
@given(
    rot=hnp.arrays(np.float64, 3, elements=st.floats(-3, 3)),
    t=hnp.arrays(np.float64, 3, elements=_floats),
    noise_scale=st.sampled_from([0.0, 1e-8, 3e-7, 1e-6, 3e-6, 1e-3]),
    noise_seed=st.integers(0, 2**32 - 1),
    last_scale=st.sampled_from([0.0, 1e-7, 1e-6, 2e-6]),
    flip=st.booleans(),
    special=st.sampled_from([None, math.nan, math.inf, -math.inf]),
)
def test_rigid_is_the_python_rule(
    rot, t, noise_scale, noise_seed, last_scale, flip, special
):
    rng = np.random.default_rng(noise_seed)
    T = _matrix(
        rot,
        t,
        rng.normal(size=(3, 3)) * noise_scale,
        rng.normal(size=4) * last_scale,
        flip,
    )
    if special is not None:
        T[int(rng.integers(4)), int(rng.integers(4))] = special
    assert kernel._c_rigid(T) is kernel.is_rigid(T)


_vector = st.one_of(
    hnp.arrays(
        np.float64,
        st.integers(0, 9),
        elements=st.floats(allow_nan=True, allow_infinity=True, width=64),
    ),
    hnp.arrays(
        st.sampled_from([np.float32, np.int64, np.bool_, np.dtype(">f8")]),
        st.integers(0, 5),
    ),
    hnp.arrays(np.float64, hnp.array_shapes(min_dims=2, max_dims=3, max_side=3)),
)


@settings(max_examples=400, deadline=None)
@given(arrays=st.lists(_vector, min_size=1, max_size=3))
def test_native_checks_are_the_python_forms(arrays):
    assert validation.are_vectors(*arrays) is validation._are_vectors(*arrays)
    assert validation.are_small_vectors(*arrays) is validation._are_small_vectors(
        *arrays
    )
