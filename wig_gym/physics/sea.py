"""Long-crested random seas in deep water: spectra, wind-sea relations, wave components.

Self-contained (numpy, scipy, the stdlib and :mod:`wig_gym.physics.validate`). What a
per-step kernel needs is a :class:`SeaComponents`: four float64 arrays of equal length
``n`` (amplitude, signed wavenumber, angular frequency, phase) such that the surface
elevation is

    eta(x, t) = sum_i a_i cos(k_i x - omega_i t + phi_i)        (m, positive up)

with ``x`` downrange (m), ``t`` time (s), ``omega_i > 0``, ``omega_i^2 = g |k_i|`` (deep
water, ``g = 9.80665``) and ``k_i > 0`` for waves travelling toward ``+x`` (the craft's
direction of flight: a following sea), ``k_i < 0`` toward ``-x`` (a head sea). A craft at
``x(t) = x0 + V t`` meets component ``i`` at the encounter frequency
``omega_e = omega_i - k_i V`` (of either sign; its magnitude is what a record shows).

Contents:

* Spectra (one-sided, in frequency ``f`` in Hz, m^2/Hz; ``S(omega) = S(f) / (2 pi)``):
  :func:`pierson_moskowitz` and :func:`jonswap` in terms of ``Hs`` and ``Tp``, both with
  ``4 sqrt(m0) = Hs`` over ``0 < f < inf`` (:func:`wave_spectrum` picks one).
* Wind-sea relations: :func:`wind_sea` (fully developed after Pierson & Moskowitz 1964,
  fetch-limited after Hasselmann et al. 1973 or the Coastal Engineering Manual).
* Components: :func:`sea_components` (random, jittered bins), :func:`swell_component`
  (a regular wave), :func:`concatenate`.
* Reference evaluation: :func:`elevation` and the chord average
  :func:`chord_average_factor` (``sinc(k c / 2)``).

The derivations, the choice of bins and ``n``, and what the WIG literature does and does
not support are in ``docs/sea.md``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from scipy.integrate import quad

from .validate import check_choice, check_int, check_number, check_range_pair

__all__ = [
    "BINS",
    "DEFAULT_BAND_FP",
    "DEFAULT_N",
    "SPECTRA",
    "U195_OVER_U10",
    "WIND_SEA_METHODS",
    "G",
    "SeaComponents",
    "WindSea",
    "band_fraction",
    "chord_average_factor",
    "concatenate",
    "elevation",
    "jonswap",
    "jonswap_normalisation",
    "pierson_moskowitz",
    "sea_components",
    "swell_component",
    "wave_spectrum",
    "wind_sea",
]

G = 9.80665
"""Standard gravity, m/s^2 (deep-water dispersion ``omega^2 = G k``)."""

SPECTRA: tuple[str, ...] = ("jonswap", "pierson-moskowitz")
BINS: tuple[str, ...] = ("equal-energy", "equal-width")
WIND_SEA_METHODS: tuple[str, ...] = ("jonswap", "cem")

DEFAULT_N = 32
"""Default number of random components (see ``docs/sea.md`` for what it achieves)."""
DEFAULT_BAND_FP: tuple[float, float] = (0.5, 4.0)
"""Default frequency band, in multiples of the peak frequency: holds 99.5 % of ``m0``
for Pierson-Moskowitz (``exp(-5/4 * 4^-4)``) and 99.7 % for JONSWAP with gamma 3.3."""

U195_OVER_U10 = 1.026
"""``U19.5 / U10`` for the Pierson-Moskowitz relations: Stewart, *Introduction to Physical
Oceanography* (2008), Eq. 16.29, for neutral stability and a drag coefficient of 1.3e-3."""

# Argument ranges (ValueError outside them).
HS_MAX_M = 20.0
TP_RANGE_S = (0.5, 30.0)
N_MAX = 512
GAMMA_RANGE = (1.0, 10.0)
SIGMA_RANGE = (0.01, 0.5)
F_RANGE_HZ = (1e-3, 100.0)
U10_RANGE_MPS = (0.5, 40.0)
FETCH_RANGE_M = (1.0, 1e7)
MAX_STEEPNESS = 1.0 / 7.0
"""Upper bound of ``Hs / Lp`` (random sea) and ``H / L`` (swell): the Stokes limiting
steepness of a regular deep-water wave, H/L ~ 0.142; no linear sea is steeper."""

_GRID_POINTS = 32769
"""Points of the cumulative-energy table (geometric in ``f``; step 2.8e-4 in ``ln f``)."""
_TABLE_X = (0.02, 200.0)
"""Range of the table in ``f / fp``: below 0.02 fp the spectrum underflows to 0, above
200 fp lies ``C (1 - exp(-5/4 200^-4)) < 1e-9`` of ``m0``; bands are clipped to it."""


# ---------------------------------------------------------------------------- spectra


def _check_sea_state(hs_m: object, tp_s: object) -> tuple[float, float]:
    hs = check_number("hs_m", hs_m, 0.0, HS_MAX_M)
    tp = check_number("tp_s", tp_s, *TP_RANGE_S)
    lp = G * tp * tp / (2.0 * math.pi)
    if hs > MAX_STEEPNESS * lp:
        raise ValueError(
            f"hs_m must be at most {MAX_STEEPNESS:.4f} of the peak wavelength "
            f"g tp^2 / (2 pi) = {lp:.4g} m (steepness limit), i.e. hs_m <= "
            f"{MAX_STEEPNESS * lp:.4g} m for tp_s = {tp:g}, got {hs_m!r}")
    return hs, tp


def _check_shape(gamma: object, sigma_a: object, sigma_b: object) -> tuple[float, float, float]:
    return (check_number("gamma", gamma, *GAMMA_RANGE),
            check_number("sigma_a", sigma_a, *SIGMA_RANGE),
            check_number("sigma_b", sigma_b, *SIGMA_RANGE))


def _check_frequencies(f_hz: object) -> np.ndarray:
    f = np.asarray(f_hz, dtype=float)
    if not np.all(np.isfinite(f)) or np.any(f < 0.0):
        raise ValueError("f_hz must hold finite frequencies >= 0 Hz")
    return f


def _pm_shape(x: np.ndarray) -> np.ndarray:
    """``S_PM(f) fp / Hs^2`` at ``x = f / fp``: ``(5/16) x^-5 exp(-5/4 x^-4)``, 0 at x=0;
    its integral over ``0 < x < inf`` is exactly 1/16."""
    out = np.zeros_like(x, dtype=float)
    pos = x > 0.0
    xp = x[pos]
    with np.errstate(under="ignore", over="ignore"):
        out[pos] = 0.3125 * xp ** -5 * np.exp(-1.25 * xp ** -4)
    return out


def _peak_factor(x: np.ndarray, gamma: float, sigma_a: float, sigma_b: float) -> np.ndarray:
    """``gamma ** r`` with ``r = exp(-(x - 1)^2 / (2 sigma^2))``, sigma_a below the peak."""
    sigma = np.where(x <= 1.0, sigma_a, sigma_b)
    return gamma ** np.exp(-((x - 1.0) ** 2) / (2.0 * sigma * sigma))


@lru_cache(maxsize=256)
def jonswap_normalisation(gamma: float = 3.3, sigma_a: float = 0.07,
                          sigma_b: float = 0.09) -> float:
    """The constant ``C`` of :func:`jonswap` making ``4 sqrt(m0) = Hs`` over
    ``0 < f < inf``: ``C = (1/16) / int_0^inf s_PM(x) gamma^r(x) dx`` (``x = f/fp``),
    integrated numerically (``scipy.integrate.quad`` on (0, 1] and [1, inf), relative
    error ~1e-10). ``C = 1`` for gamma = 1; ``C(3.3) = 0.6558`` (Goda's fit
    ``1 - 0.287 ln gamma`` gives 0.657)."""
    gamma, sigma_a, sigma_b = _check_shape(gamma, sigma_a, sigma_b)
    if gamma == 1.0:
        return 1.0

    def integrand(x: float) -> float:
        xa = np.array([x])
        return float((_pm_shape(xa) * _peak_factor(xa, gamma, sigma_a, sigma_b))[0])

    lo = quad(integrand, 0.0, 1.0, limit=200, epsabs=0.0, epsrel=1e-11)[0]
    hi = quad(integrand, 1.0, np.inf, limit=200, epsabs=0.0, epsrel=1e-11)[0]
    return 0.0625 / (lo + hi)


def pierson_moskowitz(f_hz: object, hs_m: object, tp_s: object) -> np.ndarray:
    """One-sided Pierson-Moskowitz (Bretschneider form) spectrum in frequency, m^2/Hz:

        S(f) = (5/16) Hs^2 fp^4 f^-5 exp(-(5/4) (fp/f)^4),   fp = 1/Tp,

    whose integral over ``0 < f < inf`` is exactly ``Hs^2 / 16`` (analytically:
    ``int S df = (Hs^2/16) exp(-(5/4)(fp/f)^4)``), i.e. ``4 sqrt(m0) = Hs``. With
    ``Hs = 0.21 U19.5^2 / g`` and ``omega_p = 0.877 g / U19.5`` it is Pierson &
    Moskowitz's (1964) ``alpha g^2 (2 pi)^-4 f^-5 exp(-0.74 (g / (2 pi U19.5 f))^4)``,
    alpha = 8.1e-3. In angular frequency, ``S(omega) = S(f) / (2 pi)``."""
    f = _check_frequencies(f_hz)
    hs, tp = _check_sea_state(hs_m, tp_s)
    return hs * hs * tp * _pm_shape(f * tp)


def jonswap(f_hz: object, hs_m: object, tp_s: object, gamma: float = 3.3,
            sigma_a: float = 0.07, sigma_b: float = 0.09) -> np.ndarray:
    """One-sided JONSWAP spectrum in frequency (Hasselmann et al. 1973), m^2/Hz:

        S(f) = C(gamma) S_PM(f) gamma^exp(-(f - fp)^2 / (2 sigma^2 fp^2)),

    ``sigma = sigma_a`` (0.07) for ``f <= fp``, ``sigma_b`` (0.09) above, peak
    enhancement ``gamma`` (3.3, the JONSWAP mean), ``S_PM`` :func:`pierson_moskowitz`
    with the same ``Hs, Tp``, and ``C`` (:func:`jonswap_normalisation`, numerical) such
    that ``4 sqrt(m0) = Hs`` over ``0 < f < inf``. ``gamma = 1`` is Pierson-Moskowitz.
    In angular frequency, ``S(omega) = S(f) / (2 pi)``."""
    f = _check_frequencies(f_hz)
    hs, tp = _check_sea_state(hs_m, tp_s)
    gamma, sigma_a, sigma_b = _check_shape(gamma, sigma_a, sigma_b)
    x = f * tp
    c = jonswap_normalisation(gamma, sigma_a, sigma_b)
    return c * hs * hs * tp * _pm_shape(x) * _peak_factor(x, gamma, sigma_a, sigma_b)


def wave_spectrum(f_hz: object, hs_m: object, tp_s: object, spectrum: str = "jonswap",
                  gamma: float = 3.3, sigma_a: float = 0.07,
                  sigma_b: float = 0.09) -> np.ndarray:
    """:func:`jonswap` or :func:`pierson_moskowitz` (``spectrum`` in :data:`SPECTRA`;
    ``gamma`` and the sigmas are ignored for Pierson-Moskowitz), m^2/Hz."""
    check_choice("spectrum", spectrum, SPECTRA)
    if spectrum == "pierson-moskowitz":
        return pierson_moskowitz(f_hz, hs_m, tp_s)
    return jonswap(f_hz, hs_m, tp_s, gamma, sigma_a, sigma_b)


@lru_cache(maxsize=64)
def _energy_table(spectrum: str, gamma: float, sigma_a: float,
                  sigma_b: float) -> tuple[np.ndarray, np.ndarray]:
    """Cumulative energy of the spectral shape: the grid ``x = f / fp`` (geometric over
    :data:`_TABLE_X`, :data:`_GRID_POINTS` points) and ``U(x)``, the share of ``m0`` below
    ``x`` (trapezoidal). Energy outside the table is below 1e-9 of ``m0``."""
    x = np.geomspace(*_TABLE_X, _GRID_POINTS)
    s = _pm_shape(x)
    if spectrum == "jonswap":
        s = s * jonswap_normalisation(gamma, sigma_a, sigma_b) * _peak_factor(
            x, gamma, sigma_a, sigma_b)
    cum = np.concatenate(([0.0], np.cumsum(0.5 * (s[1:] + s[:-1]) * np.diff(x)))) / 0.0625
    x.setflags(write=False)
    cum.setflags(write=False)
    return x, cum


def _interp(v: np.ndarray, xp: np.ndarray, fp: np.ndarray) -> np.ndarray:
    """``np.interp(v, xp, fp)`` for non-decreasing ``xp`` (flat runs allowed), clamped
    at the ends; a binary search, so that it costs O(len(v) log len(xp)) (``np.interp``
    costs ~20 us on the 32769-point table)."""
    v = np.asarray(v, dtype=float)
    i = np.minimum(np.maximum(np.searchsorted(xp, v, side="right") - 1, 0), xp.size - 2)
    x0 = xp[i]
    width = xp[i + 1] - x0
    flat = width <= 0.0
    t = np.where(flat, 0.0, (v - x0) / np.where(flat, 1.0, width))
    return fp[i] + np.minimum(np.maximum(t, 0.0), 1.0) * (fp[i + 1] - fp[i])


def band_fraction(tp_s: object, f_range_hz: tuple[float, float] | None = None,
                  spectrum: str = "jonswap", gamma: float = 3.3, sigma_a: float = 0.07,
                  sigma_b: float = 0.09) -> float:
    """The share of ``m0`` (of the whole spectrum) in the band that
    :func:`sea_components` uses: the components' variance is this times ``Hs^2 / 16``."""
    tp = check_number("tp_s", tp_s, *TP_RANGE_S)
    check_choice("spectrum", spectrum, SPECTRA)
    gamma, sigma_a, sigma_b = _check_shape(gamma, sigma_a, sigma_b)
    if spectrum == "pierson-moskowitz":
        gamma, sigma_a, sigma_b = 1.0, 0.07, 0.09
    x, cum = _energy_table(spectrum, gamma, sigma_a, sigma_b)
    x_lo, x_hi = _band(tp, f_range_hz)
    u_lo, u_hi = _interp(np.array([x_lo, x_hi]), x, cum)
    return float(u_hi - u_lo)


def _band(tp: float, f_range_hz: object) -> tuple[float, float]:
    """The band in multiples of ``fp`` (default :data:`DEFAULT_BAND_FP`)."""
    if f_range_hz is None:
        return DEFAULT_BAND_FP
    lo, hi = check_range_pair("f_range_hz", f_range_hz, *F_RANGE_HZ)
    if not lo < hi:
        raise ValueError(f"f_range_hz must be a pair (low, high) with low < high within "
                         f"[{F_RANGE_HZ[0]:g}, {F_RANGE_HZ[1]:g}] Hz, got {f_range_hz!r}")
    return (min(max(lo * tp, _TABLE_X[0]), _TABLE_X[1]),
            min(max(hi * tp, _TABLE_X[0]), _TABLE_X[1]))


# ------------------------------------------------------------------------ wind seas


@dataclass(frozen=True)
class WindSea:
    """A wind sea: significant wave height ``hs_m`` (m), peak period ``tp_s`` (s), the
    JONSWAP peak enhancement ``gamma`` to use with it (3.3 while fetch-limited, 1 =
    Pierson-Moskowitz once fully developed) and whether it is ``fully_developed`` (the
    cap was reached by ``hs_m``; ``tp_s`` is capped on its own)."""

    hs_m: float
    tp_s: float
    gamma: float
    fully_developed: bool


def _cem_friction_velocity(u10: float) -> float:
    """CEM (2002) Part II-2, Eqs. II-2-36: ``C_D = 0.001 (1.1 + 0.035 U10)``,
    ``u* = sqrt(C_D) U10`` (m/s)."""
    return math.sqrt(0.001 * (1.1 + 0.035 * u10)) * u10


def wind_sea(u10_mps: object, fetch_m: object = None, method: str = "jonswap",
             u195_over_u10: object = U195_OVER_U10) -> WindSea:
    """Deep-water wind sea for a wind ``u10_mps`` at 10 m over a fetch ``fetch_m`` (m;
    ``None``: unlimited, i.e. fully developed); fetch-limited values are capped at the
    fully developed ones (height and period separately).

    ``method="jonswap"`` (default):

    * fully developed, Pierson & Moskowitz (1964), as written by Stewart, *Introduction
      to Physical Oceanography* (2008), Eqs. 16.29-16.33: ``Hs = 0.21 U19.5^2 / g``,
      ``omega_p = 0.877 g / U19.5``, with ``U19.5 = u195_over_u10 * U10`` (1.026, Stewart
      Eq. 16.29: neutral stability, drag coefficient 1.3e-3);
    * fetch-limited, JONSWAP (Hasselmann et al. 1973, Dtsch. Hydrogr. Z. Suppl. A8(12)):
      with ``chi = g F / U10^2``, ``g^2 m0 / U10^4 = 1.6e-7 chi`` (so ``Hs = 4 sqrt(m0) =
      1.6e-3 chi^(1/2) U10^2 / g``) and ``fp U10 / g = 3.5 chi^-0.33``.

    ``method="cem"``: US Army Corps of Engineers, *Coastal Engineering Manual*
    EM 1110-2-1100 (2002) Part II-2, Eqs. II-2-36 and II-2-37 (deep water):
    ``C_D = 0.001 (1.1 + 0.035 U10)``, ``u* = sqrt(C_D) U10``, ``g Hm0 / u*^2 =
    4.13e-2 (g X / u*^2)^(1/2)``, ``g Tp / u* = 0.651 (g X / u*^2)^(1/3)``, capped at
    ``g Hm0 / u*^2 = 211.5`` and ``g Tp / u* = 239.8``.

    15 kt (7.72 m/s) over 10 km: JONSWAP ``Hs = 0.394 m, Tp = 2.59 s``; CEM ``0.377 m,
    2.02 s``. Fully developed at 15 kt: Pierson-Moskowitz ``1.343 m, 5.79 s``; CEM
    ``1.761 m, 6.99 s`` (see ``docs/sea.md``)."""
    u10 = check_number("u10_mps", u10_mps, *U10_RANGE_MPS)
    check_choice("method", method, WIND_SEA_METHODS)
    ratio = check_number("u195_over_u10", u195_over_u10, 0.8, 1.3)
    fetch = None if fetch_m is None else check_number("fetch_m", fetch_m, *FETCH_RANGE_M)
    if method == "jonswap":
        u195 = ratio * u10
        hs_fd = 0.21 * u195 * u195 / G
        tp_fd = 2.0 * math.pi * u195 / (0.877 * G)
        if fetch is None:
            hs, tp = hs_fd, tp_fd
        else:
            chi = G * fetch / (u10 * u10)
            hs = 4.0 * math.sqrt(1.6e-7 * chi) * u10 * u10 / G
            tp = u10 / (3.5 * chi ** -0.33 * G)
    else:
        us = _cem_friction_velocity(u10)
        hs_fd = 211.5 * us * us / G
        tp_fd = 239.8 * us / G
        if fetch is None:
            hs, tp = hs_fd, tp_fd
        else:
            xs = G * fetch / (us * us)
            hs = 4.13e-2 * math.sqrt(xs) * us * us / G
            tp = 0.651 * xs ** (1.0 / 3.0) * us / G
    full = hs >= hs_fd
    return WindSea(min(hs, hs_fd), min(tp, tp_fd), 1.0 if full else 3.3, bool(full))


# ----------------------------------------------------------------------- components


@dataclass(frozen=True, eq=False)
class SeaComponents:
    """Wave components: ``eta(x, t) = sum a cos(k x - omega t + phase)``.

    Fields (1-D C-contiguous float64 arrays of one length ``n``, read-only):
    ``amplitude_m`` (>= 0), ``wavenumber_rad_m`` (signed: > 0 travelling toward +x),
    ``omega_rad_s`` (> 0, ``omega^2 = g |k|``) and ``phase_rad`` (in [0, 2 pi))."""

    amplitude_m: np.ndarray
    wavenumber_rad_m: np.ndarray
    omega_rad_s: np.ndarray
    phase_rad: np.ndarray

    def __post_init__(self) -> None:
        names = ("amplitude_m", "wavenumber_rad_m", "omega_rad_s", "phase_rad")
        arrays = [np.ascontiguousarray(getattr(self, k), dtype=np.float64) for k in names]
        n = arrays[0].shape
        for name, a in zip(names, arrays, strict=True):
            if a.ndim != 1 or a.shape != n:
                raise ValueError(f"{name} must be a 1-D array of the same length as "
                                 f"amplitude_m ({n}), got shape {a.shape}")
            if not np.all(np.isfinite(a)):
                raise ValueError(f"{name} must be finite")
            a.setflags(write=False)
            object.__setattr__(self, name, a)
        if np.any(arrays[0] < 0.0):
            raise ValueError("amplitude_m must be >= 0")
        if np.any(arrays[2] <= 0.0):
            raise ValueError("omega_rad_s must be > 0")

    @property
    def n(self) -> int:
        """Number of components."""
        return int(self.amplitude_m.size)

    @property
    def variance_m2(self) -> float:
        """``sum a^2 / 2``: the variance of ``eta`` (the components' ``m0``)."""
        return float(0.5 * np.sum(self.amplitude_m ** 2))

    @property
    def hs_m(self) -> float:
        """``4 sqrt(variance_m2)``: the components' significant wave height."""
        return 4.0 * math.sqrt(self.variance_m2)

    def as_array(self) -> np.ndarray:
        """A C-contiguous ``(4, n)`` float64 array, rows amplitude, wavenumber, omega,
        phase (for passing to a compiled kernel)."""
        return np.ascontiguousarray(np.stack(
            (self.amplitude_m, self.wavenumber_rad_m, self.omega_rad_s, self.phase_rad)))

    def chord_averaged(self, chord_m: float) -> SeaComponents:
        """The same sea averaged over a chord ``chord_m`` centred at ``x``: amplitudes
        times ``|sinc(k c / 2)|``, with a negative factor folded into the phase (+pi), so
        that ``elevation(self.chord_averaged(c), x, t) == elevation(self, x, t,
        chord_m=c)``."""
        s = chord_average_factor(self.wavenumber_rad_m, chord_m)
        phase = np.where(s < 0.0, np.mod(self.phase_rad + math.pi, 2.0 * math.pi),
                         self.phase_rad)
        return SeaComponents(self.amplitude_m * np.abs(s), self.wavenumber_rad_m,
                             self.omega_rad_s, phase)


def concatenate(*seas: SeaComponents) -> SeaComponents:
    """The sum of seas: one :class:`SeaComponents` holding all their components."""
    if not seas or not all(isinstance(s, SeaComponents) for s in seas):
        raise ValueError("concatenate needs one or more SeaComponents")
    return SeaComponents(*(np.concatenate([getattr(s, k) for s in seas]) for k in
                           ("amplitude_m", "wavenumber_rad_m", "omega_rad_s", "phase_rad")))


def _check_direction(direction: object) -> int:
    if (isinstance(direction, bool) or not isinstance(direction, (int, np.integer))
            or direction not in (1, -1)):
        raise ValueError(f"direction must be +1 (toward +x) or -1 (toward -x), "
                         f"got {direction!r}")
    return int(direction)


def swell_component(height_m: object, period_s: object, phase_rad: object = 0.0,
                    direction: object = +1) -> SeaComponents:
    """A regular (swell) wave of height ``height_m`` (crest to trough; amplitude
    ``H / 2``) and period ``period_s``: ``eta = (H/2) cos(k x - omega t + phase)``,
    ``omega = 2 pi / T``, ``k = direction omega^2 / g``. One component, deterministic;
    append it with ``sea_components(..., swell=...)`` or :func:`concatenate`.
    ``height_m`` in [0, 20] m, ``period_s`` in [0.5, 30] s, ``H / L <= 1/7``."""
    h = check_number("height_m", height_m, 0.0, HS_MAX_M)
    t = check_number("period_s", period_s, *TP_RANGE_S)
    ph = check_number("phase_rad", phase_rad, -1e6, 1e6)
    d = _check_direction(direction)
    omega = 2.0 * math.pi / t
    length = 2.0 * math.pi * G / (omega * omega)
    if h > MAX_STEEPNESS * length:
        raise ValueError(f"height_m must be at most {MAX_STEEPNESS:.4f} of the wavelength "
                         f"{length:.4g} m (steepness limit), got {height_m!r}")
    return SeaComponents(np.array([0.5 * h]), np.array([d * omega * omega / G]),
                         np.array([omega]), np.array([math.fmod(ph, 2.0 * math.pi)]))


def sea_components(hs_m: object, tp_s: object, rng: np.random.Generator,
                   n: object = DEFAULT_N, spectrum: str = "jonswap", gamma: object = 3.3,
                   sigma_a: object = 0.07, sigma_b: object = 0.09, direction: object = +1,
                   f_range_hz: tuple[float, float] | None = None,
                   bins: str = "equal-energy",
                   swell: SeaComponents | None = None,
                   uniforms: tuple[object, object] | None = None) -> SeaComponents:
    """A random long-crested sea of significant wave height ``hs_m`` and peak period
    ``tp_s`` as ``n`` components (plus ``swell``, appended, if given).

    * Band: ``f_range_hz`` (Hz), default ``(0.5 fp, 4 fp)`` (:data:`DEFAULT_BAND_FP`,
      99.5-99.7 % of ``m0``; :func:`band_fraction` gives the share).
    * Bins: ``"equal-energy"`` (default: ``n`` equal shares of the band's energy, so
      every component has the same amplitude ``sqrt(2 m0_band / n)``) or
      ``"equal-width"`` (``n`` bins of equal width in ``f``).
    * Each component carries its bin's energy exactly, ``a_i = sqrt(2 int_bin S df)``
      (``= sqrt(2 S_bar_i df_i)``, ``S_bar_i`` the bin mean of ``S``), so that
      ``sum a_i^2 / 2`` is the band's ``m0`` for every draw; its frequency is drawn
      within its bin from the spectrum restricted to the bin (uniform in the bin's
      cumulative energy: inverse-CDF jitter), so that the expected spectrum of the sea
      is ``S`` itself at every frequency. Bins holding no energy (in float64) draw ``f``
      uniformly.
    * Phases uniform in [0, 2 pi), from ``rng`` (a ``numpy.random.Generator``).
    * ``omega = 2 pi f``, ``k = direction omega^2 / g`` (``direction`` +1: toward +x).

    ``rng`` is used the same way whatever the sea state (``2 n`` uniforms: first the
    jitters, then the phases), so ``hs_m = 0`` gives the same frequencies and phases
    with zero amplitudes. ``uniforms = (jitter, phase / 2 pi)``, two arrays of ``n``
    numbers in [0, 1), replace those draws (``rng`` is then not used; the env's
    ``options["noise"]["sea"]``). Validation (``ValueError`` naming the argument): ``hs_m`` in
    [0, 20] m, ``tp_s`` in [0.5, 30] s, ``hs_m <= Lp / 7`` (``Lp = g tp^2 / (2 pi)``),
    ``n`` an integer in [1, 512], ``gamma`` in [1, 10], sigmas in [0.01, 0.5],
    ``direction`` +1 or -1, ``f_range_hz`` a pair ``0.001 <= low < high <= 100`` Hz
    holding energy."""
    hs, tp = _check_sea_state(hs_m, tp_s)
    if uniforms is None and not isinstance(rng, np.random.Generator):
        raise ValueError(f"rng must be a numpy.random.Generator, got {type(rng).__name__}")
    n = check_int("n", n, 1, N_MAX)
    check_choice("spectrum", spectrum, SPECTRA)
    gamma, sigma_a, sigma_b = _check_shape(gamma, sigma_a, sigma_b)
    d = _check_direction(direction)
    check_choice("bins", bins, BINS)
    if swell is not None and not isinstance(swell, SeaComponents):
        raise ValueError(f"swell must be None or a SeaComponents (swell_component), "
                         f"got {type(swell).__name__}")
    if spectrum == "pierson-moskowitz":
        gamma, sigma_a, sigma_b = 1.0, 0.07, 0.09
    x, cum = _energy_table(spectrum, gamma, sigma_a, sigma_b)
    x_lo, x_hi = _band(tp, f_range_hz)
    u_lo, u_hi = (float(v) for v in _interp(np.array([x_lo, x_hi]), x, cum))
    if not u_hi > u_lo:
        raise ValueError(f"f_range_hz must hold some of the spectrum's energy, got "
                         f"{f_range_hz!r} for tp_s = {tp:g} (peak {1.0 / tp:.4g} Hz)")

    # Bin edges, in f/fp (xe) and in cumulative energy (ue, share of m0).
    if bins == "equal-width":
        xe = np.linspace(x_lo, x_hi, n + 1)
        ue = _interp(xe, x, cum)
    else:
        ue = np.linspace(u_lo, u_hi, n + 1)
        xe = _interp(ue, cum, x)
    xe[0], xe[-1], ue[0], ue[-1] = x_lo, x_hi, u_lo, u_hi
    du = np.maximum(np.diff(ue), 0.0)

    if uniforms is None:
        jitter = rng.random(n)
        phase = 2.0 * math.pi * rng.random(n)
    else:
        jitter, phase = (np.asarray(u, dtype=float) for u in uniforms)
        if jitter.shape != (n,) or phase.shape != (n,) or not (
                np.all((jitter >= 0.0) & (jitter < 1.0))
                and np.all((phase >= 0.0) & (phase < 1.0))):
            raise ValueError(f"uniforms must be two arrays of n = {n} numbers in [0, 1)")
        phase = 2.0 * math.pi * phase
    xi = _interp(ue[:-1] + jitter * du, cum, x)
    xi = np.where(du > 0.0, xi, xe[:-1] + jitter * np.diff(xe))
    xi = np.minimum(np.maximum(xi, xe[:-1]), xe[1:])

    omega = 2.0 * math.pi * xi / tp
    amplitude = hs * np.sqrt(2.0 * 0.0625 * du)
    sea = SeaComponents(amplitude, d * omega * omega / G, omega, phase)
    return sea if swell is None else concatenate(sea, swell)


# ----------------------------------------------------------------------- evaluation


def chord_average_factor(k_rad_m: object, chord_m: object) -> np.ndarray:
    """``sinc(k c / 2) = sin(k c / 2) / (k c / 2)`` (1 at ``k = 0``): the average over a
    chord ``c`` centred at ``x`` of a long-crested component,
    ``(1/c) int_{-c/2}^{c/2} cos(k (x + s) - omega t + phi) ds = sinc(k c / 2)
    cos(k x - omega t + phi)`` (exact; even in ``k``)."""
    c = check_number("chord_m", chord_m, 1e-6, 1e4)
    k = np.asarray(k_rad_m, dtype=float)
    if not np.all(np.isfinite(k)):
        raise ValueError("k_rad_m must be finite")
    return np.sinc(k * c / (2.0 * math.pi))


def elevation(comps: SeaComponents, x_m: object, t_s: object,
              chord_m: float | None = None) -> np.ndarray:
    """``eta(x, t) = sum a cos(k x - omega t + phase)`` (m), broadcasting ``x_m`` against
    ``t_s``; with ``chord_m`` the chord average centred at ``x`` (each component times
    :func:`chord_average_factor`). A numpy reference (one pass per component)."""
    if not isinstance(comps, SeaComponents):
        raise ValueError(f"comps must be a SeaComponents, got {type(comps).__name__}")
    x = np.asarray(x_m, dtype=float)
    t = np.asarray(t_s, dtype=float)
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(t))):
        raise ValueError("x_m and t_s must be finite")
    a = comps.amplitude_m
    if chord_m is not None:
        a = a * chord_average_factor(comps.wavenumber_rad_m, chord_m)
    out = np.zeros(np.broadcast_shapes(x.shape, t.shape))
    for ai, ki, wi, pi in zip(a, comps.wavenumber_rad_m, comps.omega_rad_s,
                              comps.phase_rad, strict=True):
        if ai != 0.0:
            out += ai * np.cos(ki * x - wi * t + pi)
    return out
