"""The one transition of the WIG envs: ``initial / step / evaluate / info``, generic.

Written once over the :class:`~wig_gym.physics.backend.Backend` (in the spirit of
Gymnasium's phys2d functional envs and gymnax) on named fields: ``P`` the env's
:class:`~wig_gym.envs.state.EnvParams`, ``S`` its :class:`~wig_gym.envs.state.EnvState`
(views with one attribute per field), the buffers ``(noise, hist, targets)``. The same
code runs

* on Python floats (the reference, and the resets of the single env),
* on NumPy rows over envs (the vector env without a compiler, and its resets),
* traced by ``tools/gen_kernel.py`` into the compiled kernel ``wig_gym/physics/_kernel.c``
  and the straight-line Python step ``wig_gym/physics/_kernel_py.py``, which the single
  and the vector env call per step.

Randomness stays outside: the adapters draw the episode (:meth:`Task.sample`) and the
noise blocks from each env's own generator, exactly as before, and the transition reads
them. One step is: action mapping and saturation, one RK4 step with the held gust input,
the command schedule, the Dryden update from the next noise row, the tail delay, the
discrete gust, the gust input for the next step, and :func:`evaluate` (observation,
reward, termination, task memory and success).
"""

from __future__ import annotations

import math
from typing import Any

# Called through their modules, so that each is the one function a test can perturb.
from wig_gym.physics import dynamics as _dyn
from wig_gym.physics import gusts as _gusts
from wig_gym.physics import marine as _marine
from wig_gym.physics import surface as _surface
from wig_gym.physics import turbulence as _turb
from wig_gym.physics.backend import Backend
from wig_gym.physics.turbulence import N_NOISE

from . import constants as C
from .tasks import Task

_DEG = 180.0 / math.pi
#: Exactly 10.0, so that ``t_s = t / 10`` is exact in info.
STEPS_PER_S = 1.0 / C.DT_S

_O = C.OBS_OFFSET
_K = tuple(1.0 / s for s in C.OBS_SCALE)
# The normalisation below is written out for these constants (zero offsets and unit
# scales skipped: they would cost array passes in the NumPy backend).
if (_O[0], _O[2], _O[3], _O[5], _O[7], _O[9], _K[1], _K[7], _K[9]) != (0.0,) * 6 + (1.0,) * 3:
    raise RuntimeError("update transition.evaluate's observation formulas to OBS_OFFSET and "
                       "OBS_SCALE")  # pragma: no cover


def _clip1(B: Backend, a: Any) -> Any:
    return B.minimum(B.maximum(a, -1.0), 1.0)


def evaluate(B: Backend, P: Any, S: Any, task: Task, da2: Any, stepping: bool
             ) -> tuple[Any, ...]:
    """Observation, reward, termination, task memory and success at the state ``S``.

    Writes the evaluation fields of ``S`` (``reward`` ... ``vertical_speed``) and, when
    ``stepping``, the task memory; at a reset (``stepping=False``) reward, flags and
    success are zero and the memory stays as installed. Returns the ten observation
    components (normalised, not yet clipped to ``OBS_LIMIT``). The airspeed and angle of
    attack are air data (pitot, alpha vane: with the gust input ``S.u_gust``,
    ``S.alpha_gust_wing``); everything else is the inertial motion.
    """
    v, gam, th, q = S.v, S.gamma, S.theta, S.q
    h = P.mu * S.z
    e = h - S.h_ref
    # Contact against the local surface, crests included (flat sea: 0.0, exactly).
    low = _dyn.clearance(B, h, th, P.te_c, P.nose_c, S.sea_stern, S.sea_bow)
    alpha = th - gam + S.air_angle
    va = S.airspeed  # the envelope and the rewards are in airspeed (v in calm air)
    ev = (va - P.v_ref) / P.v_ref
    q_s = q * P.inv_tn
    vs = v * B.sin(gam) * P.vs_c
    contact = low <= 0.0
    stalled = alpha > P.a_stall
    alpha_low = alpha < C.ALPHA_MIN_RAD
    over = va > P.v_hi
    under = va < P.v_lo
    high = h > P.h_max
    attitude = ((B.abs(gam) > C.FLIGHT_PATH_LIMIT_RAD) | (B.abs(th) > C.PITCH_LIMIT_RAD)
                | (B.abs(q_s) > C.PITCH_RATE_LIMIT_RAD_S))
    outside = high | under | over | attitude | alpha_low
    if stepping:
        t = S.t
        term = contact | stalled | outside
        trunc = t >= P.episode_steps
        # The task memory first: a reward term may read this step's memory.
        success = task.progress(B, P, S, e, vs * P.chord, t, term, trunc)
        r = B.where(term, C.TERMINAL_REWARD,
                    task.reward(B, P, S, e, ev, vs * P.chord, da2, S.throttle, low))
        # The first cause listed in constants.END_CAUSES wins.
        cause = B.where(contact, 1.0, B.where(stalled, 2.0, B.where(alpha_low, 3.0, B.where(
            over, 4.0, B.where(under, 5.0, B.where(high, 6.0, B.where(attitude, 7.0, 0.0)))))))
        S.reward = r
        S.terminated = term
        S.truncated = trunc
        S.success = success
        S.end_cause = B.where(term, cause, 0.0)
        # Safety cost (safety-gymnasium's convention): one per unsafe condition.
        S.cost = (B.where(low < C.COST_CLEARANCE_MARGIN_C, 1.0, 0.0)
                  + B.where(alpha > P.a_stall - C.COST_STALL_MARGIN_RAD, 1.0, 0.0)
                  + B.where(outside, 1.0, 0.0))
    else:
        S.reward = 0.0
        S.terminated = False
        S.truncated = False
        S.success = False
        S.end_cause = 0.0
        S.cost = 0.0
    S.contact = contact
    S.stalled = stalled
    S.outside = outside
    S.clearance = low
    S.vertical_speed = vs
    thr, de = S.throttle, S.elevator
    ev_air = (va + S.u_gust - P.v_ref) / P.v_ref
    # obs[1] is a radio altimeter: the height above the local surface under the c.g.
    return (e * _K[0], (h - S.sea_cg) - _O[1], ev_air * _K[2], gam * _K[3], (th - _O[4]) * _K[4],
            q_s * _K[5], (alpha + S.alpha_gust_wing - _O[6]) * _K[6], vs, (thr - _O[8]) * _K[8],
            de * P.inv_lim)


def step(B: Backend, P: Any, S: Any, buffers: tuple[Any, Any, Any], task: Task, table: Any,
         a0: Any, a1: Any, check: Any) -> tuple[Any, ...]:
    """Advance ``S`` by one env step under the action ``(a0, a1)`` (finite numbers; they
    saturate to [-1, 1]; ``a1`` is ignored by one-action tasks); returns the observation
    of :func:`evaluate`. ``check(cond, message)`` is the backend's contract check (a
    non-finite or zero-speed state raises ``ValueError(message)``)."""
    noise, hist, targets = buffers
    a0 = _clip1(B, a0)
    d0 = a0 - S.action0
    thr = 0.5 * (a0 + 1.0)
    if task.action_dim == 2:
        a1 = _clip1(B, a1)
        d1 = a1 - S.action1
        da2 = (d0 * d0 + d1 * d1) * 0.125
        de = a1 * P.elevator_limit
    else:
        da2 = d0 * d0 * 0.25
        # The opt-in pitch damper (damper_kq > 0): the elevator about its trim against the
        # pitch rate, de = de_trim + k_q q (positive elevator: nose down); else it stays.
        lim = P.elevator_limit
        de = B.where(P.damper_kq > 0.0,
                     B.minimum(B.maximum(S.elevator_trim + P.damper_kq * (S.q * P.inv_tn),
                                         -lim), lim), S.elevator)
    y = (S.v, S.gamma, S.theta, S.q, S.z, S.x)
    _dyn.check_state(B, check, y)
    y = _dyn.rk4(B, P, table, y, thr, de, S.alpha_gust_wing, S.alpha_gust_tail, S.u_gust,
                 P.dt_tau, S.sea_avg, S.sea_mid, S.sea_end)
    _dyn.check_result(B, check, y)
    air = _air(B, P, y)
    t = S.t + 1.0
    sea = _surface.surface(B, P, y[5], t * P.dt_tau, y[0], y[1], 0.5 * P.dt_tau)
    h_ref = targets.get(B.minimum(B.floordiv(t, P.seg_steps), P.last_seg))
    # Turbulence for the coming step from the next noise row (zeros, with zero filter
    # coefficients, when it is off: exact +0.0 gusts).
    row = S.noise_row
    base = row * float(N_NOISE)
    e = (noise.get(base), noise.get(base + 1.0), noise.get(base + 2.0), noise.get(base + 3.0))
    s = (S.turb_s0, S.turb_s1, S.turb_s2, S.turb_s3)
    # The marine surface layer's filter depends on the height (tabulated; the nearest
    # grid height's), MIL-F-8785C's does not.
    h_t = P.mu * y[4]
    s0, s1, s2, s3, w, u = B.cond(
        P.turb_marine > 0.5,
        lambda: _turb.dryden_step(B, _marine.coefficients_at(B, P, h_t), *s, *e),
        lambda: _turb.dryden_step(B, P, *s, *e))
    pos = S.hist_pos + 1.0
    pos = B.where(pos >= P.hist_len, pos - P.hist_len, pos)
    hist.set(pos, w)
    wt = _gusts.tail_delay(B, hist.get, pos, P.hist_len, P.lag_m, P.lag_1f, P.lag_f)
    dw, dwt, du = _gusts.discrete_gust(B, P, y[5], P.tail_nd)
    w, wt, u = w + dw, wt + dwt, u + du
    agw, agt, ug = _gusts.gust_input(B, air[1], w, wt, u, P.v_n, P.inv_vn)
    # Store (after the checks: a state that fails them is left as it was).
    S.action0 = a0
    if task.action_dim == 2:
        S.action1 = a1
    S.elevator = de
    S.throttle = thr
    S.v, S.gamma, S.theta, S.q, S.z, S.x = y
    S.t = t
    S.h_ref = h_ref
    S.turb_s0, S.turb_s1, S.turb_s2, S.turb_s3 = s0, s1, s2, s3
    S.noise_row = row + 1.0
    S.hist_pos = pos
    S.gust_w_mps, S.gust_u_mps = w, u
    S.alpha_gust_wing, S.alpha_gust_tail, S.u_gust = agw, agt, ug
    S.wind, S.airspeed, S.air_angle = air[0], air[1], air[4]
    S.sea_cg, S.sea_avg, S.sea_mid, S.sea_end, S.sea_stern, S.sea_bow = sea
    return evaluate(B, P, S, task, da2, True)


def _air(B: Backend, P: Any, y: tuple[Any, ...]) -> tuple[Any, ...]:
    """The mean wind's air data at the state ``y`` (:func:`~wig_gym.physics.dynamics.air_data`)."""
    return _dyn.air_data(B, P, y[0], B.sin(y[1]), B.cos(y[1]), y[4])


def initial(B: Backend, P: Any, S: Any, buffers: tuple[Any, Any, Any], task: Task,
            y: tuple[Any, ...], thr: Any, de: Any) -> tuple[Any, ...]:
    """Install an episode (state ``y``, controls ``thr``, ``de``) in ``S``: the targets
    and the first noise block are already in the buffers, the episode's turbulence and
    gust in ``P``. Returns the observation at reset (:func:`evaluate`)."""
    noise, hist, targets = buffers
    S.v, S.gamma, S.theta, S.q, S.z, S.x = y
    air = _air(B, P, y)
    S.wind, S.airspeed, S.air_angle = air[0], air[1], air[4]
    S.sea_cg, S.sea_avg, S.sea_mid, S.sea_end, S.sea_stern, S.sea_bow = _surface.surface(
        B, P, y[5], 0.0, y[0], y[1], 0.5 * P.dt_tau)
    S.throttle = thr
    S.elevator = de
    S.elevator_trim = de
    S.action0 = 2.0 * thr - 1.0
    S.action1 = de / P.elevator_limit
    S.t = 0.0
    S.h_ref = targets.get(0)
    for f in task.memory_fields:
        setattr(S, f.name, 0.0)
    e = (noise.get(0), noise.get(1), noise.get(2), noise.get(3))
    h_t = P.mu * y[4]
    s0, s1, s2, s3, w, u = B.cond(
        P.turb_marine > 0.5,
        lambda: _turb.dryden_init(B, _marine.coefficients_at(B, P, h_t), *e),
        lambda: _turb.dryden_init(B, P, *e))
    S.turb_s0, S.turb_s1, S.turb_s2, S.turb_s3 = s0, s1, s2, s3
    S.noise_row = 1.0
    hist.fill(w)
    S.hist_pos = 0.0
    wt = _gusts.tail_delay(B, hist.get, 0.0, P.hist_len, P.lag_m, P.lag_1f, P.lag_f)
    dw, dwt, du = _gusts.discrete_gust(B, P, y[5], P.tail_nd)
    w, wt, u = w + dw, wt + dwt, u + du
    S.gust_w_mps, S.gust_u_mps = w, u
    S.alpha_gust_wing, S.alpha_gust_tail, S.u_gust = _gusts.gust_input(B, air[1], w, wt, u,
                                                                       P.v_n, P.inv_vn)
    return evaluate(B, P, S, task, 0.0, False)


def info(B: Backend, P: Any, S: Any, task: Task) -> dict[str, Any]:
    """The info entries of the state ``S``, in physical units (generic)."""
    chord = P.chord
    h = S.z * P.mu
    h_ref = S.h_ref
    gam, th = S.gamma, S.theta
    out = {
        "t_s": S.t / STEPS_PER_S,
        "downrange_m": S.x * P.s_n,
        "height_m": h * chord,
        "target_height_m": h_ref * chord,
        "height_error_m": (h - h_ref) * chord,
        "clearance_m": S.clearance * chord,
        "speed_mps": S.v * P.v_n,
        "airspeed_mps": S.airspeed * P.v_n,
        "wind_mps": S.wind * P.v_n,
        "surface_elevation_m": S.sea_cg * chord,
        "height_above_surface_m": (h - S.sea_cg) * chord,
        "flight_path_deg": gam * _DEG,
        "pitch_deg": th * _DEG,
        "alpha_deg": (th - gam + S.air_angle) * _DEG,
        "pitch_rate_dps": S.q * P.deg_tn,
        "vertical_speed_mps": S.vertical_speed * chord,
        "throttle": S.throttle,
        "elevator_deg": S.elevator * _DEG,
        "gust_w_mps": S.gust_w_mps,
        "gust_u_mps": S.gust_u_mps,
        "surface_contact": S.contact > 0.5,
        "stalled": S.stalled > 0.5,
        "envelope_exceeded": S.outside > 0.5,
        "success": S.success > 0.5,
        "cost": S.cost,
        "end_cause": S.end_cause,
    }
    out.update(task.memory_info(S))
    return out


def terminated_reason(S: Any) -> str | None:
    """Why the episode ended (for rendering), or None."""
    if not S.terminated > 0.5:
        return None
    if S.contact > 0.5:
        return "surface contact"
    return "stall" if S.stalled > 0.5 else "left the flight envelope"
