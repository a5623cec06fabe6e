"""The note's nonlinear claims (Section D, Figs. 2-3) and the gust note's Figs. 4-5.

Each test runs the figure module's simulation (its inputs: trim, disturbance, step
sizes) but measures the claim itself from the raw states, with expectations from
independent sources: the linear eigenvalues, a separate root solve of the steady
equations, a separate nonlinear gust run. No expected value is produced by the
figure modules under test.
"""

import json
import math
import subprocess
import sys

import numpy as np
import pytest
from scipy.optimize import root

from wig_gym.paper import flare, gust, limitcycle, steps
from wig_gym.physics import X113, X113_PROPELLER, get_model, state_matrix, trim
from wig_gym.physics.disturbances import Disturbances, triangular_gust_from_note

P = X113
MODEL = get_model(P)


def heights(y):
    return P.mu * y[:, 4]  # X113_PROPELLER differs only in its thrust law: the same mu


def lowest_point(y, p=P):
    """Trailing edge height, chords: ``l`` chords behind the c.g., lowered by nose-up pitch."""
    return p.mu * y[:, 4] - p.cg_to_trailing_edge_over_c * np.sin(y[:, 2])


def maxima(x):
    return np.flatnonzero((x[1:-1] > x[:-2]) & (x[1:-1] >= x[2:])) + 1


def minima(x):
    return maxima(-x)


# -- Fig. 2a: limit cycle in the transition regime ---------------------------------------------
# The default X113 (k = 0) and X113_PROPELLER (k = 0.5); the propeller's cycle grows slowly
# (linear zeta -0.005 at h/c = 1) and settles after ~2300 s, so it runs for 5000 s.
VEHICLES = {"X113": (X113, limitcycle.T_END_S), "X113_PROPELLER": (X113_PROPELLER, 5000.0)}


@pytest.fixture(scope="module")
def cycle_runs():
    # trim at h/c = 1, +0.05 c, fixed controls
    return {name: limitcycle.run(p, t_end_s=t_end) for name, (p, t_end) in VEHICLES.items()}


@pytest.mark.parametrize("name", VEHICLES)
def test_fig2a_small_disturbance_grows_into_a_bounded_cycle_without_contact(cycle_runs, name):
    p, t_end = VEHICLES[name]
    t0, tr = cycle_runs[name]
    assert 0.5 < t0.h_over_c < 2.0  # the note's transition regime
    t, y = tr.t, tr.y
    assert t[-1] == pytest.approx(t_end)  # no early stop at contact
    h = heights(y)
    first = t < 30.0
    last = t >= t[-1] - 150.0
    before = (t >= t[-1] - 650.0) & (t < t[-1] - 500.0)
    # grows: from the 0.05 c disturbance to a cycle much larger than it
    assert np.ptp(h[last]) > 10 * np.ptp(h[first])
    # bounded and settled: the same height range now as 500 s earlier
    assert np.ptp(h[last]) == pytest.approx(np.ptp(h[before]), rel=0.01)
    assert h.max() < 20.0
    # an oscillation in height and in pitch, around the trim height
    assert h[last].min() < t0.h_over_c < h[last].max()
    assert np.degrees(np.ptp(y[last, 2])) > 2.0
    # no part of the craft touches the surface, over the whole run
    assert lowest_point(y, p).min() > 0.0


def test_fig2a_propeller_cycle_stays_in_the_transition_regime_the_default_does_not(cycle_runs):
    # X113_PROPELLER: the whole run, start to settled cycle, within roughly 0.5 < h/c < 2
    _, tr = cycle_runs["X113_PROPELLER"]
    h = heights(tr.y)
    assert 0.4 < h.min() and h.max() < 2.5
    last = tr.t >= tr.t[-1] - 150.0
    assert np.ptp(h[last]) > 1.0  # a real cycle across the regime, not a decay to the trim
    assert lowest_point(tr.y, X113_PROPELLER).min() > 0.3
    # X113: bounded and clear of the surface, but far outside the regime on both sides
    _, tr = cycle_runs["X113"]
    h = heights(tr.y)
    last = tr.t >= tr.t[-1] - 150.0
    assert h[last].max() > 5.0 and h[last].min() < 0.3
    assert h.max() < 20.0 and lowest_point(tr.y, X113).min() > 0.0


@pytest.mark.parametrize("name", VEHICLES)
def test_fig2a_early_growth_is_the_linear_p_branch_instability(cycle_runs, name):
    p, _ = VEHICLES[name]
    t0, tr = cycle_runs[name]
    h = heights(tr.y)
    # Independent: the unstable oscillatory eigenvalue of the Jacobian at the trim.
    ev = np.linalg.eigvals(state_matrix(t0.h_over_c, p))
    sigma = max(e.real for e in ev if e.imag > 1e-6) / p.t_n  # per second
    assert sigma > 0
    # Measured: log growth of the height maxima while the oscillation is small,
    # after the aperiodic transient of the start (time constant ~14 s) has died out.
    i = maxima(h)
    sel = (tr.t[i] > 70.0) & (tr.t[i] < 250.0)
    slope = np.polyfit(tr.t[i][sel], np.log(h[i][sel] - t0.h_over_c), 1)[0]
    assert slope == pytest.approx(sigma, rel=0.1)


@pytest.mark.parametrize("name", VEHICLES)
def test_fig2a_cycle_attracts_from_outside(cycle_runs, name):
    p, t_end = VEHICLES[name]
    _, tr_in = cycle_runs[name]
    _, tr_out = limitcycle.run(p, dh=0.0, dv=limitcycle.OUTSIDE_DV, t_end_s=t_end)
    h_in, h_out = heights(tr_in.y), heights(tr_out.y)
    last = tr_in.t >= tr_in.t[-1] - 150.0
    # starts outside the final cycle ...
    early = tr_out.t < 60.0
    assert h_out[early].max() > h_in[last].max() + 1.0
    # ... and ends on the same one
    assert h_out[last].max() == pytest.approx(h_in[last].max(), abs=2e-3)
    assert h_out[last].min() == pytest.approx(h_in[last].min(), abs=2e-3)
    assert lowest_point(tr_out.y, p).min() > 0.0


def test_fig1_propeller_thrust_narrows_the_unstable_band():
    # The price of the propeller's small cycle: trims the default cannot hold (Fig. 1's
    # band 0.55-1.81 c) become stable with k = 0.5, while h/c = 1 stays unstable.
    def unstable(h, p):
        return np.linalg.eigvals(state_matrix(h, p)).real.max() > 0.0

    assert unstable(1.0, X113) and unstable(1.0, X113_PROPELLER)
    for h in (0.58, 1.5):
        assert unstable(h, X113)
        assert not unstable(h, X113_PROPELLER)


# -- Fig. 2b: automatic flare -------------------------------------------------------------------
def level_equilibrium_height(control, h_guess):
    """Independent thrust-drag balance: level steady flight at fixed controls, h unknown."""

    def residual(x):
        d = MODEL.rhs_scalar((x[0], 0.0, x[1], 0.0, x[2] / P.mu), control)
        return [d[0], d[1], d[3]]

    sol = root(residual, [P.v_ref, 0.07, h_guess], method="hybr", options={"xtol": 1e-13})
    assert sol.success and max(abs(r) for r in residual(sol.x)) < 1e-10
    return sol.x[2]


def test_fig2b_flare_second_minimum_lowest_and_final_height_is_thrust_drag_balance():
    t0, tr = flare.run()  # 3 deg glide trim at h/c = 4, controls held
    assert t0.h_over_c >= 3.0 and t0.gamma == pytest.approx(-math.radians(3.0))
    t, y = tr.t, tr.y
    assert t[-1] == pytest.approx(flare.T_END_S)
    h = heights(y)
    # the height minima of the flare (ignoring round-off wiggles of the steady end)
    i = [k for k in minima(h) if t[k] < 60.0]
    assert len(i) >= 2
    first, second = h[i[0]], h[i[1]]
    assert second < first  # "the second minimum of height is the lowest one"
    assert first < 0.5  # the flare happens in ground effect, far below the start
    # the craft rises between the two minima: a cycle, not a monotone sink
    assert h[i[0]:i[1]].max() > first + 0.05
    # steady at the end, at the independent thrust-drag balance
    end = t >= t[-1] - 10.0
    assert np.ptp(h[end]) < 1e-6
    assert np.mean(h[end]) == pytest.approx(level_equilibrium_height(t0.control, 0.2), abs=1e-4)
    assert abs(np.mean(y[end, 1])) < 1e-6  # level
    assert lowest_point(y).min() > 0.0


# -- Fig. 3: elevator step vs thrust step -------------------------------------------------------
def step_measures(which, du):
    tr = steps.run_step(which, du)
    t0 = trim(steps.H_TRIM, P)
    dh = heights(tr.y) - steps.H_TRIM
    da = np.degrees(tr.y[:, 2] - tr.y[:, 1] - t0.alpha)
    ss = dh[tr.t >= tr.t[-1] - 5.0].mean()
    return ss, np.abs(da).max(), np.abs(dh).max(), lowest_point(tr.y).min()


def test_fig3_thrust_is_the_better_height_control():
    sizes = steps.step_sizes()
    ss_e, alpha_e, peak_e, low_e = step_measures("elevator", sizes["elevator"])
    ss_t, alpha_t, peak_t, low_t = step_measures("throttle", sizes["throttle"])
    # comparable steps: both change the steady height by about the target
    for ss in (ss_e, ss_t):
        assert ss == pytest.approx(steps.DH_TARGET, rel=0.2)
    # steady height change per peak angle-of-attack excursion: thrust >> elevator
    assert ss_t / alpha_t > 3.0 * (ss_e / alpha_e)
    # height transients: elevator far beyond its steady change, thrust about its steady change
    assert peak_e / ss_e > 1.5
    assert peak_t / ss_t < 1.1
    assert low_e > 0.0 and low_t > 0.0


# -- gust response ------------------------------------------------------------------------------
def nonlinear_gust(h0, alpha_peak, dt_s=gust.DT_S, t_end_s=gust.T_END_S):
    """Own nonlinear run through the triangular gust; a_z by differentiating v sin(gamma)."""
    t0 = trim(h0, P)
    amp, half = triangular_gust_from_note(alpha_peak / gust.T_I, gust.T_I, t0.v, P)
    d = Disturbances(P, 1, dt_s, "none")
    d.reset(x_nd=0.0)
    d.schedule_gust(0, "triangular", amp, half, start_delay_s=gust.ONSET_S)
    y = t0.state
    n = round(t_end_s / dt_s)
    ys = np.empty((n + 1, 6))
    ys[0] = y
    for i in range(n):
        g = tuple(float(s) for s in d.step(np.array([y[5]]), np.array([y[0]]))[0])
        y = MODEL.step_scalar(y, t0.control, dt_s / P.t_n, gust=g)
        ys[i + 1] = y
    t = np.arange(n + 1) * dt_s
    w = ys[:, 0] * np.sin(ys[:, 1])  # vertical speed, v_n
    a_z = np.gradient(w, t / P.t_n)  # in g (v_n / t_n = g)
    return t, a_z


def test_gust_upgust_accelerates_up_and_short_period_model_fits_out_of_ground_effect():
    alpha = 0.003  # small: 0.17 deg, 0.07 m/s
    t, a_nl = nonlinear_gust(5.0, alpha)
    # an upgust pushes the c.g. up, while the craft is in the gust
    i_pk = int(np.argmax(np.abs(a_nl)))
    assert a_nl[i_pk] > 0
    t_gust_end = gust.ONSET_S + 2 * gust.T_I * P.t_n
    assert gust.ONSET_S < t[i_pk] < t_gust_end
    lin = gust.linear_pair(5.0, alpha_peak=alpha, t_s=t)
    scale = np.abs(a_nl).max()
    # short-period-only: close, now that the gust tilts lift and drag (lift forward
    # cancels the C_Da drag rise, so freezing the speed costs little: ~2 %; it was 12 %
    # before the tilt)
    assert lin["short_period"].max() == pytest.approx(a_nl.max(), rel=0.05)
    assert np.abs(lin["short_period"] - a_nl).max() < 0.05 * scale
    # the full linear model from the same Jacobians: the nonlinear run to ~1 %
    assert np.abs(lin["full"] - a_nl).max() < 0.02 * scale


def test_gust_short_period_model_misses_the_ground():
    alpha = 0.003
    err = {}
    for h0 in (5.0, 0.2):
        t, a_nl = nonlinear_gust(h0, alpha)
        lin = gust.linear_pair(h0, alpha_peak=alpha, t_s=t)
        err[h0] = np.abs(lin["short_period"] - a_nl).max() / np.abs(a_nl).max()
        assert np.abs(lin["full"] - a_nl).max() < 0.06 * np.abs(a_nl).max()
    # in ground effect the height stiffness acts within the gust: the 2-state model fails
    assert err[0.2] > 0.2 > 5.0 * err[5.0]


# -- the command --------------------------------------------------------------------------------
def test_cli_makes_the_flare_figure(tmp_path):
    out = tmp_path / "fig"
    r = subprocess.run([sys.executable, "-m", "wig_gym.paper", "flare", "--out", str(out)],
                       check=True, capture_output=True, text=True, timeout=300)
    res = json.loads(r.stdout)["flare"]
    png = out / "flare.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert 10_000 < png.stat().st_size < 150_000
    assert res["file"] == str(png)
