"""Fig. 2a: the limit cycle of a WIG trimmed in the transition height regime.

The note: "Within this transition regime a stable trimmed flight is not possible.
At these heights the WIG will limit-cycle oscillate both in height and pitch
motion (Fig. 2a)." Here: trim at ``h/c = 1`` (inside the linear P-branch
instability band of Fig. 1), disturb the height by ``+0.05`` chord, hold the
controls, and integrate until the oscillation stops changing. Two vehicles, side by
side in every panel (``VEHICLES``):

* the default ``X113`` (thrust independent of speed, ``k = 0``; it reproduces Fig. 1's
  band 0.55-1.81 c): the disturbance grows into a bounded, attracting limit cycle
  (an outside start converges onto the same cycle) with no surface contact, but the
  cycle is far larger than the transition regime. It is a phugoid that bounces off
  the ground cushion: most of its time is spent above ``2 c`` where the phugoid is
  only lightly damped;
* ``X113_PROPELLER`` (``k = 0.5``, propeller-like thrust falling with speed): the
  cycle stays inside the transition regime, as the note describes, but the linear
  band of Fig. 1 narrows (the trade-off, in ``docs/paper.md``).

The investigation measured for each (``python -m wig_gym.paper limitcycle`` prints it):

* ``cycle_damping``: the cycle-to-cycle growth of the height oscillation as an
  effective damping ratio against amplitude (a measured describing function);
  at small amplitude it must equal the linear P-branch damping at ``h0``.
* ``quasi_static_sigma``: the local linear P-branch real part ``sigma_P(h)``
  averaged over the time the cycle spends at each height. If the cycle were a
  balance of local linear damping this would be ~0; for the default it is not
  (see docs/paper.md).
* ``sensitivity``: the cycle's height range against the thrust law's speed
  slope ``k`` (a propeller-like ``k > 0`` damps the phugoid): the size of the cycle
  is set by how much phugoid damping there is outside the unstable band.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Any

import numpy as np

from ..physics import (
    X113,
    X113_PROPELLER,
    Trim,
    VehicleParams,
    paper_state_matrix,
    root_locus,
    table_derivatives,
    trim,
)
from .rootlocus import HEIGHTS as ROOTLOCUS_HEIGHTS
from .sim import Trajectory, local_extrema, save_png, simulate

H0 = 1.0  # trim height, chords: inside the linear P-branch band of both vehicles
DH0 = 0.05  # initial height disturbance, chords
OUTSIDE_DV = 0.15  # speed disturbance (v_n) that starts the run outside the cycle
T_END_S = 2500.0  # the default cycle settles after ~1000 s; 2500 s leaves 100 cycles
DT_S = 0.1  # RK4 step; halving it changes the cycle's extremes by < 1e-4 chord
LAST_CYCLES = 10  # the cycle is measured over this many final periods
SLOPES = (0.0, 0.2, 0.4, 0.5, 0.6, 0.95)  # thrust speed slopes for the sensitivity
#: The other two (mu, i_y/c, k) of docs/identify.md that meet all four Fig. 1 conclusions.
OTHER_CANDIDATES = ({"mu": 25.0, "iy_over_c": 1.3, "thrust_speed_slope": 0.5},
                    {"mu": 60.0, "iy_over_c": 0.7, "thrust_speed_slope": 0.0})
WHAT_IF_SLOPE = X113_PROPELLER.thrust_speed_slope  # its cycle stays within 0.5 < h/c < 2
#: The two vehicles of the figure: name -> (params, run length in s, plot colour). The
#: propeller's cycle grows slowly (zeta -0.005 at h/c = 1) and settles after ~2300 s.
VEHICLES: dict[str, tuple[VehicleParams, float, str]] = {
    "X113": (X113, T_END_S, "tab:blue"),
    "X113_PROPELLER": (X113_PROPELLER, 5000.0, "tab:red"),
}
SENS_T_END_S = 8000.0  # near k = 0.6 the growth is slow: that cycle settles after ~5500 s
SIGMA_HEIGHTS = np.geomspace(0.08, 12.0, 60)  # where sigma_P(h) is tabulated


def run(params: VehicleParams = X113, h0: float = H0, dh: float = DH0, dv: float = 0.0,
        t_end_s: float = T_END_S, dt_s: float = DT_S) -> tuple[Trim, Trajectory]:
    """Trim level at ``h0`` (C_L0), disturb height by ``dh`` chords and speed by ``dv``,
    hold the trim controls for ``t_end_s`` seconds."""
    t = trim(h0, params)
    y0 = list(t.state)
    y0[4] += dh / params.mu
    y0[0] += dv
    return t, simulate(y0, t.control, t_end_s, dt_s, params)


def cycles(tr: Trajectory) -> dict[str, np.ndarray]:
    """Height cycles: for each maximum, the peak-to-peak amplitude down to the next
    minimum, and the effective damping ratio ``-ln(A_{k+1}/A_k)/(2 pi)`` between
    successive cycles (negative while the oscillation grows)."""
    h = tr.h
    i_max = local_extrema(h, "max")
    i_min = local_extrema(h, "min")
    t_pk, amp, h_pk = [], [], []
    for i in i_max:
        nxt = i_min[i_min > i]
        if len(nxt):
            t_pk.append(tr.t[i])
            amp.append(h[i] - h[nxt[0]])
            h_pk.append(h[i])
    amp_a = np.array(amp)
    # A decaying run reaches round-off (amplitude 0): its ratios are meaningless, not errors.
    with np.errstate(divide="ignore", invalid="ignore"):
        zeta = -np.log(amp_a[1:] / amp_a[:-1]) / (2.0 * math.pi)
        mid = np.sqrt(amp_a[1:] * amp_a[:-1])
    return {"t": np.array(t_pk), "amplitude": amp_a, "h_max": np.array(h_pk),
            "zeta_eff": zeta, "amplitude_mid": mid}


def _final_window(tr: Trajectory, period_s: float) -> np.ndarray:
    return tr.t >= tr.t[-1] - LAST_CYCLES * period_s


def sigma_p(params: VehicleParams = X113) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(heights, Re lambda_P, |Im lambda_P|)`` of the linear P-branch (per tau)."""
    rl = root_locus(SIGMA_HEIGHTS, params)
    p = rl.mode("P")
    return SIGMA_HEIGHTS, p.real, p.imag


def cycle_summary(tr: Trajectory) -> dict[str, Any]:
    """The settled cycle: extremes over the last periods, period, settling time."""
    cy = cycles(tr)
    if len(cy["t"]) < LAST_CYCLES + 2 or cy["amplitude"][-1] < 1e-4:
        # Decayed to the trim (or too few cycles to call it a cycle).
        last = tr.t >= tr.t[-1] - 100.0
        return {"cycle": False, "h_min": float(tr.h[last].min()),
                "h_max": float(tr.h[last].max())}
    period = float(np.mean(np.diff(cy["t"][-LAST_CYCLES:])))
    w = _final_window(tr, period)
    amp = cy["amplitude"]
    # Settled: every later cycle's amplitude within 1 % of the final one.
    off = np.abs(amp / amp[-1] - 1.0) > 0.01
    settle = float(cy["t"][np.flatnonzero(off)[-1] + 1]) if off.any() else 0.0
    return {
        "cycle": bool(amp[-1] > 1e-3),
        "h_min": float(tr.h[w].min()), "h_max": float(tr.h[w].max()),
        "theta_deg_min": float(tr.theta_deg[w].min()),
        "theta_deg_max": float(tr.theta_deg[w].max()),
        "alpha_deg_min": float(tr.alpha_deg[w].min()),
        "alpha_deg_max": float(tr.alpha_deg[w].max()),
        "v_min": float(tr.v[w].min()), "v_max": float(tr.v[w].max()),
        "period_s": period,
        "amplitude_final": float(amp[-1]),
        "amplitude_change_last_cycles": float(amp[-1] / amp[-LAST_CYCLES] - 1.0),
        "settle_time_s": settle,
        "h_low_min_whole_run": float(tr.h_low.min()),
    }


def measure(params: VehicleParams = X113, h0: float = H0, dh: float = DH0,
            t_end_s: float = T_END_S) -> dict[str, Any]:
    """Everything Fig. 2a reports, from the small-disturbance run (no plotting)."""
    t, tr = run(params, h0, dh, t_end_s=t_end_s)
    out: dict[str, Any] = {"h0": h0, "dh0": dh, "throttle": t.throttle,
                           "elevator_deg": math.degrees(t.elevator),
                           "t_end_s": float(tr.t[-1]), **cycle_summary(tr)}
    # Physical scale, so the docs can say how big the cycle is in metres.
    out["chord_m"] = params.chord
    out["t_n_s"] = params.t_n
    if out.get("cycle"):
        out["h_min_m"] = out["h_min"] * params.chord
        out["h_max_m"] = out["h_max"] * params.chord
    cy = cycles(tr)
    hs, sig, om = sigma_p(params)
    # Linear P-branch damping ratio at h0, for the small-amplitude end of the measured curve.
    s0 = float(np.interp(math.log(h0), np.log(hs), sig))
    w0 = float(np.interp(math.log(h0), np.log(hs), om))
    out["zeta_linear_at_h0"] = -s0 / math.hypot(s0, w0)
    # Cycles 5-12: the aperiodic mode excited by the start has died out (time constant
    # ~14 s at h/c = 1) while the amplitude is still small enough to be linear.
    out["zeta_eff_small_amplitude"] = float(np.mean(cy["zeta_eff"][5:13]))
    out["small_amplitude_range"] = [float(cy["amplitude"][5]), float(cy["amplitude"][13])]
    out["initial_amplitude"] = float(cy["amplitude"][0])
    out["growth_factor"] = float(cy["amplitude"][-1] / cy["amplitude"][0])
    if out.get("cycle"):
        w = _final_window(tr, out["period_s"])
        hw = tr.h[w]
        sq = np.interp(np.log(np.clip(hw, hs[0], hs[-1])), np.log(hs), sig)
        out["quasi_static_sigma"] = float(sq.mean())
        out["time_fraction_below_0.5"] = float(np.mean(hw < 0.5))
        out["time_fraction_0.5_to_2"] = float(np.mean((hw >= 0.5) & (hw < 2.0)))
        out["time_fraction_above_2"] = float(np.mean(hw >= 2.0))
        # Phugoid damping ratio far above the cycle's top (lightly damped: Table 1's C_Da).
        i_top = int(np.argmin(np.abs(hs - 10.0)))
        out["zeta_P_at_h10"] = float(-sig[i_top] / math.hypot(sig[i_top], om[i_top]))
        out["linear_period_s_at_h10"] = float(2 * math.pi / om[i_top] * params.t_n)
    out.update(phugoid_damping_causes(params))
    return out


def phugoid_damping_causes(params: VehicleParams = X113, h: float = 10.0) -> dict[str, float]:
    """Damping ratio of the phugoid far from the ground in the note's own linear model
    (Table 1 at ``h``, the vehicle's ``mu``, ``i_y`` and thrust slope), and with one
    ingredient changed at a time: ``C_Da = 0``, twice ``mu``, the thrust slope of
    ``X113_PROPELLER``; and the Lanchester estimate ``C_D/(sqrt 2 C_L)``."""
    d = table_derivatives(h)
    v0 = 1.0 / math.sqrt(d["CL0"])

    def zeta(derivs: dict[str, float], mu: float, dtdv: float) -> float:
        ev = np.linalg.eigvals(paper_state_matrix(h, mu, params.iy_over_c, dtdv, derivs))
        p = min(ev[ev.imag > 1e-9], key=abs)
        return float(-p.real / abs(p))

    t_w = d["CD0"] * v0 * v0  # T/W in level flight = drag
    dtdv = -params.thrust_speed_slope * t_w  # d(T/W)/dv of the vehicle's thrust law
    return {
        "zeta_P_note_model_h10": zeta(d, params.mu, dtdv),
        "zeta_P_note_model_h10_CDa_0": zeta({**d, "CDa": 0.0}, params.mu, dtdv),
        "zeta_P_note_model_h10_2mu": zeta(d, 2.0 * params.mu, dtdv),
        "zeta_P_note_model_h10_propeller_k": zeta(d, params.mu, -WHAT_IF_SLOPE * t_w),
        "zeta_P_lanchester_h10": d["CD0"] / (math.sqrt(2.0) * d["CL0"]),
    }


def what_if(params: VehicleParams = X113, k: float = WHAT_IF_SLOPE) -> dict[str, Any]:
    """The other figures' claims with the thrust slope ``k`` (by default that of
    ``X113_PROPELLER``; the other figures themselves use the default ``X113``)."""
    from . import flare, rootlocus, steps

    p = dataclasses.replace(params, thrust_speed_slope=k)
    f = flare.measure(p)
    s = steps.measure(p)
    rl = rootlocus.summary(p)
    return {"thrust_speed_slope": k,
            "rootlocus_P_unstable": [rl["P_unstable_from_h"], rl["P_unstable_to_h"]],
            "rootlocus_max_real_part_h_le_0.5": rl["max_real_part_h_le_0.5"],
            "flare_minima": [(m["t_s"], m["h"]) for m in f["minima"]],
            "flare_final_h": f["final_h"], "flare_balance_h": f["balance_h"],
            "steps_elevator_dh_per_alpha": s["elevator"]["dh_per_alpha"],
            "steps_elevator_peak_over_steady": s["elevator"]["peak_over_steady"],
            "steps_throttle_dh_per_alpha": s["throttle"]["dh_per_alpha"],
            "steps_throttle_peak_over_steady": s["throttle"]["peak_over_steady"]}


def unstable_band(params: VehicleParams) -> tuple[float, float] | None:
    """Heights where the linear P-branch is unstable (Fig. 1), or None.

    On the Fig. 1 height grid (above 0.3 c, where every band of the scan lies), so the
    default's band is the one ``rootlocus`` reports."""
    hs = ROOTLOCUS_HEIGHTS[ROOTLOCUS_HEIGHTS > 0.3]
    p = root_locus(hs, params).mode("P")
    u = hs[p.real > 0]
    return (float(u.min()), float(u.max())) if len(u) else None


def sensitivity(params: VehicleParams = X113, slopes: tuple[float, ...] = SLOPES,
                others: tuple[dict[str, float], ...] = ()) -> list[dict[str, Any]]:
    """Cycle height range against the thrust speed slope ``k`` (others fixed), then for
    each parameter override in ``others``."""
    rows = []
    cases = [{"thrust_speed_slope": k} for k in slopes] + list(others)
    for case in cases:
        p = dataclasses.replace(params, **case)
        _, tr = run(p, t_end_s=SENS_T_END_S)
        s = cycle_summary(tr)
        rows.append({"mu": p.mu, "iy_over_c": p.iy_over_c,
                     "thrust_speed_slope": p.thrust_speed_slope,
                     "P_unstable_band": unstable_band(p),
                     "cycle": s.get("cycle", False),
                     "h_min": s.get("h_min"), "h_max": s.get("h_max"),
                     "period_s": s.get("period_s"),
                     "amplitude_change_last_cycles": s.get("amplitude_change_last_cycles"),
                     "h_low_min": float(tr.h_low.min()),
                     "contact": bool(tr.h_low.min() <= 0.0)})
    return rows


def vehicle(params: VehicleParams = X113, t_end_s: float = T_END_S
            ) -> tuple[dict[str, Any], Trajectory, Trajectory]:
    """One vehicle's Fig. 2a numbers (``measure``, its Fig. 1 band and an outside start
    that must end on the same cycle), with the inside and outside runs."""
    res = measure(params, t_end_s=t_end_s)
    res["thrust_speed_slope"] = params.thrust_speed_slope
    res["P_unstable_band"] = unstable_band(params)
    _, tr = run(params, t_end_s=t_end_s)
    _, tro = run(params, dh=0.0, dv=OUTSIDE_DV, t_end_s=t_end_s)
    res["outside_start"] = {"dv": OUTSIDE_DV, **{k: v for k, v in cycle_summary(tro).items()
                                                 if k in ("h_min", "h_max", "period_s",
                                                          "settle_time_s")},
                            "first_60s_h_range": [float(tro.h[tro.t < 60].min()),
                                                  float(tro.h[tro.t < 60].max())],
                            "h_low_min_whole_run": float(tro.h_low.min())}
    return res, tr, tro


def _log_heights(a: Any, axis: str) -> None:
    """Log scale with plain height labels (0.1, 0.2, 0.5, 1, 2, 5, 10)."""
    from matplotlib.ticker import FixedLocator, FuncFormatter, NullFormatter, NullLocator

    ax_ = a.yaxis if axis == "y" else a.xaxis
    (a.set_yscale if axis == "y" else a.set_xscale)("log")
    ax_.set_major_locator(FixedLocator([0.02, 0.05, 0.1, 0.2, 0.5, 1, 2, 5, 10]))
    ax_.set_major_formatter(FuncFormatter(lambda x, _: f"{x:g}"))
    ax_.set_minor_locator(NullLocator())
    ax_.set_minor_formatter(NullFormatter())


def make(out_dir: Path,
         vehicles: dict[str, tuple[VehicleParams, float, str]] | None = None) -> dict[str, Any]:
    """Both vehicles of ``VEHICLES`` in every panel; the thrust-slope sweep around the
    default in panel f. Returns ``{name: vehicle numbers}`` plus the sweep."""
    import matplotlib.pyplot as plt

    vehicles = VEHICLES if vehicles is None else vehicles
    res: dict[str, Any] = {}
    runs: dict[str, tuple[Trajectory, Trajectory]] = {}
    for name, (params, t_end, _) in vehicles.items():
        res[name], tr, tro = vehicle(params, t_end)
        runs[name] = (tr, tro)
    rows = sensitivity(X113, others=OTHER_CANDIDATES)
    sens = rows[:len(SLOPES)]
    res["sensitivity"] = rows
    res["X113_PROPELLER_other_figures"] = what_if(X113)

    def label(name: str) -> str:
        return rf"{name} ($k$ = {vehicles[name][0].thrust_speed_slope:g})"

    fig, ax = plt.subplots(2, 3, figsize=(14.5, 8.2), constrained_layout=True)
    band = dict(color="tab:orange", alpha=0.15, lw=0)
    # (a) the whole runs: the envelope (per-cycle extremes), not the hundreds of cycles
    # themselves (a readable, small PNG), and the first 200 s in full.
    a = ax[0, 0]
    a.axhspan(0.5, 2.0, **band, label=r"transition regime $0.5<h/\bar c<2$")
    for name, (tr, _) in runs.items():
        color = vehicles[name][2]
        cy = cycles(tr)
        i_min = local_extrema(tr.h, "min")
        a.fill_between(cy["t"], cy["h_max"], np.interp(cy["t"], tr.t[i_min], tr.h[i_min]),
                       color=color, alpha=0.3, lw=0, label=label(name) + ": each cycle")
        a.plot(tr.t[tr.t < 200], tr.h[tr.t < 200], lw=0.6, color=color)
    _log_heights(a, "y")
    a.set_xlabel("t (s)")
    a.set_ylabel(r"$h/\bar c$")
    a.set_title(rf"a) trim $h/\bar c={H0:g}$, $+{DH0:g}\,\bar c$, fixed controls", fontsize=10)
    a.legend(fontsize=7, loc="lower right")
    # (b) the settled cycles, over their last 45 s
    a = ax[0, 1]
    a.axhspan(0.5, 2.0, **band)
    b = a.twinx()
    for name, (tr, _) in runs.items():
        color = vehicles[name][2]
        w = tr.t >= tr.t[-1] - 45.0
        ts = tr.t[w] - tr.t[-1] + 45.0
        a.plot(ts, tr.h[w], color=color, label=rf"{name}: c.g. $h/\bar c$")
        a.plot(ts, tr.h_low[w], color=color, ls=":", lw=1, label="trailing edge")
        b.plot(ts, tr.theta_deg[w], color=color, lw=0.8, ls="-.", alpha=0.7,
               label=rf"pitch $\vartheta$ ({name})")
    a.set_ylabel(r"$h/\bar c$")
    a.set_xlabel("t (s), last 45 s of each run")
    a.set_ylim(0.0, 10.0)  # room for the legend above the cycles
    b.set_ylim(-1.0, 19.0)
    b.set_ylabel(r"pitch $\vartheta$ (deg)")
    h1, l1 = a.get_legend_handles_labels()
    h2, l2 = b.get_legend_handles_labels()
    a.legend(h1 + h2, l1 + l2, fontsize=6.5, loc="upper left", ncol=2)
    periods = " / ".join(f"{res[n]['period_s']:.1f}" for n in runs)
    a.set_title(f"b) the settled cycles: periods {periods} s", fontsize=10)
    # (c) phase portrait: every 3rd sample (0.3 s, ~45 per cycle) of every 4th cycle
    # keeps the spirals readable and the PNG small.
    a = ax[0, 2]
    a.axhspan(0.5, 2.0, **band)
    for name, (tr, tro) in runs.items():
        color = vehicles[name][2]
        period = res[name]["period_s"]
        t_in = res[name]["settle_time_s"]
        t_out = res[name]["outside_start"]["settle_time_s"]
        for t_, t_max, ls, lab in ((tr, t_in, "-", "from trim (inside)"),
                                   (tro, t_out, "--", "outside start")):
            keep = (t_.t < t_max) & ((t_.t % (4 * period)) < period * 1.05)
            a.plot(np.where(keep, t_.vertical_speed_mps, np.nan)[::3],
                   np.where(keep, t_.h, np.nan)[::3], lw=0.4, ls=ls, color=color, alpha=0.6,
                   label=f"{name}: {lab}" + (f" (+{OUTSIDE_DV:g} $v_n$)"
                                             if ls == "--" else ""))
        wf = tr.t >= tr.t[-1] - 15.0
        a.plot(tr.vertical_speed_mps[wf], tr.h[wf], lw=2.2, color=color)
    a.set_xlabel("vertical speed (m/s)")
    a.set_ylabel(r"$h/\bar c$")
    _log_heights(a, "y")
    a.set_title("c) phase portrait: both starts end on one cycle", fontsize=10)
    a.legend(fontsize=6.5, loc="upper right")
    # (d) measured cycle-averaged damping against amplitude
    a = ax[1, 0]
    for name, (tr, tro) in runs.items():
        color = vehicles[name][2]
        for t_, marker, lab in ((tr, ".", "inside"), (tro, "x", "outside")):
            cy = cycles(t_)
            a.plot(cy["amplitude_mid"], cy["zeta_eff"], marker, ms=2.5, color=color,
                   alpha=0.8 if marker == "." else 0.4, label=f"{name}: {lab} start")
        a.axhline(res[name]["zeta_linear_at_h0"], color=color, ls="--", lw=1)
    a.plot([], [], "k--", lw=1, label=rf"linear P-branch at $h/\bar c={H0:g}$")
    a.axhline(0, color="k", lw=0.6)
    a.set_xscale("log")
    a.set_ylim(-0.06, 0.1)
    a.set_xlabel(r"peak-to-peak height amplitude ($\bar c$)")
    a.set_ylabel(r"effective damping ratio per cycle")
    a.set_title("d) cycle-averaged damping vs amplitude", fontsize=10)
    a.legend(fontsize=6.5, loc="upper left")
    # (e) local linear damping vs height, and where each cycle spends its time
    a = ax[1, 1]
    a.axvspan(0.5, 2.0, **band)
    b = a.twinx()
    title = []
    for name, (tr, _) in runs.items():
        params, _, color = vehicles[name]
        hs, sig, _ = sigma_p(params)
        a.plot(hs, sig, color=color, label=rf"Re $\lambda_P(h)$, {name}")
        wl = _final_window(tr, res[name]["period_s"])
        b.hist(tr.h[wl], bins=np.geomspace(0.1, 10.0, 40), density=True, color=color,
               alpha=0.25)
        title.append(f"{res[name]['quasi_static_sigma']:.3f}")
    a.axhline(0, color="k", lw=0.6)
    _log_heights(a, "x")
    a.set_xlabel(r"$h/\bar c$")
    a.set_ylabel(r"Re $\lambda_P$ (per $\tau$)")
    a.set_ylim(-0.6, 0.1)
    b.set_ylabel("time density on the cycle (bars)")
    a.set_title(rf"e) $\langle$Re $\lambda_P\rangle$ over each cycle = {' / '.join(title)}",
                fontsize=10)
    a.legend(fontsize=7, loc="lower left")
    # (f) sensitivity to the thrust law
    a = ax[1, 2]
    a.axhspan(0.5, 2.0, **band)
    for i, r in enumerate(sens):
        if r["P_unstable_band"] is not None:
            lo, hi = r["P_unstable_band"]
            a.plot([i - 0.15, i - 0.15], [lo, hi], color="tab:gray", lw=5, alpha=0.6,
                   label="linear unstable band (Fig. 1)" if i == 0 else None)
        if r["cycle"]:
            a.plot([i + 0.15, i + 0.15], [r["h_min"], r["h_max"]], color="k", lw=3,
                   label="limit cycle height range" if i == 0 else None)
        else:
            a.annotate("trim\nstable", (i, 1.0), ha="center", va="center", fontsize=7)
    names = {p.thrust_speed_slope: n.replace("X113_", "") for n, (p, _, _) in vehicles.items()}
    labels = [f"{r['thrust_speed_slope']:g}" + (f"\n{names[r['thrust_speed_slope']]}"
                                                 if r["thrust_speed_slope"] in names else "")
              for r in sens]
    # The other identified candidates, to the right of the k sweep.
    for j, r in enumerate(rows[len(SLOPES):]):
        i = len(sens) + j
        lo, hi = r["P_unstable_band"]
        a.plot([i - 0.15, i - 0.15], [lo, hi], color="tab:gray", lw=5, alpha=0.6)
        a.plot([i + 0.15, i + 0.15], [r["h_min"], r["h_max"]], color="k", lw=3)
        labels.append(f"{r['thrust_speed_slope']:g}\n" rf"$\mu$={r['mu']:g}" "\n"
                      rf"$i_y$={r['iy_over_c']:g}")
    a.set_xticks(range(len(rows)), labels, fontsize=7.5)
    a.set_xlim(-0.5, len(rows) - 0.5)
    _log_heights(a, "y")
    a.set_xlabel(r"thrust speed slope $k$ in $T/W \propto 1-k(v-v_{ref})$")
    a.set_ylabel(r"$h/\bar c$")
    a.set_title(r"f) band and cycle vs thrust slope $k$ (right: other fits)", fontsize=10)
    a.legend(fontsize=7, loc="lower left")
    who = ", ".join(f"{label(n)} {vehicles[n][2].removeprefix('tab:')}" for n in runs)
    fig.suptitle(f"Fig. 2a: limit cycle from the transition regime (fixed controls): {who}",
                 fontsize=11)
    path = Path(out_dir) / "limitcycle.png"
    save_png(fig, path, dpi=100)
    plt.close(fig)
    return {"file": str(path), **res}
