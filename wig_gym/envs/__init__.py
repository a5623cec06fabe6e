"""Gymnasium environments of the WIG vehicle: single envs, the vector env, constants.

Registered on ``import wig_gym`` as ``WIGHeight-v0``, ``WIGFlare-v0`` and
``WIGThrustAltitude-v0`` (``gymnasium.make("wig_gym:WIGHeight-v0")`` imports it).
"""

from .constants import (
    ALPHA_MIN_RAD,
    COST_CLEARANCE_MARGIN_C,
    COST_STALL_MARGIN_RAD,
    DT_S,
    END_CAUSES,
    EPISODE_STEPS,
    FLIGHT_PATH_LIMIT_RAD,
    NOSE_AHEAD_OF_CG_OVER_C,
    OBS_LIMIT,
    OBS_NAMES,
    OBS_OFFSET,
    OBS_SCALE,
    OBS_UNITS,
    PITCH_LIMIT_RAD,
    PITCH_RATE_LIMIT_RAD_S,
    SPEED_RANGE_OVER_VREF,
    TERMINAL_REWARD,
    TRANSITION_BAND_C,
)
from .single import ENV_CLASSES, WIGEnv, WIGFlareEnv, WIGHeightEnv, WIGThrustAltitudeEnv
from .tasks import FlareTask, HeightTask, Task, ThrustAltitudeTask
from .vector import (
    VECTOR_ENV_CLASSES,
    WIGFlareVectorEnv,
    WIGHeightVectorEnv,
    WIGThrustAltitudeVectorEnv,
    WIGVectorEnv,
)

__all__ = [
    "ALPHA_MIN_RAD",
    "COST_CLEARANCE_MARGIN_C",
    "COST_STALL_MARGIN_RAD",
    "DT_S",
    "END_CAUSES",
    "ENV_CLASSES",
    "EPISODE_STEPS",
    "FLIGHT_PATH_LIMIT_RAD",
    "NOSE_AHEAD_OF_CG_OVER_C",
    "OBS_LIMIT",
    "OBS_NAMES",
    "OBS_OFFSET",
    "OBS_SCALE",
    "OBS_UNITS",
    "PITCH_LIMIT_RAD",
    "PITCH_RATE_LIMIT_RAD_S",
    "SPEED_RANGE_OVER_VREF",
    "TERMINAL_REWARD",
    "TRANSITION_BAND_C",
    "VECTOR_ENV_CLASSES",
    "FlareTask",
    "HeightTask",
    "Task",
    "ThrustAltitudeTask",
    "WIGEnv",
    "WIGFlareEnv",
    "WIGFlareVectorEnv",
    "WIGHeightEnv",
    "WIGHeightVectorEnv",
    "WIGThrustAltitudeEnv",
    "WIGThrustAltitudeVectorEnv",
    "WIGVectorEnv",
]
