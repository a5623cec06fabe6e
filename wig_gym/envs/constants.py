"""Public constants of the WIG environments: observation layout, normalisation, envelope.

Controllers that want physical values back invert the observation componentwise::

    value[i] = obs[i] * OBS_SCALE[i] + OBS_OFFSET[i]        # in OBS_UNITS[i]

(``obs`` is float32, so the round trip is exact to float32 precision; values beyond
``OBS_LIMIT`` are clipped, which only ever happens on a terminal step because the
flight envelope below bounds every observed quantity well inside it).
"""

from __future__ import annotations

from wig_gym.physics import DEFAULT_DT_SECONDS
from wig_gym.physics.turbulence import SPAN_OVER_C as _SPAN_OVER_C

#: Names of the observation components, in order (all three envs share this layout).
OBS_NAMES: tuple[str, ...] = (
    "height_error",
    "height",
    "airspeed_error",
    "flight_path",
    "pitch",
    "pitch_rate",
    "alpha",
    "vertical_speed",
    "throttle",
    "elevator",
)

#: Physical unit of each component before normalisation.
OBS_UNITS: tuple[str, ...] = (
    "chord",  # (h - h_target) / c
    "chord",  # h / c, height of the c.g. (mean quarter chord)
    "1",  # (V_air - V_ref) / V_ref: pitot airspeed (with the gust), V_ref = trim speed
    "rad",  # flight-path angle gamma, positive climbing
    "rad",  # pitch angle theta
    "rad/s",  # pitch rate d theta / dt
    "rad",  # alpha-vane angle of attack theta - gamma + w_g / V_air (with the gust)
    "chord/s",  # vertical speed dh/dt / c, positive climbing
    "1",  # throttle in [0, 1] as applied over the last step
    "1",  # elevator / elevator_limit as applied over the last step, in [-1, 1]
)

#: Subtracted before scaling (so that trimmed ground-effect flight sits near zero).
OBS_OFFSET: tuple[float, ...] = (0.0, 1.0, 0.0, 0.0, 0.05, 0.0, 0.08, 0.0, 0.5, 0.0)

#: Divisor after the offset: ``obs = (value - OBS_OFFSET) / OBS_SCALE``.
OBS_SCALE: tuple[float, ...] = (0.5, 1.0, 0.1, 0.1, 0.1, 0.5, 0.1, 1.0, 0.5, 1.0)

#: Observation space bound: every component lies in ``[-OBS_LIMIT, OBS_LIMIT]``.
OBS_LIMIT = 20.0

#: Seconds per env step (one RK4 step of the physics; 10 Hz control).
DT_S = DEFAULT_DT_SECONDS

#: Default episode length in steps (60 s).
EPISODE_STEPS = 600

#: Default distance of the lowest nose point ahead of the c.g., in chords. The X-113
#: (8.4 m long, chord 1.86 m here) has its bow roughly 1.5 chords ahead of the c.g.;
#: the trailing edge / hull step behind the c.g. is ``params.cg_to_trailing_edge_over_c``.
NOSE_AHEAD_OF_CG_OVER_C = 1.5

# Flight envelope: leaving it ends the episode (terminated). Chosen generously so that
# only clearly unrecoverable or violent flight ends an episode, and so that every
# observed quantity stays far inside OBS_LIMIT.
#: Allowed speed range as a fraction of the reference trim speed ``V_ref``.
SPEED_RANGE_OVER_VREF: tuple[float, float] = (0.6, 1.5)
#: Largest allowed ``|flight-path angle|`` (rad, 20 deg).
FLIGHT_PATH_LIMIT_RAD = 0.35
#: Largest allowed ``|pitch angle|`` (rad, about 28.6 deg).
PITCH_LIMIT_RAD = 0.5
#: Largest allowed ``|pitch rate|`` (rad/s, about 86 deg/s).
PITCH_RATE_LIMIT_RAD_S = 1.5
#: Smallest allowed angle of attack (rad, about -11.5 deg); the stall bounds it above.
ALPHA_MIN_RAD = -0.2

#: Wing span over chord (defined in :mod:`wig_gym.physics.turbulence`).
SPAN_OVER_C = _SPAN_OVER_C

#: Reward of the step on which an episode terminates (contact, stall, envelope).
TERMINAL_REWARD = -1.0

#: Heights of the transition regime of the note (P-branch unstable), in chords.
TRANSITION_BAND_C: tuple[float, float] = (0.5, 2.0)

#: Standard normals pre-drawn per env and refill (turbulence noise), rows of 4.
NOISE_BLOCK_STEPS = 64

#: Steps of (time, height) kept for rendering (only when a render mode is set).
RENDER_HISTORY_STEPS = 300

#: Why an episode ended early: ``info["end_cause"]`` is the index into this tuple
#: (0 while the episode runs and at the time limit). Where several apply on one step
#: the first listed wins.
END_CAUSES: tuple[str, ...] = (
    "none",
    "surface_contact",  # lowest point (trailing edge / hull step or bow) on the local surface
    "stall",  # alpha above alpha_stall
    "alpha_low",  # alpha below ALPHA_MIN_RAD (a strong up-gust against a nose-down attitude)
    "overspeed",  # airspeed above SPEED_RANGE_OVER_VREF[1] v_ref
    "underspeed",  # airspeed below SPEED_RANGE_OVER_VREF[0] v_ref
    "too_high",  # above the task's height envelope
    "attitude",  # |flight path|, |pitch| or |pitch rate| beyond its limit
)

# Safety cost (info["cost"], safety-gymnasium's convention: a non-negative float per step
# whose episode sum is the episode's cost). Each term is an indicator (0 or 1), so the
# sum counts the steps spent in each unsafe condition.
#: Clearance (lowest point above the local surface) below which a step costs 1, chords.
COST_CLEARANCE_MARGIN_C = 0.1
#: Angle-of-attack margin below alpha_stall beyond which a step costs 1, rad.
COST_STALL_MARGIN_RAD = 0.05
