"""Atmospheric disturbances: discrete gusts and Dryden turbulence, batched over envs.

The equations of motion (:mod:`wig_gym.physics.dynamics`) take, per step, the
input ``gust = (alpha_gust_wing, alpha_gust_tail, u_gust)`` of shape ``(N, 3)``:
gust angles of attack (rad, ``w_g / V``; positive ``w_g`` is *upward* air, which
raises the angle of attack) at the wing now and at the tail after the tail delay,
and the headwind ``u_gust`` in units of ``v_n`` (added to the airspeed). This
module produces that input. It is held constant over one control step
(zero-order hold), so everything here is sampled once per env step of ``dt_s``.

Three models, combined additively by :class:`Disturbances`:

* **Triangular gust** (the gust note's Eq. 1): ``alpha_g(t) = a (r(t) - 2 r(t - T_I)
  + r(t - 2 T_I))`` with the ramp ``r(t) = max(t, 0)``. Modelled as a *frozen spatial
  profile* of vertical gust velocity (a tent of half-width ``L = V T_I``) that the
  craft flies through, so the wing meets it at its c.g. position ``x`` and the tail
  at ``x - l_t`` (the delay ``T = l_t / V`` of the note's Eq. 3, exact at constant
  speed). :func:`triangular_gust_from_note` converts the note's ``(a, T_I)``.
* **1-cosine discrete gust** (CS-25.341 shape): ``U(s) = (U_ds/2)(1 - cos(pi s/H))``
  for ``0 <= s <= 2H``, vertical by default or horizontal (headwind).
* **Dryden continuous turbulence**, MIL-F-8785C low-altitude form, vertical ``w``
  and (optionally) longitudinal ``u``; see :class:`DrydenDiscrete`.

Positions are in the note's length unit ``s_n`` (like the state's ``x``); gust
amplitudes in m/s, gust widths in metres (as in the regulations).

Determinism: all randomness enters as standard normals of shape
``(N, noise_dim)`` passed by the caller, or drawn from one
:class:`numpy.random.Generator` per env (:class:`PerEnvNoise`, used when
:meth:`Disturbances.reset` is given ``rngs``). The per-step arithmetic is written
as elementwise NumPy operations in a fixed order (no BLAS matrix products, no
reductions across envs), so a batch of ``N`` envs is bit-identical to ``N``
batches of one with the same noise.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.integrate import quad
from scipy.linalg import LinAlgError, cholesky, expm, solve_continuous_lyapunov

from .params import VehicleParams

FT = 0.3048
"""Metres per foot."""
KT = 1852.0 / 3600.0
"""Metres per second per knot."""

LEVELS: tuple[str, ...] = ("none", "light", "moderate", "severe")
"""Turbulence levels; ``W20`` (wind speed at 20 ft) of 0/15/30/45 kt."""
W20_KT: dict[str, float] = {"none": 0.0, "light": 15.0, "moderate": 30.0, "severe": 45.0}

H_MIN_FT = 10.0
"""Heights below this are clamped for the turbulence scales (as JSBSim does)."""
H_MAX_FT = 1000.0
"""Upper end of the MIL-F-8785C low-altitude model."""

GUST_KINDS: tuple[str, ...] = ("triangular", "1-cosine")
GUST_COMPONENTS: tuple[str, ...] = ("vertical", "horizontal")

_MIN_AIRSPEED_ND = 1e-3  # guards w/V against a (broken) zero airspeed


# -- validation ------------------------------------------------------------------------------
def _finite(name: str, value: float, lo: float = -math.inf, hi: float = math.inf, *,
            lo_open: bool = False, hi_open: bool = False) -> float:
    """``float(value)`` or ``ValueError`` naming ``name`` and the allowed range."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        v = math.nan
    ok = math.isfinite(v) and (v > lo if lo_open else v >= lo) and (v < hi if hi_open else v <= hi)
    if not ok:
        left = "(" if lo_open else "["
        right = ")" if hi_open else "]"
        raise ValueError(f"{name} must be a finite number in {left}{lo:g}, {hi:g}{right}, "
                         f"got {value!r}")
    return v


def _finite_array(name: str, value, shape: tuple[int, ...] | None = None, *,
                  positive: bool = False) -> np.ndarray:
    a = np.asarray(value, dtype=float)
    if shape is not None and a.shape != shape:
        try:
            a = np.broadcast_to(a, shape)
        except ValueError:
            raise ValueError(f"{name} must have shape {shape}, got {a.shape}") from None
    if not np.isfinite(a).all():
        raise ValueError(f"{name} must be finite (no NaN/inf)")
    if positive and not (a > 0).all():
        raise ValueError(f"{name} must be > 0, in (0, inf)")
    return a


def _choice(name: str, value: str, allowed: Sequence[str]) -> str:
    if value not in allowed:
        raise ValueError(f"{name} must be one of {tuple(allowed)}, got {value!r}")
    return value


# -- discrete gust shapes ----------------------------------------------------------------------
def _tent(u: np.ndarray) -> np.ndarray:
    """Normalised triangle on ``u = s/L``: 0 at u <= 0, 1 at u = 1, 0 at u >= 2 (exactly)."""
    return np.maximum(1.0 - np.abs(u - 1.0), 0.0)


def _one_minus_cos(u: np.ndarray) -> np.ndarray:
    """Normalised ``(1 - cos(pi u))/2`` on ``0 <= u <= 2``, exactly 0 elsewhere."""
    return np.where((u >= 0.0) & (u <= 2.0), 0.5 * (1.0 - np.cos(np.pi * u)), 0.0)


def _gust_shape(u: np.ndarray, is_cos: np.ndarray, any_cos: bool, any_tri: bool) -> np.ndarray:
    """Per-slot shape: 1-cosine where ``is_cos``, triangular elsewhere."""
    if not any_cos:
        return _tent(u)
    if not any_tri:
        return _one_minus_cos(u)
    return np.where(is_cos, _one_minus_cos(u), _tent(u))


def triangular_profile(s, half_width: float) -> np.ndarray:
    """Triangular gust shape of Eq. 1 in space, peak 1.

    ``(r(s) - 2 r(s - L) + r(s - 2L)) / L`` with ``r = max(., 0)``: rises linearly
    from 0 at ``s = 0`` to 1 at ``s = L``, back to 0 at ``2L`` and 0 outside.

    Args:
        s: distance into the gust (any length unit, array-like).
        half_width: ``L`` in the same unit, > 0.
    """
    L = _finite("half_width", half_width, 0.0, math.inf, lo_open=True)
    return _tent(np.asarray(s, dtype=float) / L)


def one_minus_cosine_profile(s, gradient_distance: float) -> np.ndarray:
    """1-cosine gust shape (CS-25.341), peak 1 at ``s = H``, zero outside ``[0, 2H]``.

    Args:
        s: distance into the gust (any length unit, array-like).
        gradient_distance: ``H`` in the same unit, > 0.
    """
    H = _finite("gradient_distance", gradient_distance, 0.0, math.inf, lo_open=True)
    return _one_minus_cos(np.asarray(s, dtype=float) / H)


def triangular_gust_from_note(a: float, t_i: float, speed_nd: float,
                              params: VehicleParams) -> tuple[float, float]:
    """Convert the note's triangular gust ``(a, T_I)`` into its frozen spatial form.

    The note gives the gust angle of attack in time, ``alpha_g(tau) = a (r(tau) -
    2 r(tau - T_I) + r(tau - 2 T_I))``, peak ``a T_I``, for a craft at speed ``V``.
    The same air, frozen in space, is a tent of vertical velocity of peak
    ``w = a T_I V`` and half-width ``L = V T_I``.

    Args:
        a: slope of ``alpha_g`` per unit nondimensional time ``tau`` (rad per tau;
            may be negative for a downdraft).
        t_i: ``T_I``, nondimensional time to cross the half-width (tau), > 0.
        speed_nd: the craft's speed ``V/v_n`` at which the note's gust is defined, > 0.
        params: vehicle (for ``v_n`` and ``s_n``).

    Returns:
        ``(amplitude_mps, half_width_m)`` for :meth:`Disturbances.schedule_gust`
        with ``kind="triangular"``.
    """
    a = _finite("a", a)
    t_i = _finite("t_i", t_i, 0.0, math.inf, lo_open=True)
    v = _finite("speed_nd", speed_nd, 0.0, math.inf, lo_open=True)
    return a * t_i * v * params.v_n, v * t_i * params.s_n


# -- Dryden turbulence ----------------------------------------------------------------------
@dataclass(frozen=True)
class DrydenScales:
    """MIL-F-8785C low-altitude intensities (m/s) and scale lengths (m)."""

    sigma_w: float
    sigma_u: float
    length_w: float
    length_u: float
    height_ft: float  # the (clamped) height the scales were computed at


def dryden_scales(level: str, height_m: float) -> DrydenScales:
    """Low-altitude Dryden intensities and scale lengths (MIL-F-8785C).

    ``sigma_w = 0.1 W20``, ``L_w = h``, ``sigma_u = sigma_w / (0.177 + 0.000823 h)^0.4``,
    ``L_u = h / (0.177 + 0.000823 h)^1.2``, with ``h`` in ft and ``W20`` = 0/15/30/45 kt
    for none/light/moderate/severe.

    Validity: the model is specified for ``h`` below 1000 ft. At WIG heights (a
    metre or so) ``L_w = h`` collapses, so ``h`` is clamped to >= 10 ft as in JSBSim;
    below 10 ft the scales are therefore constant (``L_w = 3.05 m``, ``L_u ~ 23 m``),
    which is an extrapolation of the specification, not a surface-layer model.

    Args:
        level: one of :data:`LEVELS`.
        height_m: height above ground in metres, in [0, 304.8] (1000 ft).
    """
    _choice("level", level, LEVELS)
    h_m = _finite("height_m", height_m, 0.0, H_MAX_FT * FT)
    h = min(max(h_m / FT, H_MIN_FT), H_MAX_FT)
    sigma_w = 0.1 * W20_KT[level] * KT
    k = 0.177 + 0.000823 * h
    return DrydenScales(sigma_w=sigma_w, sigma_u=sigma_w / k**0.4, length_w=h * FT,
                        length_u=h / k**1.2 * FT, height_ft=h)


def dryden_psd(omega, sigma: float, length: float, speed: float,
               component: str = "w") -> np.ndarray:
    """Theoretical Dryden PSD, **one-sided in rad/s** (integral over [0, inf) = sigma^2).

    ``w``: ``sigma^2 (L/(pi V)) (1 + 3 (L omega/V)^2) / (1 + (L omega/V)^2)^2``;
    ``u``: ``sigma^2 (2L/(pi V)) / (1 + (L omega/V)^2)``. Units (m/s)^2 per rad/s.
    """
    _choice("component", component, ("w", "u"))
    b = length / speed
    x2 = (b * np.asarray(omega, dtype=float)) ** 2
    if component == "w":
        return sigma**2 * b / np.pi * (1.0 + 3.0 * x2) / (1.0 + x2) ** 2
    return sigma**2 * 2.0 * b / np.pi / (1.0 + x2)


def van_loan(a: np.ndarray, g: np.ndarray, q_c: float | np.ndarray,
             dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact discretisation of ``dx/dt = A x + G n`` with white ``n`` of intensity ``Q``.

    ``E[n(t) n(t')^T] = Q delta(t - t')``. Returns ``(Phi, Q_d)`` with
    ``Phi = expm(A dt)`` and ``Q_d = int_0^dt expm(A s) G Q G^T expm(A s)^T ds``, from
    one matrix exponential (Van Loan 1978): ``expm([[-A, G Q G^T], [0, A^T]] dt) =
    [[., Phi^-1 Q_d], [0, Phi^T]]``.
    """
    a = np.atleast_2d(np.asarray(a, dtype=float))
    g = np.asarray(g, dtype=float).reshape(a.shape[0], -1)
    q = np.atleast_2d(np.asarray(q_c, dtype=float))
    n = a.shape[0]
    m = np.zeros((2 * n, 2 * n))
    m[:n, :n] = -a
    m[:n, n:] = g @ q @ g.T
    m[n:, n:] = a.T
    e = expm(m * dt)
    phi = e[n:, n:].T
    qd = phi @ e[:n, n:]
    return phi, 0.5 * (qd + qd.T)


def _psd_factor(m: np.ndarray) -> np.ndarray:
    """``F`` with ``F F^T = m``: lower-triangular Cholesky, or an eigen factor if singular."""
    try:
        return cholesky(m, lower=True)
    except LinAlgError:
        w, v = np.linalg.eigh(m)
        return v * np.sqrt(np.maximum(w, 0.0))


def span_filter_time_constant(span_m: float, speed_mps: float) -> float:
    """``T_b = 4 b / (pi V)`` (s): time constant of the span-averaging filter.

    The span-averaging time constant of MIL-F-8785C's rolling-gust filter ``H_p``,
    here applied to the span-averaged vertical (heave) gust: ``1 / (1 + T_b s)``.
    """
    b = _finite("span_m", span_m, 0.0, math.inf, lo_open=True)
    v = _finite("speed_mps", speed_mps, 0.0, math.inf, lo_open=True)
    return 4.0 * b / (math.pi * v)


def span_averaged_w_variance(sigma: float, length: float, speed: float, t_b: float) -> float:
    """``int_0^inf Phi_w(omega) / (1 + (T_b omega)^2) d omega`` by quadrature ((m/s)^2).

    The stationary variance of the span-averaged vertical gust (``sigma^2`` at
    ``T_b = 0``). Integrated in ``theta = atan(b omega)``, ``b = L/V``, on ``[0, pi/2]``.
    """
    b = length / speed
    if t_b == 0.0:
        return sigma**2

    def f(theta: float) -> float:
        x = math.tan(theta)  # b omega; d omega = (1 + x^2) / b d theta
        return (sigma**2 / math.pi * (1.0 + 3.0 * x * x) / (1.0 + x * x)
                / (1.0 + (t_b * x / b) ** 2))

    val, _ = quad(f, 0.0, 0.5 * math.pi, epsabs=0.0, epsrel=1e-12, limit=200)
    return val


@dataclass(frozen=True, eq=False)
class DrydenDiscrete:
    """Dryden shaping filters, discretised exactly for one step ``dt_s``.

    ``w`` is the output of ``H_w(s) = sigma_w sqrt(L_w/(pi V)) (1 + sqrt(3) b s)/(1 + b
    s)^2``, ``b = L_w/V``, in controllable canonical form (states 0, 1), and ``u`` of
    ``H_u(s) = sigma_u sqrt(2 L_u/(pi V)) / (1 + b_u s)`` (1 state, the last). Both are
    driven by independent continuous white noise of two-sided intensity ``pi``
    (``E[n(t) n(t')] = pi delta(t - t')``): that is the intensity for which these
    filters give the one-sided (rad/s) spectra of :func:`dryden_psd` and the variances
    ``sigma^2`` (checked at construction against the Lyapunov solution).

    **Span averaging** (``span_m = b_s > 0``): the point ``w`` is passed through
    ``1 / (1 + T_b s)``, ``T_b = 4 b_s / (pi V)`` (:func:`span_filter_time_constant`),
    one more state ``x2`` with ``dx2/dt = (w_point - x2) / T_b`` and ``w = x2``: the
    effective vertical gust on the wing. This is an *approximation*: MIL-F-8785C uses
    this time constant in its rolling-gust filter ``H_p``; applied here to the
    span-averaged heave gust it models the averaging out over the wing of eddies
    smaller than the span, which a point gust overstates grossly when ``L_w``
    (clamped to 10 ft = 3.05 m at WIG heights) is shorter than the span. Its
    spectrum is ``Phi_w(omega) / (1 + (T_b omega)^2)`` and its variance
    ``sigma_w_eff^2 < sigma_w^2`` (:attr:`sigma_w_eff`; checked at construction against
    :func:`span_averaged_w_variance`). The state is then ``(x0, x1, x2[, u])``,
    ``k`` = 4 with ``u`` (3 without); without span averaging ``k`` = 3 (2).

    Discretisation: ``x[n+1] = Phi x[n] + F e[n]`` with ``Phi = expm(A dt)``, ``Q_d``
    from :func:`van_loan`, ``F = chol(Q_d)`` and ``e[n]`` ``k`` standard normals, so the
    samples ``w[n] = c_w . x[n]`` are *exact* samples of the continuous process at any
    ``dt`` (not a zero-order hold of a discrete noise sequence); the span filter is part
    of ``A`` before discretisation. Where ``dt >> L/V`` overflows Van Loan's
    exponential, ``Q_d = P - Phi P Phi^T`` (``P`` stationary) is used. Time scales use
    the constant reference speed ``V`` (frozen turbulence, Taylor's hypothesis).
    """

    scales: DrydenScales
    speed_mps: float
    dt_s: float
    phi: np.ndarray  # (k, k)
    chol_qd: np.ndarray  # (k, k) factor of Q_d (lower triangular Cholesky)
    chol_p: np.ndarray  # (k, k) factor of the stationary covariance
    c_w: np.ndarray  # (k,) w = c_w . x (m/s), span-averaged when span_m > 0
    c_u: np.ndarray  # (k,) u = c_u . x (m/s); zeros if no longitudinal component
    a: np.ndarray  # continuous state matrix (k, k), per second
    p: np.ndarray  # stationary covariance (k, k)
    span_m: float = 0.0  # span of the averaging filter (0: point gust)
    t_b_s: float = 0.0  # T_b = 4 span / (pi V), s (0: off)

    @property
    def k(self) -> int:
        """Number of filter states (= noise dimension)."""
        return self.phi.shape[0]

    @property
    def T_b(self) -> float:
        """Span-averaging time constant ``4 b / (pi V)`` in s (0 when off)."""
        return self.t_b_s

    @property
    def sigma_w_eff(self) -> float:
        """RMS (m/s) of the output ``w``: ``sigma_w`` without span averaging, less with."""
        return math.sqrt(float(self.c_w @ self.p @ self.c_w))

    @property
    def sigma_reduction(self) -> float:
        """``sigma_w_eff / sigma_w``."""
        return self.sigma_w_eff / self.scales.sigma_w

    @classmethod
    def build(cls, level: str, speed_mps: float, dt_s: float, height_m: float = 0.0,
              longitudinal: bool = True, *, span_m: float = 0.0) -> DrydenDiscrete:
        """Filters for ``level`` at reference speed ``speed_mps`` (m/s), step ``dt_s`` (s).

        ``height_m`` sets the scale lengths (:func:`dryden_scales`, clamped to >= 10 ft).
        ``span_m`` > 0 adds the span-averaging filter ``1/(1 + T_b s)`` on ``w``
        (``T_b = 4 span / (pi V)``); 0 (default) keeps the point gust.
        """
        _choice("level", level, LEVELS)
        if level == "none":
            raise ValueError("level must be one of ('light', 'moderate', 'severe') for "
                             "DrydenDiscrete, got 'none'")
        speed = _finite("speed_mps", speed_mps, 0.0, math.inf, lo_open=True)
        dt = _finite("dt_s", dt_s, 0.0, 60.0, lo_open=True)
        span = _finite("span_m", span_m, 0.0, math.inf)
        sc = dryden_scales(level, height_m)
        nw = 3 if span > 0.0 else 2  # states of the w block
        k = nw + 1 if longitudinal else nw
        a = np.zeros((k, k))
        g = np.zeros((k, k))
        c_w = np.zeros(k)
        c_u = np.zeros(k)
        bw = sc.length_w / speed
        kw = sc.sigma_w * math.sqrt(sc.length_w / (math.pi * speed))
        a[0, 1] = 1.0
        a[1, 0] = -1.0 / bw**2
        a[1, 1] = -2.0 / bw
        g[1, 0] = 1.0
        cw0 = kw / bw**2
        cw1 = kw * math.sqrt(3.0) / bw
        t_b = 0.0
        if span > 0.0:
            t_b = span_filter_time_constant(span, speed)
            # dx2/dt = (w_point - x2) / T_b, w_point = cw0 x0 + cw1 x1; w = x2.
            a[2, 0] = cw0 / t_b
            a[2, 1] = cw1 / t_b
            a[2, 2] = -1.0 / t_b
            c_w[2] = 1.0
        else:
            c_w[0] = cw0
            c_w[1] = cw1
        if longitudinal:
            bu = sc.length_u / speed
            ku = sc.sigma_u * math.sqrt(2.0 * sc.length_u / (math.pi * speed))
            a[nw, nw] = -1.0 / bu
            g[nw, nw] = 1.0
            c_u[nw] = ku / bu
        q = math.pi * np.eye(k)
        gqg = g @ q @ g.T
        p = solve_continuous_lyapunov(a, -gqg)
        p = 0.5 * (p + p.T)
        with np.errstate(over="ignore", invalid="ignore"):
            _, qd = van_loan(a, g, q, dt)
        phi = expm(a * dt)
        if span > 0.0:
            # x2 does not feed back into the Dryden states: these are exact zeros (the
            # envs rely on the structure).
            phi[0, 2] = phi[1, 2] = 0.0
        # For dt >> L/V, expm(-A dt) in Van Loan's block overflows; then use the identity
        # Q_d = P - Phi P Phi^T (exact for a stable time-invariant filter).
        qd_stat = p - phi @ p @ phi.T
        if not (np.isfinite(qd).all() and np.allclose(qd, qd_stat, rtol=1e-6,
                                                     atol=1e-9 * np.abs(p).max())):
            qd = 0.5 * (qd_stat + qd_stat.T)
        var_w = c_w @ p @ c_w
        var_ref = span_averaged_w_variance(sc.sigma_w, sc.length_w, speed, t_b)
        if not math.isclose(var_w, var_ref, rel_tol=1e-7):  # pragma: no cover
            raise AssertionError(f"Dryden w filter variance {var_w} != {var_ref}")
        for arr in (phi, qd, p):
            arr.setflags(write=False)
        return cls(scales=sc, speed_mps=speed, dt_s=dt, phi=phi, chol_qd=_psd_factor(qd),
                   chol_p=_psd_factor(p), c_w=c_w, c_u=c_u, a=a, p=p, span_m=span, t_b_s=t_b)


# -- noise -----------------------------------------------------------------------------------
class PerEnvNoise:
    """Standard-normal rows from one :class:`numpy.random.Generator` per env.

    Each env draws blocks of ``block_steps`` rows of ``dim`` normals from its own
    generator (``rng.standard_normal((block_steps, dim))``), so env ``i``'s stream
    depends only on its generator: a batch with generators seeded ``s_0..s_{N-1}``
    gives bit-identically the rows of ``N`` single-env instances with the same seeds.
    Refills loop over the (few) envs whose block ran out, once per ``block_steps``
    steps per env; the per-step path is one gather.

    Memory: ``n_envs * block_steps * dim * 8`` bytes (12 MiB for 4096 x 128 x 3). Drawing the
    normals costs about 12 ns each, i.e. ~150 us per step for 4096 envs x 3.
    """

    def __init__(self, n_envs: int, dim: int, block_steps: int = 128) -> None:
        self.n_envs = _int_range("n_envs", n_envs, 1, 1 << 24)
        self.dim = _int_range("dim", dim, 1, 64)
        self.block_steps = _int_range("block_steps", block_steps, 1, 1 << 20)
        self._buf = np.zeros((self.n_envs * self.block_steps, self.dim))
        self._cursor = np.zeros(self.n_envs, dtype=np.intp)
        self._base = np.arange(self.n_envs, dtype=np.intp) * self.block_steps
        self._flat = np.empty(self.n_envs, dtype=np.intp)
        self._rows = np.empty((self.n_envs, self.dim))
        self._gens: list[np.random.Generator | None] = [None] * self.n_envs
        self._n_ready = 0

    @property
    def ready(self) -> bool:
        """Whether every env has a generator."""
        return self._n_ready == self.n_envs

    def _refill(self, i: int) -> None:
        b = self.block_steps
        self._gens[i].standard_normal(out=self._buf[i * b:(i + 1) * b])
        self._cursor[i] = 0

    def seed(self, env_ids: np.ndarray, rngs: Sequence[np.random.Generator]) -> None:
        """Install one generator per env in ``env_ids`` and draw its first block."""
        if len(rngs) != len(env_ids):
            raise ValueError(f"rngs must have one Generator per reset env ({len(env_ids)}), "
                             f"got {len(rngs)}")
        for i, rng in zip(env_ids, rngs, strict=True):
            if not isinstance(rng, np.random.Generator):
                raise ValueError(f"rngs must contain numpy.random.Generator, got {type(rng)}")
            if self._gens[int(i)] is None:
                self._n_ready += 1
            self._gens[int(i)] = rng
            self._refill(int(i))

    def draw_rows(self, env_ids: np.ndarray) -> np.ndarray:
        """Next row of each env in ``env_ids`` (only those envs advance), ``(len, dim)``."""
        out = np.empty((len(env_ids), self.dim))
        for j, i in enumerate(env_ids):
            i = int(i)
            if self._gens[i] is None:
                raise RuntimeError(f"env {i} has no generator: reset it with rngs")
            out[j] = self._buf[self._base[i] + self._cursor[i]]
            self._cursor[i] += 1
            if self._cursor[i] == self.block_steps:
                self._refill(i)
        return out

    def next(self) -> np.ndarray:
        """The next row of every env, ``(n_envs, dim)``; a buffer reused by the next call."""
        if not self.ready:
            raise RuntimeError("every env needs a generator: reset all envs with rngs, "
                               "or pass noise to step()")
        np.add(self._base, self._cursor, out=self._flat)
        np.take(self._buf, self._flat, axis=0, out=self._rows)
        self._cursor += 1
        full = np.flatnonzero(self._cursor == self.block_steps)
        for i in full:
            self._refill(int(i))
        return self._rows


def _int_range(name: str, value, lo: int, hi: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or not lo <= value <= hi:
        raise ValueError(f"{name} must be an integer in [{lo}, {hi}], got {value!r}")
    return int(value)


# -- combined model --------------------------------------------------------------------------
class Disturbances:
    """Discrete gusts plus Dryden turbulence for ``n_envs`` envs, as the model's gust input.

    Per env step (every ``dt_s`` seconds) call :meth:`step` with the envs' downrange
    positions ``x`` (units ``s_n``, the state's ``x``) and speeds ``v`` (units ``v_n``,
    the state's ``v``); it returns the ``(N, 3)`` input ``(alpha_gust_wing,
    alpha_gust_tail, u_gust)`` for the *coming* step, to be held over it.

    * Discrete gusts are frozen in space: the wing (c.g.) samples them at ``x``, the
      tail at ``x - l_t/s_n`` (``l_t = tail_arm_over_c * chord``), so the tail delay is
      exactly ``l_t / V`` at constant speed and follows the real speed otherwise.
      Horizontal gusts are headwinds at the c.g.
    * Turbulence is a function of time (frozen turbulence at the constant reference
      speed ``speed_ref_mps``, default the reference trim ``v_ref * v_n``): its time
      scales ``L/V`` are fixed at construction, as are its scale lengths (at
      ``scale_height_m``, default 0, i.e. the 10 ft clamp, which covers WIG flight
      below 3 m). The tail sees the wing's turbulent ``w`` delayed by
      ``T = l_t / speed_ref``, linearly interpolated from a short ring buffer of the
      per-step samples (after a reset the history is filled with the initial value).
    * ``alpha = w / V_air`` (small angles) with ``V_air = v + u_gust``, the airspeed
      the equations of motion use; ``u_gust = u / v_n`` (positive = headwind).

    Randomness: turbulence consumes ``noise_dim`` standard normals per env per step
    (0 with ``level="none"``), passed to :meth:`step` as ``noise`` of shape
    ``(N, noise_dim)``, or, with ``noise=None``, taken from per-env generators given
    to :meth:`reset` (``rngs``; see :class:`PerEnvNoise`). Same noise -> bit-identical
    output, and rows of a batch are independent of the other rows.

    The returned arrays are internal buffers, overwritten by the next :meth:`step`:
    copy them to keep them.

    Args:
        params: the vehicle.
        n_envs: number of envs ``N`` >= 1.
        dt_s: env step in seconds, in (0, 60].
        level: turbulence level, one of :data:`LEVELS`.
        longitudinal: include the Dryden ``u`` component (headwind).
        scale_height_m: height (m, [0, 304.8]) for the Dryden scales, clamped to >= 10 ft.
        span_m: wing span (m) for the span-averaging filter of the vertical turbulence
            (:class:`DrydenDiscrete`); 0 (default) = point gust. The tail sees the
            span-averaged ``w`` delayed.
        speed_ref_mps: reference airspeed for turbulence time scales and the tail delay
            of turbulence; default ``params.v_ref * params.v_n``.
        max_gusts: discrete gusts that can be pending per env at once.
        noise_block: rows pre-drawn per env by the generator convenience.
    """

    def __init__(self, params: VehicleParams, n_envs: int, dt_s: float, level: str = "none",
                 *, longitudinal: bool = True, scale_height_m: float = 0.0,
                 speed_ref_mps: float | None = None, max_gusts: int = 4,
                 noise_block: int = 128, span_m: float = 0.0) -> None:
        if not isinstance(params, VehicleParams):
            raise ValueError(f"params must be a VehicleParams, got {type(params)}")
        self.params = params
        self.n_envs = n = _int_range("n_envs", n_envs, 1, 1 << 24)
        self.dt_s = _finite("dt_s", dt_s, 0.0, 60.0, lo_open=True)
        self.level = _choice("level", level, LEVELS)
        self.max_gusts = _int_range("max_gusts", max_gusts, 1, 64)
        v_ref = params.v_ref * params.v_n if speed_ref_mps is None else speed_ref_mps
        self.speed_ref_mps = _finite("speed_ref_mps", v_ref, 0.0, math.inf, lo_open=True)
        self._v_n = params.v_n
        self._s_n = params.s_n
        self._tail_nd = params.tail_arm_over_c * params.chord / params.s_n
        self.tail_delay_s = params.tail_arm_over_c * params.chord / self.speed_ref_mps

        # Turbulence.
        self.scale_height_m = _finite("scale_height_m", scale_height_m, 0.0, H_MAX_FT * FT)
        self.span_m = _finite("span_m", span_m, 0.0, math.inf)
        self.turbulence: DrydenDiscrete | None = None
        k = 0
        if level != "none":
            self.turbulence = DrydenDiscrete.build(level, self.speed_ref_mps, self.dt_s,
                                                   self.scale_height_m, bool(longitudinal),
                                                   span_m=self.span_m)
            k = self.turbulence.k
        self.noise_dim = k
        self._s = np.zeros((k, n))
        self._s_new = np.zeros((k, n))
        self._tmp = np.empty(n)
        self._tmp2 = np.empty(n)
        if k:
            tb = self.turbulence
            # Nonzero terms only, in a fixed order: (row, [(col, coef)], [(col, coef)]).
            self._terms = [
                (i, [(j, float(tb.phi[i, j])) for j in range(k) if tb.phi[i, j] != 0.0],
                 [(j, float(tb.chol_qd[i, j])) for j in range(k) if tb.chol_qd[i, j] != 0.0])
                for i in range(k)
            ]
            self._cw = [(j, float(tb.c_w[j])) for j in range(k) if tb.c_w[j] != 0.0]
            self._cu = [(j, float(tb.c_u[j])) for j in range(k) if tb.c_u[j] != 0.0]
            self._cp = [[(j, float(tb.chol_p[i, j])) for j in range(k) if tb.chol_p[i, j] != 0.0]
                        for i in range(k)]
            lag = self.tail_delay_s / self.dt_s
            self._lag_m = math.floor(lag)
            self._lag_f = lag - self._lag_m
            self._hist = np.zeros((self._lag_m + 2, n))
            self._ptr = 0
            self._noise = PerEnvNoise(n, k, noise_block)

        # Discrete gusts: slots (G, N).
        g = self.max_gusts
        # Inactive slots keep zero amplitudes, so they add exact zeros.
        self._g_active = np.zeros((g, n), dtype=bool)
        self._g_cos = np.zeros((g, n), dtype=bool)  # kind: False triangular, True 1-cosine
        self._g_start = np.zeros((g, n))
        self._g_amp_v = np.zeros((g, n))  # vertical amplitude (m/s)
        self._g_amp_h = np.zeros((g, n))  # horizontal amplitude (m/s)
        self._g_inv_width = np.ones((g, n))  # 1 / half-width, per s_n
        self._any_gust = False

        self._last_x = np.zeros(n)
        self._vel = np.zeros((n, 3))
        self._out = np.zeros((n, 3))
        self._w_wing = np.zeros(n)
        self._w_tail = np.zeros(n)
        self._u = np.zeros(n)

    # -- helpers ---------------------------------------------------------------------------
    def _env_ids(self, env_ids) -> np.ndarray:
        n = self.n_envs
        if env_ids is None:
            return np.arange(n)
        a = np.asarray(env_ids)
        if a.dtype == bool:
            if a.shape != (n,):
                raise ValueError(f"env_ids as a mask must have shape ({n},), got {a.shape}")
            return np.flatnonzero(a)
        a = np.atleast_1d(a)
        if a.ndim != 1 or not np.issubdtype(a.dtype, np.integer):
            raise ValueError("env_ids must be None, an int, a sequence of ints or a bool mask")
        if a.size and (a.min() < 0 or a.max() >= n):
            raise ValueError(f"env_ids must lie in [0, {n - 1}], got {a.tolist()}")
        if np.unique(a).size != a.size:
            raise ValueError(f"env_ids must not repeat, got {a.tolist()}")
        return a.astype(np.intp)

    def _per_env(self, name: str, value, ids: np.ndarray) -> np.ndarray:
        """``value`` for the envs ``ids``: a scalar, one per id, or a full ``(N,)`` array."""
        a = np.asarray(value, dtype=float)
        if a.ndim == 1 and a.shape[0] == self.n_envs and ids.size != self.n_envs:
            a = a[ids]
        return np.array(_finite_array(name, a, (ids.size,)))

    # -- public API ------------------------------------------------------------------------
    def reset(self, env_ids=None, x_nd=0.0, *, rngs: Sequence[np.random.Generator] | None = None,
              init_noise=None) -> None:
        """Reset the envs ``env_ids`` (None = all, int, ints or a bool mask of shape ``(N,)``).

        Clears their pending gusts and restarts their turbulence. The turbulence state
        is drawn from its stationary distribution using ``noise_dim`` standard normals
        per env: from ``rngs`` (one Generator per reset env, installed for later
        ``step(noise=None)`` calls too), or from ``init_noise`` ``(len(env_ids),
        noise_dim)``; with neither, it starts from zero (turbulence builds up within
        a few ``L/V``).

        Args:
            env_ids: which envs.
            x_nd: their downrange positions (units ``s_n``): scalar, one per env reset,
                or an ``(N,)`` array (reset rows picked).
            rngs: per-env generators, in the order of ``env_ids``.
            init_noise: explicit standard normals for the stationary start.
        """
        ids = self._env_ids(env_ids)
        self._last_x[ids] = self._per_env("x_nd", x_nd, ids)
        self._clear(ids)
        self._vel[ids] = 0.0
        self._out[ids] = 0.0
        k = self.noise_dim
        if not k:
            if rngs is not None and len(rngs) != ids.size:
                raise ValueError(f"rngs must have one Generator per reset env ({ids.size}), "
                                 f"got {len(rngs)}")
            return
        if rngs is not None and init_noise is not None:
            raise ValueError("pass rngs or init_noise, not both")
        if rngs is not None:
            self._noise.seed(ids, list(rngs))
            e = self._noise.draw_rows(ids)
        elif init_noise is not None:
            e = _finite_array("init_noise", init_noise)
            if e.shape != (ids.size, k):
                raise ValueError(f"init_noise must have shape ({ids.size}, {k}), got {e.shape}")
        else:
            e = None
        if e is None:
            self._s[:, ids] = 0.0
        else:
            for i in range(k):
                acc = np.zeros(ids.size)
                for j, c in self._cp[i]:
                    acc = acc + c * e[:, j]
                self._s[i, ids] = acc
        w0 = np.zeros(ids.size)
        for j, c in self._cw:
            w0 = w0 + c * self._s[j, ids]
        self._hist[:, ids] = w0

    def schedule_gust(self, env_ids, kind: str, amplitude_mps, half_width_m, *,
                      start_x_nd=None, start_delay_s=None,
                      component: str = "vertical") -> None:
        """Schedule a discrete gust in each env of ``env_ids``.

        Args:
            env_ids: int, ints or a bool mask.
            kind: ``"triangular"`` (Eq. 1 of the gust note; see
                :func:`triangular_gust_from_note`) or ``"1-cosine"`` (CS-25.341).
            amplitude_mps: peak gust velocity (m/s; ``U_ds`` for 1-cosine); positive is
                upward (vertical) or a headwind (horizontal). Scalar or one per env.
            half_width_m: half the gust length in metres, > 0: ``L = V T_I`` (triangular),
                the gradient distance ``H`` (1-cosine). Scalar or one per env.
            start_x_nd: downrange position (units ``s_n``) of the gust's leading edge;
                the wing enters it when ``x`` reaches it.
            start_delay_s: alternatively, the leading edge is placed
                ``start_delay_s * speed_ref_mps`` metres ahead of the env's last known
                position (last ``step``/``reset``), i.e. met after about that many seconds.
            component: ``"vertical"`` or ``"horizontal"`` (headwind, at the c.g.).
        """
        ids = self._env_ids(env_ids)
        _choice("kind", kind, GUST_KINDS)
        _choice("component", component, GUST_COMPONENTS)
        if (start_x_nd is None) == (start_delay_s is None):
            raise ValueError("give exactly one of start_x_nd or start_delay_s")
        amp = self._per_env("amplitude_mps", amplitude_mps, ids)
        width = self._per_env("half_width_m", half_width_m, ids)
        if not (width > 0).all():
            raise ValueError(f"half_width_m must be > 0, in (0, inf), got {width.tolist()}")
        if start_x_nd is not None:
            start = self._per_env("start_x_nd", start_x_nd, ids)
        else:
            delay = self._per_env("start_delay_s", start_delay_s, ids)
            if (delay < 0).any():
                raise ValueError(f"start_delay_s must be >= 0, in [0, inf), got {delay.tolist()}")
            start = self._last_x[ids] + delay * (self.speed_ref_mps / self._s_n)
        free = ~self._g_active[:, ids]
        if not free.any(axis=0).all():
            raise ValueError(f"max_gusts={self.max_gusts} pending gusts per env exceeded")
        slot = np.argmax(free, axis=0)
        horizontal = component == "horizontal"
        self._g_active[slot, ids] = True
        self._g_cos[slot, ids] = kind == "1-cosine"
        self._g_start[slot, ids] = start
        self._g_amp_v[slot, ids] = 0.0 if horizontal else amp
        self._g_amp_h[slot, ids] = amp if horizontal else 0.0
        self._g_inv_width[slot, ids] = self._s_n / width
        self._any_gust = True

    def clear_gusts(self, env_ids=None) -> None:
        """Cancel the pending discrete gusts of ``env_ids`` (None = all)."""
        self._clear(self._env_ids(env_ids))

    def _clear(self, ids: np.ndarray) -> None:
        self._g_active[:, ids] = False
        self._g_cos[:, ids] = False
        self._g_amp_v[:, ids] = 0.0
        self._g_amp_h[:, ids] = 0.0
        self._any_gust = bool(self._g_active.any())


    def step(self, x_nd, speed_nd, noise=None) -> np.ndarray:
        """The model's gust input for the coming step, ``(N, 3)``.

        Args:
            x_nd: downrange positions ``x / s_n`` of the c.g., shape ``(N,)``.
            speed_nd: speeds ``V / v_n`` (the state's ``v``), shape ``(N,)``.
            noise: standard normals ``(N, noise_dim)`` for the turbulence update, or
                None to use the generators given to :meth:`reset`. Ignored (may be
                None) when ``noise_dim == 0``.

        Returns:
            ``(alpha_gust_wing, alpha_gust_tail, u_gust)`` per env (rad, rad, ``/v_n``);
            an internal buffer. The gust velocities in m/s are in
            :attr:`gust_velocities_mps`.
        """
        n = self.n_envs
        x = np.asarray(x_nd, dtype=float)
        v = np.asarray(speed_nd, dtype=float)
        if x.shape != (n,) or not np.isfinite(x).all():
            raise ValueError(f"x_nd must be a finite array of shape ({n},)")
        if v.shape != (n,) or not np.isfinite(v).all():
            raise ValueError(f"speed_nd must be a finite array of shape ({n},)")
        self._last_x[:] = x
        w_wing, w_tail, u = self._w_wing, self._w_tail, self._u
        tmp = self._tmp

        k = self.noise_dim
        if k:
            if noise is None:
                e = self._noise.next()
            else:
                e = np.asarray(noise, dtype=float)
                if e.shape != (n, k) or not np.isfinite(e).all():
                    raise ValueError(f"noise must be a finite array of shape ({n}, {k})")
            s, s_new = self._s, self._s_new
            # Outputs at the current state.
            w_wing.fill(0.0)
            for j, c in self._cw:
                np.multiply(s[j], c, out=tmp)
                np.add(w_wing, tmp, out=w_wing)
            u.fill(0.0)
            for j, c in self._cu:
                np.multiply(s[j], c, out=tmp)
                np.add(u, tmp, out=u)
            hist = self._hist
            hlen = hist.shape[0]
            self._ptr = p = (self._ptr + 1) % hlen
            hist[p] = w_wing
            f = self._lag_f
            np.multiply(hist[(p - self._lag_m) % hlen], 1.0 - f, out=w_tail)
            np.multiply(hist[(p - self._lag_m - 1) % hlen], f, out=tmp)
            np.add(w_tail, tmp, out=w_tail)
            # State update x <- Phi x + F e.
            for i, phi_terms, f_terms in self._terms:
                row = s_new[i]
                row.fill(0.0)
                for j, c in phi_terms:
                    np.multiply(s[j], c, out=tmp)
                    np.add(row, tmp, out=row)
                for j, c in f_terms:
                    np.multiply(e[:, j], c, out=tmp)
                    np.add(row, tmp, out=row)
            self._s, self._s_new = s_new, s
        else:
            w_wing.fill(0.0)
            w_tail.fill(0.0)
            u.fill(0.0)

        if self._any_gust:
            # Slots fill from 0, so only the prefix up to the last slot in use matters.
            r = int(np.flatnonzero(self._g_active.any(axis=1))[-1]) + 1
            act = self._g_active[:r]
            is_cos = self._g_cos[:r]
            inv_w = self._g_inv_width[:r]
            amp_v, amp_h = self._g_amp_v[:r], self._g_amp_h[:r]
            any_cos = bool((is_cos & act).any())
            any_tri = bool((~is_cos & act).any())
            sw = x - self._g_start[:r]
            sw *= inv_w  # distance into the gust / half-width, at the wing
            st = sw - self._tail_nd * inv_w  # at the tail
            shape_w = _gust_shape(sw, is_cos, any_cos, any_tri)
            shape_t = _gust_shape(st, is_cos, any_cos, any_tri)
            vert_w = shape_w * amp_v
            horiz_w = shape_w * amp_h
            vert_t = shape_t * amp_v
            for gi in range(r):
                np.add(w_wing, vert_w[gi], out=w_wing)
                np.add(w_tail, vert_t[gi], out=w_tail)
                np.add(u, horiz_w[gi], out=u)
            # A gust is done once the tail is past its trailing edge.
            done = act & (st > 2.0)
            if done.any():
                act &= ~done
                amp_v[done] = 0.0
                amp_h[done] = 0.0
                self._any_gust = bool(self._g_active.any())

        vel, out = self._vel, self._out
        vel[:, 0] = w_wing
        vel[:, 1] = w_tail
        vel[:, 2] = u
        np.multiply(u, 1.0 / self._v_n, out=tmp)
        out[:, 2] = tmp
        va = self._tmp2
        np.add(v, tmp, out=va)
        np.maximum(va, _MIN_AIRSPEED_ND, out=va)
        np.multiply(va, self._v_n, out=va)
        np.divide(w_wing, va, out=tmp)
        out[:, 0] = tmp
        np.divide(w_tail, va, out=tmp)
        out[:, 1] = tmp
        return out

    @property
    def gust_velocities_mps(self) -> np.ndarray:
        """``(N, 3)``: vertical gust at the wing, at the tail (m/s, up positive) and
        headwind (m/s), as used by the last :meth:`step` (an internal buffer)."""
        return self._vel
