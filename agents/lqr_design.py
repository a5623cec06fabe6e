"""Gain-scheduled LQR design from wig-gym's own linearisation (no environment needed).

Plant: the nonlinear model linearised at level trim, ``x = (v, gamma, theta, q, z)``
(nondimensional, per tau), augmented with the integral of the height error
``xi' = h/c - h_ref/c = mu z - h_ref/c`` for zero steady-state error. Inputs
``(throttle, elevator)``.

Choice: a *discrete* LQR at the environment step (ZOH discretisation by the matrix
exponential, ``scipy.linalg.solve_discrete_are``), because the controller acts at
10 Hz and the P-branch and short period are not far from that rate.

Weights by Bryson's rule, ``Q_ii = 1/x_i,max^2``, ``R_jj = 1/u_j,max^2``, with the
maxima stated in :data:`BRYSON_MAX` (acceptable excursions, not tuned on any test
episode). The integral state's maximum is the height tolerance times the integral
time constant we accept (``0.05 c * 5 tau``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.linalg import expm, solve_discrete_are

from wig_gym.physics import DEFAULT_DT_SECONDS, X113, VehicleParams, linearize, trim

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

#: Scheduling heights (chords): geometric from 0.08 to 4 c.
SCHEDULE_HEIGHTS: np.ndarray = np.geomspace(0.08, 4.0, 25)


@dataclass(frozen=True)
class LQRSchedule:
    """Gains ``K[i]`` (2x6) and trims at ``heights[i]``; ``u = u_trim - K (x - x_trim)``."""

    heights: np.ndarray
    gains: np.ndarray  # (n, 2, 6)
    x_trim: np.ndarray  # (n, 5)
    u_trim: np.ndarray  # (n, 2)
    closed_loop_eigs: np.ndarray  # (n, 6) discrete-time eigenvalues
    dt_tau: float

    def at(self, h_over_c: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Gain, trim state and trim control linearly interpolated in log height."""
        lh = np.log(np.clip(h_over_c, self.heights[0], self.heights[-1]))
        lx = np.log(self.heights)
        j = int(np.clip(np.searchsorted(lx, lh) - 1, 0, len(lx) - 2))
        w = (lh - lx[j]) / (lx[j + 1] - lx[j])
        mix = lambda a: (1 - w) * a[j] + w * a[j + 1]  # noqa: E731
        return mix(self.gains), mix(self.x_trim), mix(self.u_trim)


def _weights(params: VehicleParams) -> tuple[np.ndarray, np.ndarray]:
    b = BRYSON_MAX
    xmax = np.array([b["v"], b["gamma"], b["theta"], b["q"], b["h"] / params.mu, b["int_h"]])
    umax = np.array([b["throttle"], b["elevator"]])
    return np.diag(1.0 / xmax**2), np.diag(1.0 / umax**2)


def design_point(h_over_c: float, params: VehicleParams = X113,
                 dt_seconds: float = DEFAULT_DT_SECONDS):
    """Discrete LQR at one height: ``(K, x_trim, u_trim, closed-loop eigenvalues)``."""
    t = trim(h_over_c, params)
    a, b = linearize(t)
    n = 6
    aa = np.zeros((n, n))
    aa[:5, :5] = a
    aa[5, 4] = params.mu  # xi' = mu z - h_ref
    ba = np.zeros((n, 2))
    ba[:5] = b
    dt = dt_seconds / params.t_n
    m = np.zeros((n + 2, n + 2))
    m[:n, :n] = aa * dt
    m[:n, n:] = ba * dt
    e = expm(m)
    ad, bd = e[:n, :n], e[:n, n:]
    q, r = _weights(params)
    p = solve_discrete_are(ad, bd, q, r)
    k = np.linalg.solve(r + bd.T @ p @ bd, bd.T @ p @ ad)
    eig = np.linalg.eigvals(ad - bd @ k)
    return k, np.array(t.state[:5]), np.array(t.control), eig


def design_schedule(params: VehicleParams = X113, heights: np.ndarray = SCHEDULE_HEIGHTS,
                    dt_seconds: float = DEFAULT_DT_SECONDS) -> LQRSchedule:
    """Design the gain schedule over ``heights`` (chords)."""
    rows = [design_point(float(h), params, dt_seconds) for h in heights]
    return LQRSchedule(heights=np.asarray(heights, dtype=float),
                       gains=np.array([r[0] for r in rows]),
                       x_trim=np.array([r[1] for r in rows]),
                       u_trim=np.array([r[2] for r in rows]),
                       closed_loop_eigs=np.array([r[3] for r in rows]),
                       dt_tau=dt_seconds / params.t_n)
