"""Disturbances: discrete gusts (gust note Eq. 1-3, CS-25 1-cosine) and Dryden turbulence.

Every expectation is computed independently of the module (closed forms, the
inverse Laplace transform, the specification's formulas, statistics of long runs).
"""

import math

import numpy as np
import pytest
from scipy import integrate, signal

from wig_gym.physics import X113
from wig_gym.physics.disturbances import (
    Disturbances,
    DrydenDiscrete,
    dryden_scales,
    one_minus_cosine_profile,
    triangular_gust_from_note,
    triangular_profile,
)

P = X113
V_REF = P.v_ref  # nondimensional
V_REF_MPS = P.v_ref * P.v_n
L_T = P.tail_arm_over_c * P.chord  # tail arm, m
FT = 0.3048
KT = 1852.0 / 3600.0


def ramp(t):
    return np.maximum(t, 0.0)


def eq1(tau, a, t_i):
    """The note's Eq. 1 inverted by the shift theorem: a (r(t) - 2 r(t - T_I) + r(t - 2 T_I))."""
    return a * (ramp(tau) - 2.0 * ramp(tau - t_i) + ramp(tau - 2.0 * t_i))


def fly_through(dist, x_nd, v_nd=V_REF):
    """One step of a batch whose env i sits at x_nd[i]: the gust input seen there."""
    out = dist.step(np.asarray(x_nd, dtype=float), np.full(len(x_nd), v_nd))
    return out.copy(), dist.gust_velocities_mps.copy()


# -- triangular gust ---------------------------------------------------------------------------
A, T_I = 0.05, 0.4  # rad per tau, tau
X0 = 3.0  # leading edge of the gust, s_n


def triangular_batch(tau):
    d = Disturbances(P, len(tau), 0.1, "none")
    d.reset(x_nd=0.0)
    amp, half = triangular_gust_from_note(A, T_I, V_REF, P)
    d.schedule_gust(None, "triangular", amp, half, start_x_nd=X0)
    return fly_through(d, X0 + V_REF * np.asarray(tau))


def test_triangular_gust_matches_eq1_closed_form():
    tau = np.linspace(-0.5, 1.5, 401)
    out, vel = triangular_batch(tau)
    np.testing.assert_allclose(out[:, 0], eq1(tau, A, T_I), rtol=0, atol=1e-12)
    # peak a*T_I at T_I; exactly zero before 0 and after 2 T_I
    i_peak = np.argmin(abs(tau - T_I))
    assert tau[i_peak] == pytest.approx(T_I)
    assert out[i_peak, 0] == pytest.approx(A * T_I, rel=1e-12)
    assert np.all(out[tau < 0, 0] == 0.0)
    assert np.all(out[tau > 2 * T_I + 1e-12, 0] == 0.0)
    # gust velocity peak in m/s: a T_I V
    assert vel[i_peak, 0] == pytest.approx(A * T_I * V_REF * P.v_n, rel=1e-12)
    assert np.all(out[:, 2] == 0.0)


def test_triangular_gust_ramps_are_linear_with_slope_a():
    for lo, hi, slope in [(0.0, T_I, A), (T_I, 2 * T_I, -A)]:
        tau = np.linspace(lo, hi, 21)[1:-1]
        out, _ = triangular_batch(tau)
        np.testing.assert_allclose(np.diff(out[:, 0]) / np.diff(tau), slope, rtol=1e-9)


def test_triangular_gust_matches_sympy_inverse_laplace():
    sp = pytest.importorskip("sympy")
    s, t = sp.symbols("s t", positive=True)
    a, ti = sp.Rational(1, 20), sp.Rational(2, 5)
    f = sp.inverse_laplace_transform(a * (1 - 2 * sp.exp(-ti * s) + sp.exp(-2 * ti * s)) / s**2,
                                     s, t)
    g = sp.lambdify(t, f, "numpy")
    tau = np.linspace(0.013, 1.3, 97)
    out, _ = triangular_batch(tau)
    np.testing.assert_allclose(out[:, 0], g(tau), rtol=0, atol=1e-12)


def test_triangular_tail_delay_is_lt_over_v():
    tau = np.linspace(-0.5, 1.5, 401)
    out, _ = triangular_batch(tau)
    delay_tau = L_T / (V_REF * P.v_n) / P.t_n  # T = l_t/V seconds, in tau
    np.testing.assert_allclose(out[:, 1], eq1(tau - delay_tau, A, T_I), rtol=0, atol=1e-12)
    assert not np.allclose(out[:, 1], out[:, 0])


def test_triangular_profile_function():
    s = np.array([-1.0, 0.0, 1.0, 2.5, 5.0, 7.5, 10.0, 12.0])
    expected = (ramp(s) - 2 * ramp(s - 5.0) + ramp(s - 10.0)) / 5.0
    np.testing.assert_allclose(triangular_profile(s, 5.0), expected, atol=1e-15)


# -- 1-cosine gust ---------------------------------------------------------------------------
U_DS, H = 7.0, 25.0  # m/s, m


def cosine_batch(s_m, component="vertical", v_nd=V_REF):
    d = Disturbances(P, len(s_m), 0.1, "none")
    d.reset()
    d.schedule_gust(np.arange(len(s_m)), "1-cosine", U_DS, H, start_x_nd=X0,
                    component=component)
    return fly_through(d, X0 + np.asarray(s_m) / P.s_n, v_nd)


def test_one_minus_cosine_shape_peak_and_support():
    s = np.linspace(-H, 3 * H, 801)
    out, vel = cosine_batch(s)
    expected = np.where((s >= 0) & (s <= 2 * H), U_DS / 2 * (1 - np.cos(np.pi * s / H)), 0.0)
    np.testing.assert_allclose(vel[:, 0], expected, rtol=0, atol=1e-12)
    i_peak = np.argmin(abs(s - H))
    assert vel[i_peak, 0] == pytest.approx(U_DS, rel=1e-12)
    assert np.all(vel[s > 2 * H + 1e-9, 0] == 0.0)
    assert np.all(vel[s < 0, 0] == 0.0)
    np.testing.assert_allclose(out[:, 0], vel[:, 0] / (V_REF * P.v_n), rtol=1e-14)


def test_one_minus_cosine_is_symmetric_and_tail_delayed():
    d_m = np.linspace(0.0, H, 51)
    _, up = cosine_batch(H + d_m)
    _, down = cosine_batch(H - d_m)
    np.testing.assert_allclose(up[:, 0], down[:, 0], rtol=0, atol=1e-12)
    s = np.linspace(-10.0, 80.0, 181)
    _, vel = cosine_batch(s)
    _, shifted = cosine_batch(s - L_T)
    np.testing.assert_allclose(vel[:, 1], shifted[:, 0], rtol=0, atol=1e-10)


def test_horizontal_one_minus_cosine_is_a_headwind():
    s = np.array([-5.0, 10.0, H, 40.0, 60.0])
    out, vel = cosine_batch(s, component="horizontal")
    expected = np.where((s >= 0) & (s <= 2 * H), U_DS / 2 * (1 - np.cos(np.pi * s / H)), 0.0)
    np.testing.assert_allclose(vel[:, 2], expected, atol=1e-12)
    np.testing.assert_allclose(out[:, 2], expected / P.v_n, atol=1e-14)
    assert np.all(out[:, :2] == 0.0)


def test_one_minus_cosine_profile_function():
    s = np.array([-1.0, 0.0, 3.0, 6.0, 9.0, 12.0, 13.0])
    expected = np.where((s >= 0) & (s <= 12.0), 0.5 * (1 - np.cos(np.pi * s / 6.0)), 0.0)
    np.testing.assert_allclose(one_minus_cosine_profile(s, 6.0), expected, atol=1e-15)


def test_gust_starts_after_delay_and_expires():
    d = Disturbances(P, 1, 0.1, "none")
    d.reset(x_nd=[2.0])
    d.schedule_gust(0, "1-cosine", 5.0, 20.0, start_delay_s=1.0)
    start = 2.0 + 1.0 * V_REF_MPS / P.s_n
    _, vel = fly_through(d, [start + 20.0 / P.s_n])
    assert vel[0, 0] == pytest.approx(5.0)
    fly_through(d, [start + (40.0 + L_T + 1.0) / P.s_n])  # tail past the end
    for _ in range(4):  # the slot is free again: more gusts than max_gusts over time
        d.schedule_gust(0, "triangular", 1.0, 5.0, start_x_nd=100.0)
        fly_through(d, [200.0])


def test_overlapping_gusts_superpose_and_slots_run_out():
    s = np.linspace(-5.0, 90.0, 96)  # metres past X0
    d = Disturbances(P, len(s), 0.1, "none", max_gusts=2)
    d.reset()
    d.schedule_gust(None, "1-cosine", 4.0, 20.0, start_x_nd=X0)
    d.schedule_gust(None, "triangular", -3.0, 15.0, start_x_nd=X0 + 10.0 / P.s_n)
    _, vel = fly_through(d, X0 + s / P.s_n)
    expected = (np.where((s >= 0) & (s <= 40.0), 2.0 * (1 - np.cos(np.pi * s / 20.0)), 0.0)
                - 3.0 * (ramp(s - 10.0) - 2 * ramp(s - 25.0) + ramp(s - 40.0)) / 15.0)
    np.testing.assert_allclose(vel[:, 0], expected, rtol=0, atol=1e-12)
    d.reset()
    d.schedule_gust(0, "1-cosine", 1.0, 5.0, start_x_nd=X0)
    d.schedule_gust(0, "1-cosine", 1.0, 5.0, start_x_nd=X0)
    with pytest.raises(ValueError, match="max_gusts"):
        d.schedule_gust(0, "1-cosine", 1.0, 5.0, start_x_nd=X0)


# -- Dryden turbulence ---------------------------------------------------------------------
def test_dryden_scales_follow_mil_f_8785c():
    for level, w20 in [("light", 15), ("moderate", 30), ("severe", 45)]:
        sc = dryden_scales(level, 100 * FT)
        k = 0.177 + 0.000823 * 100
        assert sc.sigma_w == pytest.approx(0.1 * w20 * KT)
        assert sc.sigma_u == pytest.approx(0.1 * w20 * KT / k**0.4)
        assert sc.length_w == pytest.approx(100 * FT)
        assert sc.length_u == pytest.approx(100 / k**1.2 * FT)
    low = dryden_scales("light", 1.0)  # a WIG height: clamped to 10 ft
    assert low.length_w == pytest.approx(10 * FT)
    assert low.length_u == pytest.approx(10 / (0.177 + 0.00823) ** 1.2 * FT)
    assert dryden_scales("none", 1.0).sigma_w == 0.0


def dryden_w_psd_one_sided_hz(f, sigma, length, speed):
    """MIL-F-8785C Phi_w(omega) (one-sided, per rad/s) converted to one-sided per Hz."""
    omega = 2 * np.pi * np.asarray(f)
    b = length / speed
    phi = sigma**2 * b / np.pi * (1 + 3 * (b * omega) ** 2) / (1 + (b * omega) ** 2) ** 2
    return 2 * np.pi * phi


def run_turbulence(level, dt, n_envs, n_steps, seed=0, **kw):
    d = Disturbances(P, n_envs, dt, level, **kw)
    ss = np.random.SeedSequence(seed)
    d.reset(rngs=[np.random.default_rng(c) for c in ss.spawn(n_envs)])
    x = np.zeros(n_envs)
    v = np.full(n_envs, V_REF)
    vel = np.empty((n_steps, n_envs, 3))
    out = np.empty((n_steps, n_envs, 3))
    for i in range(n_steps):
        out[i] = d.step(x, v)
        vel[i] = d.gust_velocities_mps
    return d, out, vel


@pytest.mark.parametrize("dt", [0.02, 0.1])
def test_dryden_sample_variance(dt):
    _, _, vel = run_turbulence("moderate", dt, 64, 8192 if dt < 0.05 else 4096)
    sc = dryden_scales("moderate", 0.0)
    assert np.var(vel[..., 0]) == pytest.approx(sc.sigma_w**2, rel=0.10)
    assert np.var(vel[..., 2]) == pytest.approx(sc.sigma_u**2, rel=0.10)
    assert abs(np.mean(vel[..., 0])) < 0.05 * sc.sigma_w


def test_theoretical_psd_integrates_to_variance():
    sigma, length = 1.3, 3.048
    val, _ = integrate.quad(dryden_w_psd_one_sided_hz, 0, np.inf, args=(sigma, length, V_REF_MPS),
                            limit=200)
    assert val == pytest.approx(sigma**2, rel=1e-6)


WELCH_DT, WELCH_ENVS, WELCH_STEPS, WELCH_NPERSEG = 0.02, 64, 8192, 1024


def welch_severe_w(seed, **kw):
    """Welch PSD (one-sided, per Hz, mean over envs) of long severe ``w`` series, its
    frequencies and their aliases ``|f + k fs|`` (the sampled process folds them)."""
    _, _, vel = run_turbulence("severe", WELCH_DT, WELCH_ENVS, WELCH_STEPS, seed=seed, **kw)
    fs = 1 / WELCH_DT
    f, pxx = signal.welch(vel[..., 0].T, fs=fs, nperseg=WELCH_NPERSEG, detrend=False, axis=-1)
    k = np.arange(-4000, 4001)[:, None]
    return f, pxx.mean(axis=0), np.abs(f[None, :] + k * fs)


def assert_psd_matches(pxx, theory):
    sel = slice(1, -1)  # DC and Nyquist bins have half the degrees of freedom
    ratio = pxx[sel] / theory[sel]
    n_seg = WELCH_ENVS * (2 * WELCH_STEPS // WELCH_NPERSEG - 1)
    tol = 6.0 / math.sqrt(n_seg)  # 6 sigma per bin (overlap makes it a bit wider than 1/sqrt)
    assert np.all(abs(ratio - 1) < tol), (ratio.min(), ratio.max(), tol)
    assert abs(ratio.mean() - 1) < 0.02


def test_dryden_w_welch_psd_matches_theory():
    _, pxx, fa = welch_severe_w(3)
    sc = dryden_scales("severe", 0.0)
    assert_psd_matches(pxx, dryden_w_psd_one_sided_hz(fa, sc.sigma_w, sc.length_w,
                                                      V_REF_MPS).sum(axis=0))


def test_dryden_lag_autocorrelation_is_exact_at_coarse_step():
    """Exact discretisation reproduces R_w(tau) = s^2 (1 - tau/(2b)) exp(-tau/b) at lag dt."""
    dt = 0.1
    d, _, vel = run_turbulence("light", dt, 64, 4096, seed=5)
    sc = dryden_scales("light", 0.0)
    b_w, b_u = sc.length_w / V_REF_MPS, sc.length_u / V_REF_MPS
    for lag in (1, 2):
        tau = lag * dt
        w = vel[..., 0]
        r = np.mean(w[lag:] * w[:-lag]) / np.mean(w * w)
        assert r == pytest.approx((1 - tau / (2 * b_w)) * math.exp(-tau / b_w), abs=0.02)
        u = vel[..., 2]
        r = np.mean(u[lag:] * u[:-lag]) / np.mean(u * u)
        assert r == pytest.approx(math.exp(-tau / b_u), abs=0.02)
    # and without sampling error, from the discretised filter itself
    tb = d.turbulence
    lag_cov = tb.c_w @ tb.phi @ tb.p @ tb.c_w
    assert lag_cov == pytest.approx(sc.sigma_w**2 * (1 - dt / (2 * b_w)) * math.exp(-dt / b_w),
                                    rel=1e-9)
    np.testing.assert_allclose(tb.phi @ tb.p @ tb.phi.T + tb.chol_qd @ tb.chol_qd.T, tb.p,
                               rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("span", [0.0, 3.16 * P.chord])
def test_turbulence_tail_sees_wing_delayed(span):
    """The tail sees the wing's w (span-averaged when span > 0) delayed by l_t / V."""
    dt = 0.05
    _, out, vel = run_turbulence("moderate", dt, 3, 400, seed=7, span_m=span)
    t = np.arange(400) * dt
    delay = L_T / V_REF_MPS
    late = t >= delay
    for e in range(3):
        expected = np.interp(t[late] - delay, t, vel[:, e, 0])
        np.testing.assert_allclose(vel[late, e, 1], expected, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(out[..., 1], vel[..., 1] / (V_REF * P.v_n + vel[..., 2]),
                               rtol=1e-12)


@pytest.mark.parametrize("dt", [1e-3, 1.0, 30.0])
def test_dryden_discretisation_keeps_stationary_variance_at_any_step(dt):
    tb = DrydenDiscrete.build("moderate", V_REF_MPS, dt)
    sc = dryden_scales("moderate", 0.0)
    # one step from the stationary covariance stays there: Phi P Phi^T + F F^T = P
    p = tb.phi @ tb.p @ tb.phi.T + tb.chol_qd @ tb.chol_qd.T
    assert tb.c_w @ p @ tb.c_w == pytest.approx(sc.sigma_w**2, rel=1e-8)
    assert tb.c_u @ p @ tb.c_u == pytest.approx(sc.sigma_u**2, rel=1e-8)
    b_u = sc.length_u / V_REF_MPS
    assert tb.c_u @ tb.phi @ tb.p @ tb.c_u == pytest.approx(
        sc.sigma_u**2 * math.exp(-dt / b_u), rel=1e-8, abs=1e-300)


def test_dryden_discrete_rejects_none_level():
    with pytest.raises(ValueError, match="level"):
        DrydenDiscrete.build("none", 20.0, 0.1)


# -- determinism -----------------------------------------------------------------------------
def scripted_run(env_ids, seeds, n_steps=60, explicit_noise=False):
    """Run envs ``env_ids`` (of a notional batch of 5) with a fixed script of gusts,
    speeds and a mid-run reset of env 2; the env's behaviour depends on its id only."""
    n = len(env_ids)
    d = Disturbances(P, n, 0.1, "severe")
    gens = [np.random.default_rng(seeds[e]) for e in env_ids]
    ext = [np.random.default_rng(1000 + seeds[e]) for e in env_ids]
    if explicit_noise:
        d.reset(init_noise=np.stack([g.standard_normal(d.noise_dim) for g in ext]))
    else:
        d.reset(rngs=gens)
    ids = np.asarray(env_ids)
    for j, e in enumerate(env_ids):
        if e == 1:
            d.schedule_gust(j, "triangular", 3.0, 15.0, start_x_nd=0.2)
        if e == 3:
            d.schedule_gust(j, "1-cosine", -4.0, 30.0, start_delay_s=0.5)
        if e == 4:
            d.schedule_gust(j, "1-cosine", 2.0, 10.0, start_x_nd=0.1, component="horizontal")
    v = V_REF * (1.0 + 0.02 * ids)
    x = 0.01 * ids
    outs = []
    for i in range(n_steps):
        if i == 30 and 2 in env_ids:
            j = env_ids.index(2)
            if explicit_noise:
                d.reset(j, x[j], init_noise=ext[j].standard_normal((1, d.noise_dim)))
            else:
                d.reset(j, x[j], rngs=[np.random.default_rng(99)])
        noise = np.stack([g.standard_normal(d.noise_dim) for g in ext]) if explicit_noise else None
        outs.append(np.concatenate([d.step(x, v, noise), d.gust_velocities_mps], axis=1))
        x = x + v * 0.1 / P.t_n
    return np.stack(outs)  # (steps, n, 6)


@pytest.mark.parametrize("explicit_noise", [False, True])
def test_batch_equals_single_envs_bit_for_bit(explicit_noise):
    seeds = [11, 22, 33, 44, 55]
    batch = scripted_run([0, 1, 2, 3, 4], seeds, explicit_noise=explicit_noise)
    for e in range(5):
        single = scripted_run([e], seeds, explicit_noise=explicit_noise)
        assert np.array_equal(batch[:, e], single[:, 0]), f"env {e} differs"
    assert np.any(batch[:, 1, 0] != batch[:, 0, 0])  # the gust was seen


def test_same_seed_same_series_different_seed_different():
    a = run_turbulence("light", 0.1, 4, 100, seed=1)[1]
    b = run_turbulence("light", 0.1, 4, 100, seed=1)[1]
    c = run_turbulence("light", 0.1, 4, 100, seed=2)[1]
    assert np.array_equal(a, b)
    assert not np.any(a == c)


def test_gusts_and_turbulence_add():
    def run(level, gust):
        d = Disturbances(P, 2, 0.1, level)
        d.reset(rngs=[np.random.default_rng(4), np.random.default_rng(5)])
        if gust:
            d.schedule_gust([0, 1], "1-cosine", 6.0, 20.0, start_x_nd=0.1)
        vel = []
        for i in range(40):
            d.step(np.full(2, i * 0.02), np.full(2, V_REF))
            vel.append(d.gust_velocities_mps.copy())
        return np.array(vel)

    both, turb, gust = run("moderate", True), run("moderate", False), run("none", True)
    assert np.abs(gust).max() > 5.0
    np.testing.assert_allclose(both, turb + gust, rtol=0, atol=1e-12)


def test_reset_clears_gusts_of_selected_envs_only():
    d = Disturbances(P, 3, 0.1, "none")
    d.reset()
    d.schedule_gust(None, "1-cosine", 5.0, 20.0, start_x_nd=0.0)
    d.reset(np.array([False, True, False]), x_nd=0.0)
    _, vel = fly_through(d, np.full(3, 20.0 / P.s_n))
    np.testing.assert_allclose(vel[:, 0], [5.0, 0.0, 5.0])


# -- bad inputs ------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"level": "extreme"}, "level"),
        ({"dt_s": -0.1}, "dt_s"),
        ({"dt_s": float("nan")}, "dt_s"),
        ({"n_envs": 0}, "n_envs"),
        ({"scale_height_m": 1e4}, "scale_height_m"),
        ({"scale_height_m": -1.0}, "scale_height_m"),
        ({"speed_ref_mps": 0.0}, "speed_ref_mps"),
        ({"span_m": -1.0}, "span_m"),
        ({"span_m": float("nan")}, "span_m"),
        ({"level": "none", "span_m": -1.0}, "span_m"),
    ],
)
def test_constructor_rejects_bad_inputs(kwargs, name):
    args = {"params": P, "n_envs": 2, "dt_s": 0.1, "level": "light", **kwargs}
    with pytest.raises(ValueError, match=name):
        Disturbances(**args)


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"half_width_m": -5.0}, "half_width_m"),
        ({"half_width_m": 0.0}, "half_width_m"),
        ({"amplitude_mps": float("nan")}, "amplitude_mps"),
        ({"kind": "sine"}, "kind"),
        ({"component": "lateral"}, "component"),
        ({"start_x_nd": float("nan")}, "start_x_nd"),
    ],
)
def test_schedule_gust_rejects_bad_inputs(kwargs, name):
    d = Disturbances(P, 2, 0.1, "none")
    args = {"env_ids": None, "kind": "1-cosine", "amplitude_mps": 1.0, "half_width_m": 10.0,
            "start_x_nd": 1.0, **kwargs}
    with pytest.raises(ValueError, match=name):
        d.schedule_gust(**args)


def test_step_and_helpers_reject_bad_inputs():
    d = Disturbances(P, 2, 0.1, "light")
    with pytest.raises(ValueError, match="x_nd"):
        d.step(np.array([0.0, np.nan]), np.ones(2), np.zeros((2, d.noise_dim)))
    with pytest.raises(ValueError, match="speed_nd"):
        d.step(np.zeros(2), np.ones(3), np.zeros((2, d.noise_dim)))
    with pytest.raises(ValueError, match="noise"):
        d.step(np.zeros(2), np.ones(2), np.zeros((2, d.noise_dim + 1)))
    with pytest.raises(ValueError, match="env_ids"):
        d.reset([5])
    with pytest.raises(ValueError, match="t_i"):
        triangular_gust_from_note(0.1, -1.0, 1.0, P)
    with pytest.raises(ValueError, match="height_m"):
        dryden_scales("light", -2.0)
    with pytest.raises(ValueError, match="half_width"):
        triangular_profile([0.0], -1.0)
    with pytest.raises(ValueError, match="gradient_distance"):
        one_minus_cosine_profile([0.0], float("nan"))


# -- span averaging ----------------------------------------------------------------------------
SPAN = 3.16 * P.chord  # 5.89 m
T_B = 4 * SPAN / (math.pi * V_REF_MPS)  # span-averaging time constant, s


def span_filter_gain2(omega, t_b=T_B):
    """|1 / (1 + T_b j omega)|^2."""
    return 1.0 / (1.0 + (t_b * np.asarray(omega)) ** 2)


def span_averaged_variance(sigma, length, t_b=T_B, speed=V_REF_MPS):
    """int_0^inf Phi_w(omega) / (1 + (T_b omega)^2) d omega, by quadrature in Hz."""
    def integrand(f):
        return (dryden_w_psd_one_sided_hz(f, sigma, length, speed)
                * span_filter_gain2(2 * np.pi * f, t_b))

    val, _ = integrate.quad(integrand, 0, np.inf, limit=400)
    return val


def test_span_time_constant_and_sigma_reduction_at_the_default_vehicle():
    assert SPAN == pytest.approx(5.89, abs=0.01)
    for level in ("light", "moderate", "severe"):
        tb = DrydenDiscrete.build(level, V_REF_MPS, 0.1, span_m=SPAN)
        sc = dryden_scales(level, 0.0)
        assert tb.T_b == pytest.approx(T_B, rel=1e-12)
        assert tb.T_b == pytest.approx(0.30, abs=0.01)
        var = span_averaged_variance(sc.sigma_w, sc.length_w)
        assert tb.sigma_w_eff == pytest.approx(math.sqrt(var), rel=1e-6)
        assert 0.4 < tb.sigma_reduction < 0.5
        assert tb.sigma_reduction == pytest.approx(tb.sigma_w_eff / sc.sigma_w)
        assert tb.k == 4 and tb.c_w.tolist() == [0.0, 0.0, 1.0, 0.0]
        # the span filter does not feed back into the Dryden states; w and u uncoupled
        assert tb.phi[0, 2] == 0.0 and tb.phi[1, 2] == 0.0
        assert not tb.phi[:3, 3].any() and not tb.phi[3, :3].any()
        assert not tb.chol_qd[:3, 3].any() and not tb.chol_qd[3, :3].any()
        np.testing.assert_array_equal(np.triu(tb.chol_qd, 1), 0.0)
    assert DrydenDiscrete.build("light", V_REF_MPS, 0.1, longitudinal=False, span_m=SPAN).k == 3


def test_span_zero_is_the_point_gust():
    old = DrydenDiscrete.build("moderate", V_REF_MPS, 0.1)
    new = DrydenDiscrete.build("moderate", V_REF_MPS, 0.1, span_m=0.0)
    for name in ("phi", "chol_qd", "chol_p", "c_w", "c_u", "a", "p"):
        np.testing.assert_array_equal(getattr(old, name), getattr(new, name))
    assert new.k == 3 and new.T_b == 0.0 and new.span_m == 0.0
    assert new.sigma_w_eff == pytest.approx(dryden_scales("moderate", 0.0).sigma_w, rel=1e-9)
    assert Disturbances(P, 1, 0.1, "moderate").noise_dim == 3
    assert Disturbances(P, 1, 0.1, "moderate", span_m=SPAN).noise_dim == 4
    _, a, _ = run_turbulence("light", 0.1, 2, 50, seed=9)
    _, b, _ = run_turbulence("light", 0.1, 2, 50, seed=9, span_m=0.0)
    np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize("span", [-1.0, float("nan"), float("inf")])
def test_span_rejects_bad_values(span):
    with pytest.raises(ValueError, match="span_m"):
        DrydenDiscrete.build("light", V_REF_MPS, 0.1, span_m=span)


@pytest.mark.parametrize("dt", [0.02, 0.1])
def test_span_averaged_sample_variance(dt):
    _, _, vel = run_turbulence("moderate", dt, 64, 8192 if dt < 0.05 else 4096, seed=11,
                               span_m=SPAN)
    sc = dryden_scales("moderate", 0.0)
    var = span_averaged_variance(sc.sigma_w, sc.length_w)
    assert var < 0.25 * sc.sigma_w**2
    assert np.var(vel[..., 0]) == pytest.approx(var, rel=0.10)
    assert np.var(vel[..., 2]) == pytest.approx(sc.sigma_u**2, rel=0.10)  # u unchanged
    assert abs(np.mean(vel[..., 0])) < 0.05 * math.sqrt(var)


@pytest.mark.parametrize("dt", [1e-3, 1.0, 30.0])
def test_span_discretisation_keeps_stationary_variance_at_any_step(dt):
    tb = DrydenDiscrete.build("moderate", V_REF_MPS, dt, span_m=SPAN)
    sc = dryden_scales("moderate", 0.0)
    p = tb.phi @ tb.p @ tb.phi.T + tb.chol_qd @ tb.chol_qd.T
    var = span_averaged_variance(sc.sigma_w, sc.length_w)
    assert tb.c_w @ p @ tb.c_w == pytest.approx(var, rel=1e-7)
    assert tb.c_u @ p @ tb.c_u == pytest.approx(sc.sigma_u**2, rel=1e-8)


def test_span_averaged_w_welch_psd_matches_theory():
    f, pxx, fa = welch_severe_w(13, span_m=SPAN)
    sc = dryden_scales("severe", 0.0)
    assert_psd_matches(pxx, (dryden_w_psd_one_sided_hz(fa, sc.sigma_w, sc.length_w, V_REF_MPS)
                             * span_filter_gain2(2 * np.pi * fa)).sum(axis=0))
    # the point-gust spectrum is clearly rejected at high frequency
    point = dryden_w_psd_one_sided_hz(fa, sc.sigma_w, sc.length_w, V_REF_MPS).sum(axis=0)
    assert np.all(pxx[f > 5.0] < 0.2 * point[f > 5.0])


# -- one engine: Disturbances runs the envs' writing ------------------------------------------
def matrix_run(tb, e_init, noise):
    """The filter as matrices, independently of the named layout: x0 = chol(P) e,
    x <- Phi x + F e; returns the outputs (w, u) of every state before its update."""
    x = tb.chol_p @ e_init
    w, u = [], []
    for e in noise:
        w.append(tb.c_w @ x)
        u.append(tb.c_u @ x)
        x = tb.phi @ x + tb.chol_qd @ e
    return np.array(w), np.array(u)


@pytest.mark.parametrize("span", [0.0, SPAN])
@pytest.mark.parametrize("longitudinal", [True, False])
def test_named_update_is_the_matrix_filter_in_every_configuration(span, longitudinal):
    """Point gust or span-averaged, with or without u: the named-coefficient update
    (turbulence.dryden_step) run by Disturbances is the filter's matrix recursion."""
    n_steps = 200
    d = Disturbances(P, 1, 0.05, "severe", span_m=span, longitudinal=longitudinal)
    k = d.noise_dim
    assert k == 2 + (span > 0) + longitudinal
    rng = np.random.default_rng(21)
    e_init = rng.standard_normal(k)
    noise = rng.standard_normal((n_steps, k))
    d.reset(init_noise=e_init[None])
    vel = np.empty((n_steps, 3))
    for i in range(n_steps):
        d.step(np.zeros(1), np.full(1, V_REF), noise[i:i + 1])
        vel[i] = d.gust_velocities_mps[0]
    w, u = matrix_run(d.turbulence, e_init, noise)
    scale = d.turbulence.scales.sigma_u
    np.testing.assert_allclose(vel[:, 0], w, rtol=0, atol=1e-12 * scale)
    np.testing.assert_allclose(vel[:, 2], u, rtol=0, atol=1e-12 * scale)
    assert longitudinal or np.all(vel[:, 2] == 0.0)


def test_envs_filter_in_disturbances_is_the_envs_step_bit_for_bit():
    """With the envs' configuration (span SPAN_OVER_C chords, u on, reference speed, env
    step) Disturbances gives exactly the float backend's dryden_init/dryden_step with the
    envs' turbulence_coefficients, and the tail delay line and gust input of gusts.py."""
    from wig_gym.physics.backend import FLOAT
    from wig_gym.physics.gusts import gust_input, tail_delay, tail_lag
    from wig_gym.physics.turbulence import (
        N_NOISE,
        dryden_init,
        dryden_step,
        span_m,
        turbulence_coefficients,
    )

    dt = 0.1
    d = Disturbances(P, 1, dt, "moderate", span_m=span_m(P))
    assert d.noise_dim == N_NOISE
    c = turbulence_coefficients(P, "moderate", dt)
    rng = np.random.default_rng(8)
    e0 = rng.standard_normal(N_NOISE)
    noise = rng.standard_normal((120, N_NOISE))
    d.reset(init_noise=e0[None])
    m, f = tail_lag(P, dt)
    hist_len = m + 2
    *s, w, u = dryden_init(FLOAT, c, *map(float, e0))
    hist = [w] * hist_len
    pos = 0.0
    v = float(V_REF)
    for row in noise:
        out = d.step(np.zeros(1), np.full(1, v), row[None])[0]
        pos = pos + 1.0
        pos = pos - hist_len if pos >= hist_len else pos
        hist[int(pos)] = w
        wt = tail_delay(FLOAT, lambda i: hist[int(i)], pos, float(hist_len), float(m),
                        1.0 - f, f)
        expected = gust_input(FLOAT, v, w, wt, u, P.v_n, 1.0 / P.v_n)
        assert tuple(float(o) for o in out) == expected
        *s, w, u = dryden_step(FLOAT, c, *s, *map(float, row))


def test_design_names_are_reexported_from_their_one_home():
    from wig_gym.physics import disturbances, gusts, turbulence

    for name in ("FT", "KT", "LEVELS", "W20_KT", "H_MIN_FT", "H_MAX_FT", "DrydenScales",
                 "dryden_scales", "dryden_psd", "van_loan", "_psd_factor",
                 "span_filter_time_constant", "span_averaged_w_variance", "DrydenDiscrete"):
        assert getattr(disturbances, name) is getattr(turbulence, name), name
    for name in ("GUST_KINDS", "GUST_COMPONENTS"):
        assert getattr(disturbances, name) is getattr(gusts, name), name
