"""Gain-scheduled LQG design (LQR + steady-state Kalman filter with the gust model) from
wig-gym's own linearisation and Dryden filter (no environment needed).

Plant: the nonlinear model linearised at level trim, ``x = (v, gamma, theta, q, z)``
(nondimensional, per tau), with the gust input ``g = (alpha_gust_wing, alpha_gust_tail,
u_gust)`` entering through ``G = d f/d g`` (the equations of :mod:`wig_gym.physics.dynamics`),
augmented with

* the integral of the height error ``xi' = h/c - h_ref/c = mu z - h_ref/c`` (zero
  steady-state error);
* the envs' Dryden turbulence model of the *design turbulence* (:class:`DesignTurbulence`,
  :func:`design_turbulence`: the conditions the controller is built for), in the envs'
  layout (:func:`wig_gym.physics.turbulence.filter_coefficients`): filter state ``s = (s0,
  s1, s2 = w, s3)``, ``s <- Phi s + F e``, ``u = c_u3 s3`` (m/s); ``alpha_gust_wing = w /
  V``, ``u_gust = u / v_n``;
* the tail's delay line ``d_j = w[k - j]``, ``j = 1 .. m + 1`` (``alpha_gust_tail = ((1 -
  f) w[k - m] + f w[k - m - 1]) / V``, :func:`wig_gym.physics.gusts.tail_lag`).

The gust input is held over a step (as the envs do), so the plant is discretised by ZOH
(matrix exponential) at the env step with ``(u, g)`` as held inputs.

**LQR** on the augmented state ``(x, xi, s, d)``: a discrete LQR (``solve_discrete_are``)
with Bryson's rule weights, ``Q_ii = 1/x_i,max^2``, ``R_jj = 1/u_j,max^2``, maxima in
:data:`BRYSON_MAX` (acceptable excursions), times the multipliers of :data:`WEIGHT_KEYS`
on five diagonal blocks (speed, attitude, height, height integral, throttle; 1 = Bryson's
rule, the default; ``python -m agents.tune`` tunes them on the task's return), and no
weight on the gust states (they are not controllable; the Riccati solution still gives
them the optimal gust feed-forward gains).

**Kalman filter** (steady state, ``solve_discrete_are`` on the dual) estimating ``(x, s)``
from the measurements the observation gives, ``y = (v + u_gust, gamma, theta, q, h/c,
w)``: pitot airspeed, the inertial attitude, rate and height, and the vane's gust angle
times airspeed (``w = (alpha_vane - theta + gamma) V_air``). Process noise: the Dryden
filter's own ``Q_d = F F^T`` on ``s`` (the design turbulence) plus
:data:`MODEL_NOISE_FRACTION` of Bryson's maxima on the plant states; measurement noise
:data:`SENSOR_NOISE_PHYS`. The inertial speed is the
one plant state nothing measures: the filter separates it from the headwind gust by the
model (the speed follows the modelled accelerations; the gust has the Dryden statistics).

Closed-loop check: :func:`closed_loop_matrix` is the linear plant + gust model +
estimator + controller (every state, the estimator's included); its eigenvalues are in
``LQRSchedule.closed_loop_eigs``.

**Speed**: the design is made at level trims at ``speed_ratio * v_ref``
(:func:`trim_at_speed`); :class:`SpeedSchedule` holds the schedules at ``v_ref`` (where
episodes start) and at the cruise ratio the controller flies (a tuned entry of
``agents/pid_gains.json``, :data:`DEFAULT_SPEED_RATIO` where the entry has none),
:func:`schedule_cached` builds them once per (vehicle, step, ratio, turbulence, weights).

Rice's formula on the linear closed loop (:func:`expected_contacts`) is kept as an
analysis tool only: no controller's speed comes from it. (It chose the earlier
"gust-penetration speed", 1.25 ``v_ref``, as the lowest speed with at most 1e-3 expected
contacts per episode at 0.6 c; it expects about 1e-4 there, and 2.4 % of the episodes
measured had one: it does not predict the nonlinear episodes.)
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property, lru_cache

import numpy as np
from scipy.linalg import expm, solve_discrete_are
from scipy.optimize import root

from wig_gym.envs.conditions import LADDER, Conditions, episode_conditions
from wig_gym.physics import DEFAULT_DT_SECONDS, X113, VehicleParams, get_model, linearize, trim
from wig_gym.physics import dynamics as _dyn
from wig_gym.physics.backend import FLOAT
from wig_gym.physics.gusts import tail_lag
from wig_gym.physics.marine import marine_filter
from wig_gym.physics.trim import Trim
from wig_gym.physics.turbulence import (
    LEVELS,
    DrydenDiscrete,
    TurbulenceCoefficients,
    filter_coefficients,
    span_m,
    turbulence_filter,
)

#: Acceptable excursions for Bryson's rule: state (v, gamma, theta, q, h/c, int h/c dtau)
#: and inputs (throttle, elevator rad). Height terms are in chords (converted to z inside).
BRYSON_MAX: dict[str, float] = {
    "v": 0.05,  # 5 % of v_n in speed
    "gamma": math.radians(3.0),
    "theta": math.radians(5.0),
    "q": 0.5,  # per tau: ~12 deg/s
    "h": 0.05,  # chords
    "int_h": 0.05 * 5.0,  # chords * tau
    "throttle": 0.3,
    "elevator": math.radians(5.0),
}

#: Height (chords) at which the design turbulence's Dryden parameters are taken where they
#: depend on height (the marine surface layer: ``L_w = 0.7 z``, ``L_u`` and the span
#: filter grow with it): 1 c, the middle of the tasks' target heights.
DESIGN_HEIGHT_C = 1.0
#: The floor of the design turbulence: conditions without turbulence (``gust_level``
#: ``"none"``, or a marine rung without wind) are designed for the marine turbulence of
#: this 10 m wind (m/s; Beaufort 1, light air: sigma_w 0.03 m/s, sigma_u 0.06 m/s at 1 c),
#: so that the Kalman filter keeps a well-posed gust model (a zero-intensity model would
#: freeze the gust estimates).
DESIGN_FLOOR_U10_MPS = 1.0
#: The cruise speed (over ``v_ref``) flown where a gains entry has none: the ratio the
#: committed gains were tuned at (the earlier gust-penetration rule's 1.25 for X113).
DEFAULT_SPEED_RATIO = 1.25
#: The LQR's weight multipliers (on Bryson's rule, :data:`BRYSON_MAX`), in this order:
#: ``Q`` of the speed, of the attitude block (gamma, theta, q), of the height, of the
#: height-error integral, and ``R`` of the throttle (``R`` of the elevator stays 1: only
#: the ratios matter).
WEIGHT_KEYS: tuple[str, ...] = ("q_v", "q_attitude", "q_h", "q_int", "r_throttle")
#: Bryson's rule itself (every multiplier 1): the weights where a gains entry has none.
BRYSON_WEIGHTS: tuple[float, ...] = (1.0,) * len(WEIGHT_KEYS)


@dataclass(frozen=True)
class DesignTurbulence:
    """The turbulence a controller is told about (its Kalman filter's gust model and
    gust feed-forward, the PID's complementary-filter time constant).

    ``model``: ``"marine"`` (the neutral marine surface layer of the 10 m wind
    ``u10_mps``, :func:`wig_gym.physics.marine.marine_filter` at ``height_c`` chords, with
    the envs' span filter) or ``"mil-f-8785c"`` (the envs' MIL-F-8785C filter of the rung
    ``level``, :func:`wig_gym.physics.turbulence.turbulence_filter`: 10 ft scales, no height
    dependence). ``level`` is the rung the conditions came from (for the record with the
    marine model); ``floor`` marks the stand-in for conditions without turbulence
    (:data:`DESIGN_FLOOR_U10_MPS`). Build one with :func:`design_turbulence`.
    """

    model: str
    u10_mps: float = 0.0
    level: str = "none"
    height_c: float = DESIGN_HEIGHT_C
    floor: bool = False

    def __post_init__(self) -> None:
        if self.model not in ("marine", "mil-f-8785c"):
            raise ValueError(f"model must be 'marine' or 'mil-f-8785c', got {self.model!r}")
        if self.model == "marine" and not self.u10_mps > 0.0:
            raise ValueError("the marine design turbulence needs u10_mps > 0")
        if self.model == "mil-f-8785c" and self.level not in LEVELS[1:]:
            raise ValueError(f"the MIL-F-8785C design turbulence needs a level of "
                             f"{LEVELS[1:]}, got {self.level!r}")

    def filter(self, params: VehicleParams = X113,
               dt_s: float = DEFAULT_DT_SECONDS) -> DrydenDiscrete:
        """The Dryden filter the design uses (the envs' own, at the design height)."""
        return _design_filter(self, params, dt_s)

    def describe(self) -> dict[str, object]:
        """A plain record of what the controller is told (for files and logs)."""
        if self.model == "marine":
            return {"turbulence_model": "marine", "u10_mps": self.u10_mps,
                    "design_height_c": self.height_c, "from_level": self.level,
                    "floor": self.floor}
        return {"turbulence_model": "mil-f-8785c", "level": self.level,
                "floor": self.floor}


@lru_cache(maxsize=64)
def _design_filter(t: DesignTurbulence, params: VehicleParams, dt_s: float) -> DrydenDiscrete:
    if t.model == "mil-f-8785c":
        return turbulence_filter(params, t.level, dt_s)
    return marine_filter(float(t.u10_mps), t.height_c * params.chord,
                         params.v_ref * params.v_n, dt_s, span_m(params))


def _floor(level: str, height_c: float) -> DesignTurbulence:
    return DesignTurbulence("marine", DESIGN_FLOOR_U10_MPS, level, height_c, floor=True)


def design_conditions(spec: object = None) -> tuple[str, Conditions]:
    """``(gust_level, Conditions)`` of a design-conditions ``spec`` in the forms
    :func:`design_turbulence` takes (all but a :class:`DesignTurbulence`)."""
    if spec is None:
        spec = "moderate"
    if isinstance(spec, str):
        if spec not in LADDER:
            raise ValueError(f"design conditions: a rung must be one of {list(LADDER)}, "
                             f"got {spec!r}")
        return spec, episode_conditions(spec, {})
    if isinstance(spec, tuple) and len(spec) == 2 and isinstance(spec[1], Conditions):
        return spec
    if isinstance(spec, dict) or hasattr(spec, "items"):
        values = dict(spec.items())  # type: ignore[attr-defined]
        level = values.pop("gust_level", None) or "moderate"
        if level not in LADDER:
            raise ValueError(f"design conditions: gust_level must be one of {list(LADDER)}, "
                             f"got {level!r}")
        return level, episode_conditions(level, values, "design conditions: ")
    raise ValueError("design conditions must be a DesignTurbulence, a rung name, a "
                     f"mapping of env keywords or (level, Conditions), got {spec!r}")


def design_turbulence(spec: object = None, height_c: float = DESIGN_HEIGHT_C
                      ) -> DesignTurbulence:
    """The :class:`DesignTurbulence` of ``spec``:

    * a :class:`DesignTurbulence`: itself;
    * ``None``: the default env's default conditions (WIGHeight-v0 at its rung
      ``"moderate"``: marine turbulence of the Beaufort 4 wind, 6.7 m/s);
    * a rung name of :data:`wig_gym.envs.conditions.LADDER` (``"light"``, ...): the
      conditions of that rung (marine turbulence of its wind);
    * a mapping of env keywords, ``{"gust_level": ..., **condition keys}`` (as passed to
      ``gymnasium.make``; e.g. ``{"gust_level": "moderate", **LEGACY_0_1}`` for
      MIL-F-8785C moderate; without ``gust_level``: ``"moderate"``);
    * a pair ``(level, Conditions)`` (what :meth:`Controller.from_env` reads off an env's
      engine).

    The marine model gives its Dryden parameters at ``height_c`` chords; MIL-F-8785C's
    are the envs' (10 ft scales); conditions without turbulence (``gust_level`` ``"none"``
    or no wind with the marine model) give the floor (:data:`DESIGN_FLOOR_U10_MPS`).
    """
    if isinstance(spec, DesignTurbulence):
        return spec
    level, cond = design_conditions(spec)
    if level == "none":  # the envs draw no turbulence noise at this rung
        return _floor(level, height_c)
    if cond.turbulence_model == "mil-f-8785c":
        return DesignTurbulence("mil-f-8785c", 0.0, level, height_c)
    u10 = float(cond.u10_mps)
    if u10 <= 0.0:
        return _floor(level, height_c)
    return DesignTurbulence("marine", u10, level, height_c)


#: The design turbulence of the constructors without an env (:func:`design_turbulence`
#: of None: WIGHeight-v0's default conditions).
DEFAULT_DESIGN_TURBULENCE = design_turbulence(None)
#: wig-gym 0.1's design (MIL-F-8785C moderate, whatever the conditions): for comparison.
LEGACY_DESIGN_TURBULENCE = DesignTurbulence("mil-f-8785c", 0.0, "moderate")

#: Measurement noise (standard deviations) of y = (v + u_gust, gamma, theta, q, h/c, w):
#: representative sensor accuracies (pitot 0.05 m/s, attitude 0.05 deg, rate 0.1 deg/s,
#: radar altimeter 1 cm, vane-derived gust 0.05 deg x V), converted to model units.
SENSOR_NOISE_PHYS: dict[str, float] = {
    "airspeed_mps": 0.05,
    "gamma_deg": 0.05,
    "theta_deg": 0.05,
    "q_dps": 0.1,
    "h_m": 0.01,
    "w_deg": 0.05,
}

#: Process noise on the plant states per step (standard deviations, model units): what
#: the linear model does not explain (nonlinearity, the trim schedule), taken as 1 % of
#: Bryson's maxima per step for (v, gamma, theta, q, h).
MODEL_NOISE_FRACTION = 0.01

#: Scheduling heights (chords): geometric from 0.08 to 4 c.
SCHEDULE_HEIGHTS: np.ndarray = np.geomspace(0.08, 4.0, 25)

#: Plant state dimension, integral, turbulence filter states.
N_X, N_S = 5, 4


def trim_at_speed(h_over_c: float, params: VehicleParams = X113,
                  speed_ratio: float = 1.0) -> Trim:
    """Level trim at ``h_over_c`` flying ``speed_ratio * v_ref`` (front side of the drag
    curve): by continuation in the lift coefficient from the reference trim."""
    t = trim(h_over_c, params)
    if speed_ratio == 1.0:
        return t
    rhs = get_model(params).rhs_scalar
    z = t.h_over_c / params.mu
    x = np.array([t.alpha, t.elevator, t.throttle])
    for r in np.linspace(1.0, speed_ratio, 9)[1:]:
        v = t.v * r

        def residual(x: np.ndarray, v: float = v) -> list[float]:
            d = rhs((v, 0.0, x[0], 0.0, z), (x[2], x[1]))
            return [d[0], d[1], d[3]]

        sol = root(residual, x, method="hybr")
        if not sol.success or max(abs(e) for e in residual(sol.x)) > 1e-9:
            raise ValueError(f"no trim at h/c = {h_over_c:g}, v = {v:g}: {sol.message}")
        x = sol.x
    alpha, elevator, thr = (float(e) for e in x)
    if not (0.0 <= thr <= 1.0 and abs(elevator) <= params.elevator_limit):
        raise ValueError(f"trim at h/c = {h_over_c:g}, {speed_ratio:g} v_ref outside the "
                         "control limits")
    thrust = thr * params.thrust_max * _dyn.thrust_factor(FLOAT, v, params.thrust_speed_slope,
                                                          params.v_ref)
    return Trim(h_over_c=t.h_over_c, gamma=0.0, alpha=alpha, elevator=elevator,
                thrust=thrust, throttle=thr, v=v, params=params)


@dataclass(frozen=True)
class GustModel:
    """The design turbulence model at the env step (physical m/s states), in the envs'
    four-slot layout (``w = s2``, ``u = cu3 s3``; :func:`wig_gym.physics.turbulence.
    dryden_step`)."""

    phi: np.ndarray  # (4, 4)
    qd: np.ndarray  # (4, 4) = F F^T
    cu3: float  # u = cu3 * s3 (m/s)
    lag_m: int
    lag_f: float
    p: np.ndarray  # (4, 4) stationary covariance of s
    coefficients: TurbulenceCoefficients  # the same filter by name (dryden_step)
    length_u_m: float  # the u scale length (m), for the PID's complementary filter
    turbulence: DesignTurbulence

    @property
    def n_delay(self) -> int:
        """Length of the tail-delay line in steps (``lag_m + 1``)."""
        return self.lag_m + 1


def gust_model(params: VehicleParams = X113, turbulence: object = None,
               dt_seconds: float = DEFAULT_DT_SECONDS) -> GustModel:
    """The design turbulence's discrete Dryden model and tail delay for the LQG
    (``turbulence``: anything :func:`design_turbulence` takes; None: its default).
    """
    return _gust_model(params, design_turbulence(turbulence), float(dt_seconds))


@lru_cache(maxsize=64)
def _gust_model(params: VehicleParams, t: DesignTurbulence, dt_seconds: float) -> GustModel:
    d = t.filter(params, dt_seconds)
    c = filter_coefficients(d)
    phi = np.array([[c.p00, c.p01, 0.0, 0.0], [c.p10, c.p11, 0.0, 0.0],
                    [c.p20, c.p21, c.p22, 0.0], [0.0, 0.0, 0.0, c.p33]])
    f = np.array([[c.f00, 0.0, 0.0, 0.0], [c.f10, c.f11, 0.0, 0.0],
                  [c.f20, c.f21, c.f22, 0.0], [0.0, 0.0, 0.0, c.f33]])
    cp = np.array([[c.cp00, 0.0, 0.0, 0.0], [c.cp10, c.cp11, 0.0, 0.0],
                   [c.cp20, c.cp21, c.cp22, 0.0], [0.0, 0.0, 0.0, c.cp33]])
    m, lf = tail_lag(params, dt_seconds)
    return GustModel(phi=phi, qd=f @ f.T, cu3=float(c.cu3), lag_m=m, lag_f=lf,
                     p=cp @ cp.T, coefficients=c, length_u_m=float(d.scales.length_u),
                     turbulence=t)


def gust_matrix(t) -> np.ndarray:
    """``G = d f / d (alpha_gust_wing, alpha_gust_tail, u_gust)`` (5x3) at trim ``t``
    (central differences of the model's right-hand side; it is smooth there)."""
    model = get_model(t.params)
    x0 = np.append(np.array(t.state[:5]), 0.0)
    u0 = np.array(t.control)
    eps = 1e-6
    g = np.zeros((5, 3))
    for j in range(3):
        dg = np.zeros((2, 3))
        dg[0, j], dg[1, j] = eps, -eps
        d = model.rhs_batch(np.vstack([x0, x0]), np.vstack([u0, u0]), dg)
        g[:, j] = (d[0, :5] - d[1, :5]) / (2 * eps)
    return g


@dataclass(frozen=True)
class Discrete:
    """The augmented discrete model at one height (see the module docstring)."""

    a: np.ndarray  # (n, n) on (x, xi, s, d)
    b: np.ndarray  # (n, 2)
    c: np.ndarray  # (6, 9) measurement of (x, s)
    qn: np.ndarray  # (9, 9) process noise of (x, s)
    rn: np.ndarray  # (6, 6) measurement noise
    gm: GustModel


def discretise(h_over_c: float, params: VehicleParams = X113,
               dt_seconds: float = DEFAULT_DT_SECONDS, turbulence: object = None,
               speed_ratio: float = 1.0):
    """``(trim, Discrete)`` at ``h_over_c``, level flight at ``speed_ratio * v_ref``, with
    the gust model of ``turbulence`` (:func:`design_turbulence`)."""
    t = trim_at_speed(h_over_c, params, speed_ratio)
    a, b = linearize(t)
    g = gust_matrix(t)
    gm = gust_model(params, turbulence, dt_seconds)
    nd = gm.n_delay
    # Continuous (x, xi) with held (u, g): ZOH by the matrix exponential.
    nc = N_X + 1
    m = np.zeros((nc + 5, nc + 5))
    m[:N_X, :N_X] = a
    m[N_X, 4] = params.mu
    m[:N_X, nc:nc + 2] = b
    m[:N_X, nc + 2:] = g
    dt = dt_seconds / params.t_n
    e = expm(m * dt)
    ad, bd, gd = e[:nc, :nc], e[:nc, nc:nc + 2], e[:nc, nc + 2:]
    # Gust input as a linear function of (s, d): agw = s2 / V, agt from the delay line.
    va = t.v * params.v_n
    n = nc + N_S + nd
    mg = np.zeros((3, N_S + nd))  # rows agw, agt, ug over (s, d)
    mg[0, 2] = 1.0 / va
    hist = np.zeros(nd + 1)  # weights on (w[k], w[k-1], ..., w[k-m-1])
    hist[gm.lag_m] += 1.0 - gm.lag_f
    hist[gm.lag_m + 1] += gm.lag_f
    mg[1, 2] = hist[0] / va
    mg[1, N_S:] = hist[1:] / va
    mg[2, 3] = gm.cu3 / params.v_n
    aa = np.zeros((n, n))
    aa[:nc, :nc] = ad
    aa[:nc, nc:] = gd @ mg
    aa[nc:nc + N_S, nc:nc + N_S] = gm.phi
    aa[nc + N_S, nc + 2] = 1.0  # d1 <- w
    for j in range(1, nd):
        aa[nc + N_S + j, nc + N_S + j - 1] = 1.0
    ba = np.zeros((n, 2))
    ba[:nc] = bd
    # Measurements of (x, s): v + u/v_n, gamma, theta, q, h/c, w.
    c = np.zeros((6, N_X + N_S))
    c[0, 0], c[0, N_X + 3] = 1.0, gm.cu3 / params.v_n
    c[1, 1] = c[2, 2] = c[3, 3] = 1.0
    c[4, 4] = params.mu
    c[5, N_X + 2] = 1.0
    sn = SENSOR_NOISE_PHYS
    deg = math.pi / 180.0
    r_sd = np.array([sn["airspeed_mps"] / params.v_n, sn["gamma_deg"] * deg,
                     sn["theta_deg"] * deg, sn["q_dps"] * deg * params.t_n,
                     sn["h_m"] / params.chord, sn["w_deg"] * deg * va])
    bm = BRYSON_MAX
    q_sd = MODEL_NOISE_FRACTION * np.array([bm["v"], bm["gamma"], bm["theta"], bm["q"],
                                            bm["h"] / params.mu])
    qn = np.zeros((N_X + N_S, N_X + N_S))
    qn[:N_X, :N_X] = np.diag(q_sd**2)
    qn[N_X:, N_X:] = gm.qd
    return t, Discrete(a=aa, b=ba, c=c, qn=qn, rn=np.diag(r_sd**2), gm=gm)


def lqr_weights(params: VehicleParams, n: int,
                weights: tuple[float, ...] | None = None) -> tuple[np.ndarray, np.ndarray]:
    """``(Q, R)`` on the augmented state of size ``n``: Bryson's rule times the
    multipliers ``weights`` (in the order of :data:`WEIGHT_KEYS`; None: all 1)."""
    w = BRYSON_WEIGHTS if weights is None else tuple(float(x) for x in weights)
    if len(w) != len(WEIGHT_KEYS) or not all(math.isfinite(x) and x > 0.0 for x in w):
        raise ValueError(f"weights must be {len(WEIGHT_KEYS)} positive multipliers "
                         f"{WEIGHT_KEYS}, got {weights!r}")
    q_v, q_att, q_h, q_int, r_thr = w
    b = BRYSON_MAX
    xmax = np.array([b["v"], b["gamma"], b["theta"], b["q"], b["h"] / params.mu, b["int_h"]])
    mult = np.array([q_v, q_att, q_att, q_att, q_h, q_int])
    q = np.zeros((n, n))
    q[:6, :6] = np.diag(mult / xmax**2)
    umax = np.array([b["throttle"], b["elevator"]])
    return q, np.diag(np.array([r_thr, 1.0]) / umax**2)


def estimator_model(dm: Discrete) -> tuple[np.ndarray, np.ndarray]:
    """``(A_e, B_d)``: the estimated states' ``(x, s)`` transition and the (known) delay
    line's entry into it."""
    idx, known = _split(dm.a.shape[0])
    return dm.a[np.ix_(idx, idx)], dm.a[np.ix_(idx, known)]


def _split(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Indices of the estimated ``(x, s)`` and of the known rest (``xi``, delay line,
    last controls) in the augmented state."""
    nc = N_X + 1
    idx = np.r_[0:N_X, nc:nc + N_S]
    return idx, np.setdiff1d(np.arange(n), idx)


def kalman_gain(dm: Discrete) -> np.ndarray:
    """Steady-state (current-estimate) Kalman gain ``L`` (9x6): ``x_hat = x_pred + L (y -
    C x_pred)``."""
    ae, _ = estimator_model(dm)
    p = solve_discrete_are(ae.T, dm.c.T, dm.qn, dm.rn)  # a-priori covariance
    return p @ dm.c.T @ np.linalg.inv(dm.c @ p @ dm.c.T + dm.rn)


def closed_loop_matrix(dm: Discrete, k: np.ndarray, lg: np.ndarray) -> np.ndarray:
    """Linear closed loop: true state ``X = (x, xi, s, d)`` and the estimator's ``(x_hat,
    s_hat)``, with the current-estimator update and ``u = -K (x_hat, xi, s_hat, d)``."""
    n = dm.a.shape[0]
    idx, known = _split(n)
    ne = len(idx)
    ae, ak_ = estimator_model(dm)
    ak = dm.a
    b = dm.b
    # u = -K_known X - K_est xhat, with K_est the columns of idx.
    k_est = k[:, idx]
    k_known = k.copy()
    k_known[:, idx] = 0.0
    big = np.zeros((n + ne, n + ne))
    # X+ = A X + B u
    big[:n, :n] = ak - b @ k_known
    big[:n, n:] = -b @ k_est
    # xhat+ = (I - L C)(A_e xhat + A_k X_known + B_e u) + L C (X+)_est
    be = b[idx]
    i_lc = np.eye(ne) - lg @ dm.c
    sel = np.zeros((ne, n))
    sel[np.arange(ne), idx] = 1.0
    dsel = np.zeros((len(known), n))
    dsel[np.arange(len(known)), known] = 1.0
    ad_ = ak_
    pred_x = i_lc @ (ad_ @ dsel - be @ k_known)  # from X (delay line, known gains)
    pred_h = i_lc @ (ae - be @ k_est)  # from xhat
    meas = lg @ dm.c @ sel  # L C X+
    big[n:, :n] = pred_x + meas @ big[:n, :n]
    big[n:, n:] = pred_h + meas @ big[:n, n:]
    return big


@lru_cache(maxsize=2048)
def _plant(h_over_c: float, params: VehicleParams, dt_seconds: float, t: DesignTurbulence,
           speed_ratio: float):
    """``(trim, Discrete, Kalman gain)`` at one design point (cached: the estimator does
    not depend on the LQR's weights, so a weight change redoes only the regulator)."""
    tr, dm = discretise(h_over_c, params, dt_seconds, t, speed_ratio)
    return tr, dm, kalman_gain(dm)


def design_point(h_over_c: float, params: VehicleParams = X113,
                 dt_seconds: float = DEFAULT_DT_SECONDS, turbulence: object = None,
                 speed_ratio: float = 1.0, weights: tuple[float, ...] | None = None):
    """LQG at one height: ``(K, x_trim, u_trim, closed-loop eigenvalues, L)``.

    ``K`` (2 x n) acts on ``(x - x_trim, xi, s, d)``; ``L`` (9x6) is the Kalman gain of
    the ``turbulence`` (:func:`design_turbulence`) gust model; the eigenvalues are those
    of :func:`closed_loop_matrix`; ``weights`` as :func:`lqr_weights`.
    """
    t, dm, lg = _plant(float(h_over_c), params, float(dt_seconds),
                       design_turbulence(turbulence), float(speed_ratio))
    q, r = lqr_weights(params, dm.a.shape[0], weights)
    p = solve_discrete_are(dm.a, dm.b, q, r)
    k = np.linalg.solve(r + dm.b.T @ p @ dm.b, dm.b.T @ p @ dm.a)
    eig = np.linalg.eigvals(closed_loop_matrix(dm, k, lg))
    return k, np.array(t.state[:5]), np.array(t.control), eig, lg


@dataclass(frozen=True)
class LQRSchedule:
    """Gains ``K[i]`` (2 x n), Kalman gains ``L[i]`` and trims at ``heights[i]``;
    ``u = u_trim - K (x - x_trim, xi, s, d)``."""

    heights: np.ndarray
    gains: np.ndarray  # (n_h, 2, n)
    x_trim: np.ndarray  # (n_h, 5)
    u_trim: np.ndarray  # (n_h, 2)
    closed_loop_eigs: np.ndarray  # (n_h, n + 9) discrete-time eigenvalues
    kalman: np.ndarray  # (n_h, 9, 6)
    dt_tau: float
    gust: GustModel

    def weights(self, h_over_c: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Interpolation indices ``j`` and weights ``w`` (linear in log height)."""
        lx = self.log_heights
        lh = np.log(np.minimum(np.maximum(h_over_c, self.heights[0]), self.heights[-1]))
        j = np.minimum(np.maximum(np.searchsorted(lx, lh) - 1, 0), len(lx) - 2)
        return j, (lh - lx[j]) / (lx[j + 1] - lx[j])

    @cached_property
    def log_heights(self) -> np.ndarray:
        """The scheduling heights' natural logarithms (the gains interpolate in log height)."""
        return np.log(self.heights)

    def at(self, h_over_c: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Gain, trim state and trim control linearly interpolated in log height."""
        j, w = self.weights(np.array([h_over_c]))
        j, w = int(j[0]), float(w[0])
        mix = lambda a: (1 - w) * a[j] + w * a[j + 1]  # noqa: E731
        return mix(self.gains), mix(self.x_trim), mix(self.u_trim)

    def batch(self, name: str, h_over_c: np.ndarray) -> np.ndarray:
        """``name`` (a field) interpolated at every height of ``h_over_c`` (N,)."""
        a = getattr(self, name)
        j, w = self.weights(np.asarray(h_over_c, dtype=float))
        w = w.reshape((-1,) + (1,) * (a.ndim - 1))
        return (1 - w) * a[j] + w * a[j + 1]


def design_schedule(params: VehicleParams = X113, heights: np.ndarray = SCHEDULE_HEIGHTS,
                    dt_seconds: float = DEFAULT_DT_SECONDS, turbulence: object = None,
                    speed_ratio: float = 1.0,
                    weights: tuple[float, ...] | None = None) -> LQRSchedule:
    """Design the gain schedule over ``heights`` (chords) at ``speed_ratio * v_ref`` for
    the design turbulence ``turbulence`` (:func:`design_turbulence`) with the LQR
    ``weights`` (:func:`lqr_weights`)."""
    turbulence = design_turbulence(turbulence)
    rows = [design_point(float(h), params, dt_seconds, turbulence, speed_ratio, weights)
            for h in heights]
    return LQRSchedule(heights=np.asarray(heights, dtype=float),
                       gains=np.array([r[0] for r in rows]),
                       x_trim=np.array([r[1] for r in rows]),
                       u_trim=np.array([r[2] for r in rows]),
                       closed_loop_eigs=np.array([r[3] for r in rows]),
                       kalman=np.array([r[4] for r in rows]),
                       dt_tau=dt_seconds / params.t_n,
                       gust=gust_model(params, turbulence, dt_seconds))


def closed_loop_covariance(dm: Discrete, k: np.ndarray, lg: np.ndarray) -> tuple[np.ndarray,
                                                                                np.ndarray]:
    """``(A_cl, P)``: the closed loop of :func:`closed_loop_matrix` driven by the design
    turbulence's noise (the env's sensors are exact: no measurement noise), and its
    stationary covariance."""
    from scipy.linalg import solve_discrete_lyapunov

    a = closed_loop_matrix(dm, k, lg)
    n = dm.a.shape[0]
    idx, _ = _split(n)
    e = np.zeros((n, N_S))
    e[N_X + 1:N_X + 1 + N_S] = np.linalg.cholesky(dm.qn[N_X:, N_X:])
    sel = np.zeros((len(idx), n))
    sel[np.arange(len(idx)), idx] = 1.0
    bn = np.vstack([e, lg @ dm.c @ sel @ e])
    return a, solve_discrete_lyapunov(a, bn @ bn.T)


def expected_contacts(h_over_c: float, params: VehicleParams = X113,
                      dt_seconds: float = DEFAULT_DT_SECONDS, turbulence: object = None,
                      speed_ratio: float = 1.0, duration_s: float = 60.0,
                      nose_c: float | None = None,
                      weights: tuple[float, ...] | None = None) -> float:
    """Rice's formula on the linear closed loop: the expected number of times in
    ``duration_s`` that the trailing edge or the bow (the craft's lowest points) goes
    down through the surface, holding ``h_over_c`` in the design turbulence.

    An analysis tool only (no controller's speed or gain comes from it): the linear
    Gaussian prediction is far too optimistic about the nonlinear episodes' tails
    (about 1e-4 contacts per episode predicted at 1.25 ``v_ref`` and 0.6 c in
    MIL-F-8785C moderate turbulence, against 2.4 % of the episodes measured).
    """
    from wig_gym.envs.constants import NOSE_AHEAD_OF_CG_OVER_C

    nose = NOSE_AHEAD_OF_CG_OVER_C if nose_c is None else nose_c
    t, dm = discretise(h_over_c, params, dt_seconds, turbulence, speed_ratio)
    k, _, _, _, lg = design_point(h_over_c, params, dt_seconds, turbulence, speed_ratio,
                                  weights)
    a, p = closed_loop_covariance(dm, k, lg)
    total = 0.0
    points = _dyn.lowest_points(FLOAT, h_over_c, t.theta, params.cg_to_trailing_edge_over_c,
                                nose)
    for arm, clearance in zip((-params.cg_to_trailing_edge_over_c, nose), points, strict=True):
        c = np.zeros(a.shape[0])
        c[4], c[2] = params.mu, arm * math.cos(t.theta)  # d(height of the point)
        var = float(c @ p @ c)
        var_rate = 2.0 * (var - float(c @ a @ p @ c)) / dt_seconds**2
        rate = math.sqrt(var_rate / var) / (2.0 * math.pi) * math.exp(-clearance**2 / (2 * var))
        total += rate * duration_s
    return total


@dataclass(frozen=True)
class SpeedSchedule:
    """LQG schedules at ``v_ref`` (where episodes start trimmed) and at the cruise speed
    flown; quantities blend linearly in the speed command between them."""

    ratios: tuple[float, float]
    schedules: tuple[LQRSchedule, LQRSchedule]

    @property
    def gust(self) -> GustModel:
        """The gust model the schedules share (that of the first)."""
        return self.schedules[0].gust

    @property
    def dt_tau(self) -> float:
        """The design step in the note's time unit tau (that of the first schedule)."""
        return self.schedules[0].dt_tau

    def blend(self, speed_ratio: np.ndarray) -> np.ndarray:
        """Weight of the fast schedule at ``speed_ratio`` (airspeed over ``v_ref``): 0 at
        the slow ratio, 1 at the fast one, linear and clipped between.
        """
        lo, hi = self.ratios
        if hi == lo:
            return np.zeros_like(np.asarray(speed_ratio, dtype=float))
        lam = (np.asarray(speed_ratio, dtype=float) - lo) / (hi - lo)
        return np.minimum(np.maximum(lam, 0.0), 1.0)

    def batch(self, name: str, h_over_c: np.ndarray, speed_ratio: np.ndarray) -> np.ndarray:
        """``name`` (a field of :class:`LQRSchedule`) at every ``(h/c, speed)`` row."""
        return self.sample(h_over_c, speed_ratio, name)[0]

    def sample(self, h_over_c: np.ndarray, speed_ratio: np.ndarray, *names: str
               ) -> list[np.ndarray]:
        """Several fields at once (one interpolation weight computation)."""
        s0, s1 = self.schedules
        j, w = s0.weights(np.asarray(h_over_c, dtype=float))
        lam = self.blend(speed_ratio)
        out = []
        for name in names:
            a0, a1 = getattr(s0, name), getattr(s1, name)
            shape = (-1,) + (1,) * (a0.ndim - 1)
            ww, ll = w.reshape(shape), lam.reshape(shape)
            lo = a0[j] + ll * (a1[j] - a0[j])
            hi = a0[j + 1] + ll * (a1[j + 1] - a0[j + 1])
            out.append(lo + ww * (hi - lo))
        return out


def schedule_cached(params: VehicleParams, dt_s: float,
                    speed_ratio: float = DEFAULT_SPEED_RATIO, turbulence: object = None,
                    weights: tuple[float, ...] | None = None) -> SpeedSchedule:
    """The LQR's two-speed schedule for a vehicle and step: at ``v_ref`` and at the cruise
    ratio ``speed_ratio`` flown, for the design ``turbulence`` (:func:`design_turbulence`)
    and the LQR ``weights`` (:func:`lqr_weights`); built once per distinct argument set
    (each schedule costs about a second: 25 design points).
    """
    w = BRYSON_WEIGHTS if weights is None else tuple(float(x) for x in weights)
    return _schedule_cached(params, float(dt_s), float(speed_ratio),
                            design_turbulence(turbulence), w)


@lru_cache(maxsize=32)
def _schedule_cached(params: VehicleParams, dt_s: float, speed_ratio: float,
                     turbulence: DesignTurbulence, weights: tuple[float, ...]
                     ) -> SpeedSchedule:
    slow = _single_schedule(params, dt_s, 1.0, turbulence, weights)
    fast = slow if speed_ratio == 1.0 else _single_schedule(params, dt_s, speed_ratio,
                                                           turbulence, weights)
    return SpeedSchedule(ratios=(1.0, speed_ratio), schedules=(slow, fast))


@lru_cache(maxsize=32)
def _single_schedule(params: VehicleParams, dt_s: float, speed_ratio: float,
                     turbulence: DesignTurbulence, weights: tuple[float, ...]) -> LQRSchedule:
    return design_schedule(params, dt_seconds=dt_s, turbulence=turbulence,
                           speed_ratio=speed_ratio, weights=weights)
