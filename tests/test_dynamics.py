"""Equations of motion and RK4: reference integrator, trim equilibrium, bit-identity."""

import math
import os

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from wig_gym.physics import DEFAULT_DT_SECONDS, X113, X113_PROPELLER, get_model, trim
from wig_gym.physics.dynamics import STEP_BACKEND

MODEL = get_model(X113)


def test_trim_is_an_equilibrium_of_the_equations_of_motion():
    for h in (5.0, 1.0, 0.4, 0.168, 0.084, 0.05):
        # A 3 deg glide needs negative thrust low down, where L/D > 19.
        for gamma in (0.0, -math.radians(3 if h >= 0.4 else 1)):
            t = trim(h, gamma=gamma)
            d = MODEL.rhs_scalar(t.state, t.control)
            assert max(abs(d[k]) for k in (0, 1, 3)) < 1e-10
            assert d[2] == 0.0  # q = 0
            assert d[4] == pytest.approx(t.v * math.sin(gamma), abs=1e-15)


def test_equations_1_to_4_from_the_coefficients():
    # Independent restatement of Eqs. (1)-(4) from the coefficients at random states.
    rng = np.random.default_rng(1)
    n = 64
    y = np.column_stack([rng.uniform(0.8, 1.3, n), rng.normal(0, 0.05, n),
                         rng.normal(0.05, 0.05, n), rng.normal(0, 0.2, n),
                         rng.uniform(0.002, 0.1, n), rng.uniform(0, 5, n)])
    u = np.column_stack([rng.uniform(0, 1, n), rng.normal(0, 0.05, n)])
    c = MODEL.coefficients(y, u)
    d = MODEL.rhs_batch(y, u)
    v, gam = y[:, 0], y[:, 1]
    np.testing.assert_allclose(d[:, 0], c["thrust"] - c["c_D"] * v**2 - np.sin(gam), atol=1e-12)
    np.testing.assert_allclose(d[:, 1] * v, c["c_L"] * v**2 - np.cos(gam), atol=1e-12)
    np.testing.assert_allclose(d[:, 3], X113.mu / X113.iy_over_c**2 * c["c_m"] * v**2,
                               atol=1e-12)
    np.testing.assert_allclose(d[:, 4], v * np.sin(gam), atol=1e-15)
    np.testing.assert_allclose(d[:, 5], v * np.cos(gam), atol=1e-15)
    np.testing.assert_array_equal(d[:, 2], y[:, 3])


@pytest.mark.parametrize("h0", [0.3, 1.0, 3.0])
def test_rk4_matches_solve_ivp_over_60_seconds(h0):
    t = trim(h0)
    y0 = np.array(t.state)
    y0[4] += 0.05 / X113.mu  # +0.05 chord
    y0[2] += 0.01  # +0.6 deg pitch
    u = np.array([t.control])
    tau_end = 60.0 / X113.t_n
    ref = solve_ivp(lambda _, y: MODEL.rhs_batch(y[None], u)[0], (0, tau_end), y0,
                    rtol=1e-10, atol=1e-12, method="DOP853", dense_output=True)
    dt = DEFAULT_DT_SECONDS / X113.t_n
    n = round(tau_end / dt)
    y = tuple(y0)
    heights = [y[4]]
    for _ in range(n):
        y = MODEL.step_scalar(y, t.control, dt)
        heights.append(y[4])
    expected = ref.sol(np.arange(n + 1) * dt)[4]
    err = np.abs(np.array(heights) - expected).max() * X113.mu
    assert err < 1e-4
    # The trajectory actually moved (the test is not comparing two constants).
    assert np.ptp(expected) * X113.mu > 0.02


def _random_inputs(params, n=257, seed=7):
    rng = np.random.default_rng(seed)
    base = np.array(trim(0.6, params).state)
    y = base + rng.normal(0, 1, (n, 6)) * [0.05, 0.05, 0.05, 0.2, 0.01, 1.0]
    y[:, 4] = np.abs(y[:, 4])
    y[::3, 2] = y[::3, 1] + rng.uniform(0.25, 0.45, len(y[::3]))  # through the stall ramp
    y[::11, 4] = -0.002  # below the surface: aerodynamics frozen at h = 0
    u = np.column_stack([rng.uniform(0, 1, n), rng.normal(0, 0.1, n)])
    g = rng.normal(0, 0.03, (n, 3))
    return y, u, g


@pytest.mark.parametrize("params", [X113, X113_PROPELLER])
def test_scalar_and_batched_steps_are_bit_identical(params):
    model = get_model(params)
    y, u, g = _random_inputs(params)
    n = len(y)
    dt = 0.04
    batch = model.step_batch(y, u, dt, g, substeps=3)
    single = np.array([model.step_scalar(tuple(y[i]), tuple(u[i]), dt, tuple(g[i]), substeps=3)
                       for i in range(n)])
    np.testing.assert_array_equal(batch, single)
    # Also against a batch of one (NumPy's tail loops).
    np.testing.assert_array_equal(model.step_batch(y[:1], u[:1], dt, g[:1], substeps=3),
                                  single[:1])


@pytest.mark.parametrize("params", [X113, X113_PROPELLER])
def test_every_step_implementation_gives_the_same_bits(params):
    # The compiled step (if built), the fused pure-Python step, the NumPy batch and plain
    # RK4 over the generic rhs: four writings of one arithmetic. Same seed, same episode,
    # whichever of them a machine ends up using.
    model = get_model(params)
    y, u, g = _random_inputs(params, n=120, seed=11)
    dt = 0.04
    ref = np.array([model.step_scalar_reference(tuple(y[i]), tuple(u[i]), dt, tuple(g[i]),
                                                substeps=2) for i in range(len(y))])
    fused = np.array([model.step_scalar_python(tuple(y[i]), tuple(u[i]), dt, tuple(g[i]),
                                               substeps=2) for i in range(len(y))])
    rows = model.step_rows_numpy(np.ascontiguousarray(y.T), *np.ascontiguousarray(u.T),
                                 *np.ascontiguousarray(g.T), dt, 2).T
    np.testing.assert_array_equal(fused, ref)
    np.testing.assert_array_equal(rows, ref)
    if model_has_c := STEP_BACKEND == "c":
        c_single = np.array([model.scalar_step(tuple(y[i]), tuple(u[i]), dt, tuple(g[i]), 2)
                             for i in range(len(y))])
        c_rows = model.step_rows(np.ascontiguousarray(y.T), *np.ascontiguousarray(u.T),
                                 *np.ascontiguousarray(g.T), dt, 2).T
        np.testing.assert_array_equal(c_single, ref)
        np.testing.assert_array_equal(c_rows, ref)
    assert model_has_c or STEP_BACKEND == "python"
    # The inputs did exercise the stall branch and moved the states.
    assert np.abs(ref - y).max() > 1e-3


def test_compiled_step_is_built_where_a_compiler_is():
    # CI and development machines have gcc; a silent fallback there would hide a broken
    # build (the fallback is for users without a compiler).
    import shutil

    if shutil.which("cc") is None and shutil.which("gcc") is None:
        pytest.skip("no C compiler on this machine")
    if os.environ.get("WIG_GYM_PURE_PYTHON"):
        pytest.skip("pure Python forced by WIG_GYM_PURE_PYTHON")
    assert STEP_BACKEND == "c"


def test_every_step_rejects_bad_arguments_with_the_same_value_error():
    model = get_model(X113)
    for step in (model.step_scalar, model.step_scalar_python):
        with pytest.raises(ValueError, match=r"state must have shape \(6,\)"):
            step((1.0, 0.0), (0.5, 0.0), 0.1, (0.0, 0.0, 0.0))
        with pytest.raises(ValueError, match="real numbers"):
            step((1.0, 0.0, 0.0, 0.0, 0.03, 0.0), (0.5, "x"), 0.1, (0.0, 0.0, 0.0))
        # NaN and zero speed raise instead of propagating or indexing outside the table.
        with pytest.raises(ValueError, match="state z must be finite"):
            step((1.0, 0.0, 0.0, 0.0, math.nan, 0.0), (0.5, 0.0), 0.1, (0.0, 0.0, 0.0))
        with pytest.raises(ValueError, match=r"state v \(speed\) must be > 0"):
            step((0.0, 0.0, 0.0, 0.0, 0.03, 0.0), (0.5, 0.0), 0.1, (0.0, 0.0, 0.0))
    y = np.zeros((6, 4))
    z = np.zeros(4)
    with pytest.raises(ValueError, match="shape"):
        model.step_rows(y[:5], z, z, z, z, z, 0.1)
    if STEP_BACKEND == "c":
        from wig_gym.physics import _kernel

        with pytest.raises(ValueError, match="float64"):
            _kernel.rk4_rows(model._kvec, model.tables.flat, y, z.astype(np.float32), z, z,
                             z, z, 0.1, 1)
        with pytest.raises(ValueError, match="4 items"):
            _kernel.rk4_rows(model._kvec, model.tables.flat, y, z, z[:3], z, z, z, 0.1, 1)


def test_libm_and_numpy_agree_on_sin_and_cos():
    # The bit-identity above rests on this; if a platform breaks it, this says why.
    x = np.random.default_rng(0).uniform(-1.0, 1.0, 20000)
    assert np.array_equal(np.sin(x), [math.sin(v) for v in x])
    assert np.array_equal(np.cos(x), [math.cos(v) for v in x])


def test_gusts_act_on_the_wing_now_and_the_tail_later():
    t = trim(0.3)
    y = np.array([t.state])
    u = np.array([t.control])
    base = MODEL.rhs_batch(y, u)[0]
    wing = MODEL.rhs_batch(y, u, np.array([[0.01, 0.0, 0.0]]))[0]
    both = MODEL.rhs_batch(y, u, np.array([[0.01, 0.01, 0.0]]))[0]
    assert wing[1] > base[1]  # an upgust lifts at once
    # With the gust at both surfaces the moment is the full C_ma response (nose down);
    # at the wing alone the tail has not yet stabilised it, so it pitches up relative.
    assert both[3] < base[3]
    assert wing[3] > both[3]
    head = MODEL.rhs_batch(y, u, np.array([[0.0, 0.0, 0.02]]))[0]
    assert head[1] > base[1] and head[0] < base[0]  # more lift and more drag in a headwind


def test_a_vertical_gust_tilts_lift_forward_and_drag_up():
    # At trim, d(dv/dtau)/d(alpha_g) = (C_L0 - C_Da) v0^2 (lift tilted forward minus the drag
    # rise) and d(v dgamma/dtau)/d(alpha_g) = (C_La - tail share + C_D0) v0^2; Table 1 at 0.4.
    t = trim(0.4)
    y = np.array([t.state])
    u = np.array([t.control])
    eps = 1e-6
    up = MODEL.rhs_batch(y, u, np.array([[eps, 0.0, 0.0]]))[0]
    dn = MODEL.rhs_batch(y, u, np.array([[-eps, 0.0, 0.0]]))[0]
    d = (up - dn) / (2 * eps)
    v0sq = t.v**2
    assert d[0] == pytest.approx((0.9 - 0.70) * v0sq, rel=1e-4)
    cd = t.thrust / v0sq
    assert d[1] * t.v == pytest.approx((3.6 - X113.tail_cl_alpha + cd) * v0sq, rel=1e-4)
