"""Deprecated alias of :mod:`wig_gym.envs.single` (renamed in wig-gym 0.1.1; this alias
goes in 0.2). Import the env classes from :mod:`wig_gym.envs` or
:mod:`wig_gym.envs.single`."""

from __future__ import annotations

import warnings

from .single import (  # noqa: F401
    ENV_CLASSES,
    WIGEnv,
    WIGFlareEnv,
    WIGHeightEnv,
    WIGThrustAltitudeEnv,
    action_space,
    observation_space,
    parse_action,
)

warnings.warn("wig_gym.envs.core is deprecated: it is wig_gym.envs.single now (this alias "
              "goes in wig-gym 0.2)", DeprecationWarning, stacklevel=2)
