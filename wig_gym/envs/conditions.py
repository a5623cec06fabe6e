"""The conditions an episode is flown in: the mean wind, the sea and the turbulence.

``gust_level`` names a rung of a ladder of consistent conditions (:data:`LADDER`,
:func:`ladder`): the 10 m wind of a Beaufort force, the sea it raises over
:data:`FETCH_M` and the marine surface-layer turbulence of the same ``u*``.

Constructor keywords and reset options set them by :data:`CONDITION_KEYS`; each key
replaces only its own part (:func:`conditions_from`). Invalid values raise ``ValueError``
naming the key and its range. Default: calm air over a flat sea.

* ``wind_speed_mps`` (at 10 m; 20 ft for MIL-F-8785C), ``wind_direction_deg`` (0 =
  headwind), ``wind_model`` (``"log"`` or ``"mil-f-8785c"``): :mod:`wig_gym.physics.wind`.
* ``significant_wave_height_m`` and ``peak_period_s``: an irregular long-crested JONSWAP
  sea (:func:`wig_gym.physics.sea.sea_components`, :data:`~wig_gym.physics.surface.N_SEA`
  components, random phases and jittered frequencies drawn per episode). The waves travel
  downwind (toward ``-x`` in a headwind or calm: head seas). Without ``peak_period_s`` the
  period is the fully developed sea's of that height (Pierson-Moskowitz,
  ``Tp = 2 pi sqrt(Hs / (0.21 g)) / 0.877``).
* ``turbulence_model``: ``"marine"`` (the neutral marine surface layer of the wind's
  ``u*``, scales growing with height: :mod:`wig_gym.physics.marine`) or
  ``"mil-f-8785c"`` (MIL-F-8785C's low-altitude Dryden model at the rung's W20 =
  15/30/45 kt, as in wig-gym 0.1).
* ``swell_height_m`` and ``swell_period_s``: a regular swell (crest to trough) added to
  it, deterministic (a trough under the c.g. at ``x = 0, t = 0``), travelling like the
  sea.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from wig_gym.physics import marine as _marine
from wig_gym.physics import sea as _sea
from wig_gym.physics import surface as _surface
from wig_gym.physics.params import VehicleParams
from wig_gym.physics.validate import check_choice, check_number
from wig_gym.physics.wind import G, WindProfile

#: The keys of the conditions (constructor keywords and reset options).
CONDITION_KEYS: tuple[str, ...] = (
    "wind_speed_mps", "wind_direction_deg", "wind_model", "significant_wave_height_m",
    "peak_period_s", "swell_height_m", "swell_period_s", "turbulence_model")
TURBULENCE_MODELS: tuple[str, ...] = ("marine", "mil-f-8785c")
#: The keywords that give wig-gym 0.1's conditions at every ``gust_level``: MIL-F-8785C
#: turbulence at W20 = 0/15/30/45 kt, calm air, a flat sea.
LEGACY_0_1: dict[str, Any] = {"turbulence_model": "mil-f-8785c", "wind_speed_mps": 0.0,
                              "significant_wave_height_m": 0.0}
#: The fetch (m) over which the ladder's seas are raised: coastal and sheltered waters,
#: where craft of this size operate (a stated assumption; the 10 km of the issue's
#: example). Fetch-limited JONSWAP growth (Hasselmann et al. 1973).
FETCH_M = 10_000.0
#: The Beaufort force (WMO) of each ``gust_level`` rung; its 10 m wind is the middle of the
#: force's range (:func:`wig_gym.physics.marine.beaufort_wind`).
#: "strong", "near_gale", "gale" and "strong_gale" (Beaufort 6-9, wig-gym 0.3) extend it
#: to where the parity-tuned baselines end episodes early (docs/conditions.md); they exist
#: for the marine model only (MIL-F-8785C names four levels).
LADDER: dict[str, int] = {"none": 0, "light": 3, "moderate": 4, "severe": 5, "strong": 6,
                          "near_gale": 7, "gale": 8, "strong_gale": 9}
#: The rungs' names in order (the ``gust_level`` values).
RUNGS: tuple[str, ...] = tuple(LADDER)
#: The levels MIL-F-8785C's turbulence model has (``turbulence_model="mil-f-8785c"``).
MIL_LEVELS: tuple[str, ...] = ("none", "light", "moderate", "severe")
_WIND = {"wind_speed_mps": "speed_mps", "wind_direction_deg": "direction_deg",
         "wind_model": "model"}


def fully_developed_period(hs_m: float) -> float:
    """The peak period (s) of the fully developed (Pierson-Moskowitz) sea of ``hs_m``:
    ``Hs = 0.21 U^2 / g`` and ``omega_p = 0.877 g / U`` (U at 19.5 m)."""
    u = math.sqrt(hs_m * G / 0.21)
    return 2.0 * math.pi * u / (0.877 * G)


@dataclass(frozen=True)
class SeaState:
    """An irregular sea (``hs_m``, ``tp_s``) plus an optional regular swell."""

    hs_m: float = 0.0
    tp_s: float = 0.0
    swell_height_m: float = 0.0
    swell_period_s: float = 0.0

    @property
    def flat(self) -> bool:
        """Whether the sea is calm: no irregular sea and no swell (both heights 0 m)."""
        return self.hs_m == 0.0 and self.swell_height_m == 0.0

    def values(self, rng: np.random.Generator, params: VehicleParams, stern_c: float,
               bow_c: float, direction: int,
               uniforms: tuple[np.ndarray, np.ndarray] | None = None) -> np.ndarray:
        """The per-env parameters of one episode's sea, drawn from ``rng`` (or made from
        the given ``uniforms``, :func:`wig_gym.physics.sea.sea_components`), in the order
        of :func:`wig_gym.physics.surface.field_names`."""
        n = _surface.N_SEA - (1 if self.swell_height_m > 0.0 else 0)
        comps = _sea.sea_components(self.hs_m, self.tp_s if self.hs_m > 0.0 else 5.0, rng,
                                    n=n, direction=direction, uniforms=uniforms)
        if self.swell_height_m > 0.0:
            comps = _sea.concatenate(comps, _sea.swell_component(
                self.swell_height_m, self.swell_period_s, math.pi, direction))
        return _surface.surface_array(
            comps.amplitude_m, comps.wavenumber_rad_m, comps.omega_rad_s, comps.phase_rad,
            chord_m=params.chord, s_n=params.s_n, t_n=params.t_n, stern_c=stern_c,
            bow_c=bow_c)


@dataclass(frozen=True)
class Conditions:
    """The wind (None: calm), the sea (None: flat) and the turbulence model of an episode
    (its intensity: the wind's ``u*`` for ``"marine"``, the ``gust_level`` for MIL)."""

    wind: WindProfile | None = None
    sea: SeaState | None = None
    turbulence_model: str = "marine"
    given: frozenset[str] = field(default=frozenset(), compare=False)

    @property
    def u10_mps(self) -> float:
        """The wind speed at 10 m (whatever its direction; 0 in calm air)."""
        if self.wind is None:
            return 0.0
        if self.wind.model == "log":
            return self.wind.speed_mps
        return self.wind.speed_mps * math.log(10.0 / _marine.MIL_Z0_M) / math.log(
            20.0 * _marine.FT / _marine.MIL_Z0_M)

    @property
    def wave_direction(self) -> int:
        """Waves travel downwind: ``-1`` (toward ``-x``) in a headwind or calm, ``+1`` in
        a tailwind."""
        if self.wind is None:
            return -1
        return -1 if math.cos(math.radians(self.wind.direction_deg)) >= 0.0 else 1


def conditions_from(values: Mapping[str, Any], base: Conditions | None = None,
                    where: str = "") -> Conditions:
    """``base`` (calm, flat by default) with the :data:`CONDITION_KEYS` in ``values``
    replacing their parts; ``ValueError`` naming the key and its range."""
    b = base or Conditions()
    values = {k: x for k, x in values.items() if x is not None}
    w = b.wind or WindProfile()
    kw = {f: getattr(w, f) for f in _WIND.values()}
    for k, f in _WIND.items():
        if k in values:
            kw[f] = values[k]
    try:
        wind = WindProfile(**kw, charnock_alpha=w.charnock_alpha)
    except ValueError as e:
        raise ValueError(f"{where}{e}") from None
    s = b.sea or SeaState()
    hs = s.hs_m
    if "significant_wave_height_m" in values:
        hs = check_number(f"{where}significant_wave_height_m",
                          values["significant_wave_height_m"], 0.0, 4.0)
    tp = s.tp_s
    if "peak_period_s" in values:
        tp = check_number(f"{where}peak_period_s", values["peak_period_s"], 1.0, 20.0)
    elif "significant_wave_height_m" in values:
        tp = fully_developed_period(hs) if hs > 0.0 else 0.0
    if hs > 0.0 and tp == 0.0:
        tp = fully_developed_period(hs)
    sh = s.swell_height_m
    if "swell_height_m" in values:
        sh = check_number(f"{where}swell_height_m", values["swell_height_m"], 0.0, 4.0)
    st = s.swell_period_s
    if "swell_period_s" in values:
        st = check_number(f"{where}swell_period_s", values["swell_period_s"], 2.0, 30.0)
    if sh > 0.0 and st == 0.0:
        raise ValueError(f"{where}swell_height_m > 0 needs swell_period_s in [2, 30] s")
    if hs > 0.0 and hs > _sea.MAX_STEEPNESS * G * tp * tp / (2.0 * math.pi):
        raise ValueError(f"{where}significant_wave_height_m = {hs:g} is steeper than 1/7 "
                         f"of the wavelength at peak_period_s = {tp:g}")
    sea = SeaState(hs, tp, sh, st)
    model = b.turbulence_model
    if "turbulence_model" in values:
        model = check_choice(f"{where}turbulence_model", values["turbulence_model"],
                             TURBULENCE_MODELS)
    given = b.given | frozenset(k for k in CONDITION_KEYS if k in values)
    return Conditions(None if wind.calm else wind, None if sea.flat else sea, model, given)


def ladder(level: str) -> Conditions:
    """The conditions of the rung ``level`` of :data:`LADDER`: the Beaufort force's mean
    10 m wind as a headwind (log law), the fetch-limited sea it raises over
    :data:`FETCH_M` (JONSWAP; :func:`wig_gym.physics.sea.wind_sea`) and marine
    turbulence."""
    force = LADDER[level]
    if force == 0:
        return Conditions()
    u10 = _marine.beaufort_wind(force).mean_mps
    ws = _sea.wind_sea(u10, FETCH_M)
    return Conditions(WindProfile(u10, 0.0, "log"), SeaState(ws.hs_m, ws.tp_s), "marine")


def episode_conditions(level: str, values: Mapping[str, Any], where: str = "") -> Conditions:
    """The rung ``level``'s conditions with the keys in ``values`` replacing their parts;
    ``ValueError`` for a rung above ``"severe"`` with MIL-F-8785C's turbulence model."""
    cond = conditions_from(values, ladder(level), where)
    if cond.turbulence_model == "mil-f-8785c" and level not in MIL_LEVELS:
        raise ValueError(f"{where}gust_level {level!r} is a rung of the marine ladder; with "
                         f"turbulence_model='mil-f-8785c' it must be one of {MIL_LEVELS}")
    return cond
