"""Linear time-varying MPC baseline (``make_controller("mpc", env)``) on the LQG's own
linearisation and state/gust estimate, solved as a convex QP with OSQP.

**What it is.** :class:`MPC` subclasses :class:`~agents.controllers.LQR`: every step the
LQR's own Kalman filter (nonlinear predict, scheduled correction, gust states), command
shaper, speed command and LQR action run unchanged (``LQR.control``), and the LQR action
is kept as the *fallback*. Then, per env row, a QP plans the next ``horizon`` steps on the
augmented linear model ``(x - x_trim, xi, s, d)`` of :func:`agents.lqr_design.discretise`
(plant, height-error integral, Dryden gust states, tail delay line):

* **Re-linearisation**: the model ``(A, B)`` is the design point at the *current
  estimated height* ``mu z_hat`` and speed command (the LQR schedule's 25 heights x 2
  speeds, interpolated in log height and speed exactly as the LQR's gains are), held
  over the horizon (not re-linearised along the predicted trajectory). Trims are the
  LQR's, at the shaped height command.
* **Closed-loop (pre-stabilised) prediction**: ``u_k = u_trim - K x_k + v_k`` with ``K``
  the LQR gain of the MPC's weights and ``v_k`` the decision variables; with the terminal
  cost the Riccati solution ``P``, the finite-horizon LQ cost equals (dual-mode
  identity) ``x_0' P x_0 + sum_k v_k' (R + B' P B) v_k``, so the QP's cost is that
  block-diagonal quadratic in ``v`` and the unconstrained MPC *is* the LQR (``v = 0``).
  The MPC departs from the LQR only where a constraint binds.
* **Constraints** over ``k = 1..N`` (predicted states) and ``k = 0..N-1`` (inputs):
    * surface clearance, as the env defines it (:func:`wig_gym.physics.dynamics.clearance`:
      trailing edge ``h - te sin(theta)`` and bow ``h + nose sin(theta)``), linearised in
      ``h`` and ``theta`` about the current pitch estimate, **hard**, and tightened:
      ``clearance_k >= z sqrt(c' P_k c + sigma_sea^2)`` where ``P_k`` is the Kalman
      filter's steady-state a-posteriori error covariance (plant and gust states)
      propagated over the horizon through the pre-stabilised model, ``P_{k+1} = A_cl P_k
      A_cl' + W`` (``W``: the filter's process noise, the design turbulence's Dryden
      ``F F'`` on the gust states included), and ``sigma_sea = H_s / 4`` of the design
      conditions' sea (the surface under the stern / bow, which nothing predicts;
      :func:`design_sea_sigma_c`). ``z`` is stated in ``agents/mpc_params.json`` (tuned;
      for a Gaussian error, ``z`` is the one-sided per-step chance level ``Phi(z)``);
    * angle of attack ``theta - gamma`` (the limiters' calm-air alpha) within
      ``[alpha_floor(), alpha_limit(params)]``, **soft** (one slack per step, exact L1
      plus quadratic penalty);
    * throttle in ``[0, 1]``, elevator within ``+-elevator_limit``, hard.
* **Solver**: OSQP (operator splitting for convex QPs), one problem object per env row,
  set up once with a fixed sparsity pattern and then ``update(Px, Ax, l, u)`` each step
  (warm-started from the row's last solution). The problem is a convex QP - a linear
  model, linear constraints, a quadratic cost - so a QP solver is all it needs; a
  nonlinear programming stack (CasADi with ipopt) would be needed only for nonlinear MPC
  (the nonlinear model or the exact ``sin`` in the clearance inside the optimisation).
* **Fallback**: any solve whose status is not ``solved`` (primal/dual infeasible, the
  iteration limit, ``solved inaccurate``) flies the LQR action of this step (its alpha
  limiter included) and is counted per row: :attr:`MPC.solves`,
  :attr:`MPC.infeasible_count`, :attr:`MPC.nonconverged_count` (cumulative per row since
  the batch size last changed or :meth:`MPC.reset_counters`); :attr:`MPC.last_prediction`
  holds each row's predicted trajectories of its last solve (clearances, margins, alpha,
  inputs) for checking that the constraints hold in its own predictions.
* **Integral anti-windup**: the height integral holds while a clearance constraint keeps
  the craft above the command (or the alpha constraint keeps it from climbing / descending
  to it), as the LQR's does while its alpha limiter acts.

The weights, horizon and tightening are in ``agents/mpc_params.json`` (per task, with how
they were chosen); the keywords of :class:`MPC` override them. WIGThrustAltitude-v0
(throttle only) is not supported: ``make_controller("mpc", ...)`` raises ValueError.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np
import osqp
import scipy.sparse as sp
from scipy.linalg import solve_discrete_are

from wig_gym.envs import constants as C
from wig_gym.physics import X113, VehicleParams

from .controllers import LQR, alpha_floor, alpha_limit
from .lqr_design import (
    N_S,
    N_X,
    WEIGHT_KEYS,
    DesignTurbulence,
    _plant,
    design_conditions,
    estimator_model,
    lqr_weights,
)

PARAMS_FILE = Path(__file__).resolve().parent / "mpc_params.json"
#: Tasks the MPC flies (two controls).
SUPPORTED_TASKS: tuple[str, ...] = ("WIGHeight-v0", "WIGFlare-v0")
#: Parameters where the params file has no entry (stated defaults).
MPC_DEFAULTS: dict[str, float] = {
    "horizon": 20,  # steps (2 s at 10 Hz)
    "z": 3.5,  # clearance tightening, standard deviations
    "clearance_from": 6,  # first predicted step (k) with the clearance constraint
    "q_h_scale": 1.0,  # the MPC's height weight over the LQR's tuned q_h
    "slack_l1": 1.0e4,  # alpha slack penalty per rad (exact-penalty term)
    "slack_l2": 1.0e6,  # alpha slack penalty per rad^2
    "eps": 1.0e-4,  # OSQP eps_abs = eps_rel
    "max_iter": 1000,  # OSQP iteration limit (reached: a non-converged solve)
}
_STATUS_SOLVED = int(osqp.SolverStatus.OSQP_SOLVED)
_STATUS_INFEASIBLE = {int(osqp.SolverStatus.OSQP_PRIMAL_INFEASIBLE),
                      int(osqp.SolverStatus.OSQP_PRIMAL_INFEASIBLE_INACCURATE)}


def mpc_params(task: str | None, path: Path | str = PARAMS_FILE) -> dict[str, float]:
    """The MPC parameters of ``task`` from the params file, :data:`MPC_DEFAULTS` for what
    it lacks (a missing file or task: the defaults)."""
    out = dict(MPC_DEFAULTS)
    p = Path(path)
    if p.exists():
        data = json.loads(p.read_text())
        entry = data.get("controllers", {}).get(task or "", {})
        out.update(entry.get("params", {}))
    return out


def design_sea_sigma_c(spec: object, params: VehicleParams = X113) -> float:
    """``H_s / 4`` (chords) of the sea of the design conditions ``spec`` (the forms
    :func:`agents.lqr_design.design_turbulence` takes; a :class:`DesignTurbulence` says
    nothing of the sea: 0)."""
    if isinstance(spec, DesignTurbulence):
        return 0.0
    _, cond = design_conditions(spec)
    if cond.sea is None:
        return 0.0
    return float(cond.sea.hs_m) / 4.0 / params.chord


@lru_cache(maxsize=16)
def _tables(params: VehicleParams, dt_s: float, ratios: tuple[float, float],
            heights: tuple[float, ...], turbulence: DesignTurbulence,
            weights: tuple[float, ...]) -> dict[str, np.ndarray]:
    """Per speed (2) and height: the augmented ``A``, ``B``, the MPC's LQR gain ``K``,
    the QP Hessian block ``R + B' P B``, the estimator's a-posteriori error covariance and
    its process noise embedded in the augmented state."""
    out: dict[str, list] = {k: [] for k in ("a", "b", "k", "hess", "p0", "w")}
    for ratio in ratios:
        rows: dict[str, list] = {k: [] for k in out}
        for h in heights:
            _, dm, lg = _plant(float(h), params, float(dt_s), turbulence, float(ratio))
            a, b = dm.a, dm.b
            n = a.shape[0]
            q, r = lqr_weights(params, n, weights)
            p = solve_discrete_are(a, b, q, r)
            hess = r + b.T @ p @ b
            k = np.linalg.solve(hess, b.T @ p @ a)
            ae, _ = estimator_model(dm)
            prior = solve_discrete_are(ae.T, dm.c.T, dm.qn, dm.rn)
            post = prior - lg @ dm.c @ prior
            idx = np.r_[0:N_X, N_X + 1:N_X + 1 + N_S]
            p0 = np.zeros((n, n))
            p0[np.ix_(idx, idx)] = 0.5 * (post + post.T)
            w = np.zeros((n, n))
            w[np.ix_(idx, idx)] = dm.qn
            for key, val in zip(("a", "b", "k", "hess", "p0", "w"), (a, b, k, hess, p0, w),
                                strict=True):
                rows[key].append(val)
        for key in out:
            out[key].append(np.array(rows[key]))
    return {k: np.array(v) for k, v in out.items()}


def _check_number(name: str, value: Any, lo: float, hi: float, integer: bool = False
                  ) -> float:
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {value!r}") from None
    if not (math.isfinite(x) and lo <= x <= hi) or (integer and x != int(x)):
        kind = "an integer" if integer else "a number"
        raise ValueError(f"{name} must be {kind} in [{lo:g}, {hi:g}], got {value!r}")
    return int(x) if integer else x


class MPC(LQR):
    """Linear time-varying MPC on the LQG's model and estimate, solved with OSQP (see the
    module docstring). Keywords (default: ``agents/mpc_params.json``'s entry of ``task``,
    else :data:`MPC_DEFAULTS`): ``horizon`` (steps), ``z`` (clearance tightening in
    standard deviations), ``q_h_scale`` (height weight over the LQR's), ``sea_sigma_c``
    (sea allowance in chords; None: ``H_s/4`` of the design conditions), ``slack_l1``,
    ``slack_l2`` (alpha slack penalties), ``eps``, ``max_iter`` (OSQP). The LQR's keywords
    (``gains``, ``speed_ratio``, ``weights``, ``design_conditions``, ...) build the
    estimator and the fallback; ``ValueError`` naming a bad parameter."""

    name = "mpc"

    def __init__(self, params=X113, action_dim=2, dt_s=C.DT_S, schedule=None, gains=None, *,
                 task=None, speed_ratio=None, design_conditions=None, weights=None,
                 low_alpha_limit=True, horizon=None, z=None, q_h_scale=None,
                 clearance_from=None,
                 sea_sigma_c=None, slack_l1=None, slack_l2=None, eps=None, max_iter=None,
                 mpc_file=PARAMS_FILE):
        if action_dim != 2:
            raise ValueError("the MPC baseline supports WIGHeight-v0 and WIGFlare-v0 only "
                             "(elevator and throttle, action_dim 2); WIGThrustAltitude-v0 "
                             f"(throttle only) is not supported (action_dim {action_dim!r})")
        if task is not None and task not in SUPPORTED_TASKS:
            raise ValueError(f"the MPC baseline supports {SUPPORTED_TASKS} only, got task "
                             f"{task!r}")
        base = mpc_params(task, mpc_file)
        given = {"horizon": horizon, "z": z, "q_h_scale": q_h_scale,
                 "clearance_from": clearance_from, "slack_l1": slack_l1,
                 "slack_l2": slack_l2, "eps": eps, "max_iter": max_iter}
        cfg = {k: (base[k] if v is None else v) for k, v in given.items()}
        self.horizon = _check_number("horizon", cfg["horizon"], 2, 200, integer=True)
        self.z = _check_number("z", cfg["z"], 0.0, 10.0)
        self.clearance_from = _check_number("clearance_from", cfg["clearance_from"], 1,
                                            self.horizon, integer=True)
        self.q_h_scale = _check_number("q_h_scale", cfg["q_h_scale"], 1e-3, 1e3)
        self.slack_l1 = _check_number("slack_l1", cfg["slack_l1"], 1e-6, 1e12)
        self.slack_l2 = _check_number("slack_l2", cfg["slack_l2"], 1e-6, 1e12)
        self.eps = _check_number("eps", cfg["eps"], 1e-10, 1e-1)
        self.max_iter = _check_number("max_iter", cfg["max_iter"], 1, 1e6, integer=True)
        if sea_sigma_c is None:
            sea_sigma_c = design_sea_sigma_c(design_conditions, params)
        self.sea_sigma_c = _check_number("sea_sigma_c", sea_sigma_c, 0.0, 5.0)
        super().__init__(params, action_dim, dt_s, schedule, gains, task=task,
                         speed_ratio=speed_ratio, design_conditions=design_conditions,
                         weights=weights, low_alpha_limit=low_alpha_limit)
        lqr_w = weights
        if lqr_w is None:
            lqr_w = tuple(self.g[k] for k in WEIGHT_KEYS)
        elif isinstance(lqr_w, Mapping):
            lqr_w = tuple(float(lqr_w.get(k, 1.0)) for k in WEIGHT_KEYS)
        w = list(float(x) for x in lqr_w)
        w[WEIGHT_KEYS.index("q_h")] *= self.q_h_scale
        #: The LQR weight multipliers of the MPC's cost (the LQR's, ``q_h`` scaled).
        self.mpc_weights = tuple(w)
        s0 = self.schedule.schedules[0]
        self._tab = _tables(params, float(dt_s), tuple(float(r) for r in self.schedule.ratios),
                            tuple(float(h) for h in s0.heights), self.design, self.mpc_weights)
        self._n = self._tab["a"].shape[-1]
        self._te = params.cg_to_trailing_edge_over_c
        self._nose = C.NOSE_AHEAD_OF_CG_OVER_C
        self._a_lo, self._a_hi = alpha_floor(), alpha_limit(params)
        self._pattern()
        self.reset_counters(0)

    # -- bookkeeping ----------------------------------------------------------------
    def reset_counters(self, n: int | None = None) -> None:
        """Zero the per-row counters and drop the rows' OSQP problems (``n`` rows; None:
        the current number)."""
        n = len(self.solves) if n is None else n
        #: Per row: QPs solved (every step of every episode the row flew).
        self.solves = np.zeros(n, dtype=int)
        #: Per row: solves OSQP found primal infeasible (LQR fallback flown).
        self.infeasible_count = np.zeros(n, dtype=int)
        #: Per row: other unsuccessful solves (iteration limit, inaccurate: LQR fallback).
        self.nonconverged_count = np.zeros(n, dtype=int)
        #: Per row: the last solve's predictions (dict of arrays) or None.
        self.last_prediction: list[dict[str, Any] | None] = [None] * n
        self._problems: list[Any] = [None] * n

    @property
    def fallback_count(self) -> np.ndarray:
        """Per row: solves that fell back to the LQR action."""
        return self.infeasible_count + self.nonconverged_count

    def _pattern(self) -> None:
        """The QP's fixed sparsity: variables ``(v_0 .. v_{N-1}, s_1 .. s_N)``; rows
        stern, bow, alpha low, alpha high (k = 1..N), throttle, elevator (k = 0..N-1),
        slack >= 0."""
        nh = self.horizon
        nv = 2 * nh
        lower = np.tril(np.ones((nh, nh), dtype=bool))  # j <= r
        blk = np.kron(lower, np.ones((1, 2), dtype=bool))  # (N, 2N)
        strict = np.kron(np.tril(np.ones((nh, nh), dtype=bool), -1), np.ones((1, 2), bool))
        eye_s = np.eye(nh, dtype=bool)
        z_s = np.zeros((nh, nh), dtype=bool)
        thr_diag = np.zeros((nh, nv), dtype=bool)
        thr_diag[np.arange(nh), 2 * np.arange(nh)] = True
        el_diag = np.zeros((nh, nv), dtype=bool)
        el_diag[np.arange(nh), 2 * np.arange(nh) + 1] = True
        mask = np.block([
            [blk, z_s], [blk, z_s], [blk, eye_s], [blk, eye_s],
            [strict | thr_diag, z_s], [strict | el_diag, z_s],
            [np.zeros((nh, nv), dtype=bool), eye_s]])
        cols, rows = np.nonzero(mask.T)  # CSC order: by column, rows ascending
        self._a_rows, self._a_cols = rows, cols
        indptr = np.r_[0, np.cumsum(mask.sum(axis=0))]
        self._a_shape = mask.shape
        self._a_csc = (rows, indptr)
        # P (upper triangle): per step [H00; H01, H11], then the slack diagonal.
        pr, pc = [], []
        for j in range(nh):
            pr += [2 * j, 2 * j, 2 * j + 1]
            pc += [2 * j, 2 * j + 1, 2 * j + 1]
        pr += list(range(nv, nv + nh))
        pc += list(range(nv, nv + nh))
        order = np.lexsort((pr, pc))
        self._p_rows, self._p_cols = np.array(pr)[order], np.array(pc)[order]
        self._p_order = order
        self._gidx = np.maximum(np.arange(nh)[:, None] - np.arange(nh)[None, :], 0)
        self._gmask = lower

    def _interp(self, h_over_c: np.ndarray, vr: np.ndarray) -> dict[str, np.ndarray]:
        """The tables at every row's ``(h/c, speed command)`` (the LQR's interpolation)."""
        s0 = self.schedule.schedules[0]
        j, w = s0.weights(np.asarray(h_over_c, dtype=float))
        lam = self.schedule.blend(vr)
        out = {}
        for key, t in self._tab.items():
            shape = (-1,) + (1,) * (t.ndim - 2)
            ww, ll = w.reshape(shape), lam.reshape(shape)
            lo = t[0, j] + ll * (t[1, j] - t[0, j])
            hi = t[0, j + 1] + ll * (t[1, j + 1] - t[0, j + 1])
            out[key] = lo + ww * (hi - lo)
        return out

    # -- the QP ---------------------------------------------------------------------
    def build_qp(self, x0: np.ndarray, x_t: np.ndarray, u_t: np.ndarray, theta0: float,
                 m: Mapping[str, np.ndarray]) -> dict[str, Any]:
        """The QP data of one row: dense constraint matrix, bounds, Hessian values and what
        the predictions need (``x0`` the augmented deviation state, ``x_t``/``u_t`` the
        trims, ``theta0`` the pitch the clearance is linearised at, ``m`` the row's model
        tables)."""
        nh, n, p = self.horizon, self._n, self.params
        a, b, k = m["a"], m["b"], m["k"]
        acl = a - b @ k
        mu = p.mu
        ct, st = math.cos(theta0), math.sin(theta0)
        y = np.zeros((5, n))
        y[0, 4], y[0, 2] = mu, -self._te * ct  # trailing edge / hull step
        y[1, 4], y[1, 2] = mu, self._nose * ct  # bow
        y[2, 2], y[2, 1] = 1.0, -1.0  # alpha = theta - gamma
        y[3:5] = -k  # input deviation from trim before v
        t = np.empty((nh + 1, 5, n))
        t[0] = y
        for i in range(nh):
            t[i + 1] = t[i] @ acl
        g = t[:nh] @ b  # (N, 5, 2)
        f = t @ x0  # (N + 1, 5)
        dth = x_t[2] - theta0
        const = np.array([mu * x_t[4] - self._te * (st + ct * dth),
                          mu * x_t[4] + self._nose * (st + ct * dth),
                          x_t[2] - x_t[1]])
        # Tightening: c' P_k c, P_k = A^k P0 A^k' + sum_{i<k} A^i W A^i' (A = A_cl).
        tc = t[:, :2, :]  # (N + 1, 2, n)
        wq = np.einsum("icn,nm,icm->ic", tc[:nh], m["w"], tc[:nh])
        pq = np.einsum("icn,nm,icm->ic", tc[1:], m["p0"], tc[1:])
        var = np.cumsum(wq, axis=0) + pq  # (N, 2) for k = 1..N
        margin = self.z * np.sqrt(var + self.sea_sigma_c**2)
        gm = np.where(self._gmask[:, :, None, None], g[self._gidx], 0.0)  # (N, N, 5, 2)
        nv = 2 * nh
        blk = lambda c: gm[:, :, c, :].reshape(nh, nv)  # noqa: E731
        eye = np.eye(nh)
        zero = np.zeros((nh, nh))
        shift = np.zeros((nh, nv))
        thr = np.zeros((nh, nv))
        el = np.zeros((nh, nv))
        thr[1:] = blk(3)[:-1]
        el[1:] = blk(4)[:-1]
        thr[np.arange(nh), 2 * np.arange(nh)] = 1.0
        el[np.arange(nh), 2 * np.arange(nh) + 1] = 1.0
        dense = np.block([[blk(0), zero], [blk(1), zero], [blk(2), eye], [blk(2), -eye],
                          [thr, zero], [el, zero], [np.zeros_like(shift), eye]])
        inf = np.full(nh, np.inf)
        lim = p.elevator_limit
        fa = f[1:, 2] + const[2]
        off = np.arange(1, nh + 1) < self.clearance_from  # steps without the constraint
        lo = np.concatenate([np.where(off, -np.inf, margin[:, 0] - const[0] - f[1:, 0]),
                             np.where(off, -np.inf, margin[:, 1] - const[1] - f[1:, 1]),
                             self._a_lo - fa, -inf,
                             -u_t[0] - f[:nh, 3], -lim - u_t[1] - f[:nh, 4],
                             np.zeros(nh)])
        hi = np.concatenate([inf, inf, inf, self._a_hi - fa,
                             1.0 - u_t[0] - f[:nh, 3], lim - u_t[1] - f[:nh, 4], inf])
        h2 = 2.0 * m["hess"]
        pv = np.concatenate([np.tile([h2[0, 0], h2[0, 1], h2[1, 1]], nh),
                             np.full(nh, 2.0 * self.slack_l2)])[self._p_order]
        return {"dense": dense, "l": lo, "u": hi, "Px": pv, "f": f, "const": const,
                "margin": margin, "u_t": u_t}

    def _settings(self) -> dict[str, Any]:
        return {"verbose": False, "eps_abs": self.eps, "eps_rel": self.eps,
                "max_iter": self.max_iter, "polishing": False, "warm_starting": True}

    def solve_row(self, r: int, qp: Mapping[str, Any]) -> tuple[bool, np.ndarray, Any]:
        """Solve row ``r``'s QP (its reused OSQP problem); ``(ok, (throttle, elevator),
        result)``; counts the solve and its failure."""
        nh = self.horizon
        ax = qp["dense"][self._a_rows, self._a_cols]
        prob = self._problems[r]
        if prob is None:
            rows, indptr = self._a_csc
            a_mat = sp.csc_matrix((ax, rows, indptr), shape=self._a_shape)
            n_var = 3 * nh
            p_mat = sp.csc_matrix((qp["Px"], self._p_rows, np.r_[0, np.cumsum(
                np.bincount(self._p_cols, minlength=n_var))]), shape=(n_var, n_var))
            q = np.r_[np.zeros(2 * nh), np.full(nh, self.slack_l1)]
            prob = osqp.OSQP()
            prob.setup(p_mat, q, a_mat, qp["l"], qp["u"], **self._settings())
            self._problems[r] = prob
        else:
            prob.update(Px=qp["Px"], Ax=ax, l=qp["l"], u=qp["u"])
        res = prob.solve(raise_error=False)  # a failed solve is a counted fallback
        self.solves[r] += 1
        status = int(res.info.status_val)
        ok = status == _STATUS_SOLVED and res.x is not None and np.all(np.isfinite(res.x))
        if not ok:
            if status in _STATUS_INFEASIBLE:
                self.infeasible_count[r] += 1
            else:
                self.nonconverged_count[r] += 1
            return False, np.full(2, np.nan), res
        v = res.x
        f, u_t = qp["f"], qp["u_t"]
        u0 = np.array([u_t[0] + f[0, 3] + v[0], u_t[1] + f[0, 4] + v[1]])
        return True, u0, res

    def _record(self, r: int, qp: Mapping[str, Any], res: Any, ok: bool) -> dict[str, Any]:
        nh = self.horizon
        pred: dict[str, Any] = {"ok": ok, "status": str(res.info.status)}
        if ok:
            rows = qp["dense"] @ res.x
            f, c, u_t = qp["f"], qp["const"], qp["u_t"]
            sl = lambda i: rows[i * nh:(i + 1) * nh]  # noqa: E731
            pred.update({
                "clearance_stern_c": c[0] + f[1:, 0] + sl(0),
                "clearance_bow_c": c[1] + f[1:, 1] + sl(1),
                "margin_stern_c": qp["margin"][:, 0], "margin_bow_c": qp["margin"][:, 1],
                "alpha_rad": c[2] + f[1:, 2] + sl(2) - res.x[2 * nh:],  # without slack
                "alpha_slack_rad": res.x[2 * nh:].copy(),
                "throttle": u_t[0] + f[:nh, 3] + sl(4),
                "elevator_rad": u_t[1] + f[:nh, 4] + sl(5),
                "dual_clearance": res.y[:2 * nh].copy(),
            })
        self.last_prediction[r] = pred
        return pred

    def control(self, d, state):
        """The LQR's estimator, commands and fallback action (``LQR.control``), then one QP
        per row; rows whose solve fails fly the fallback."""
        xi_old = state[:, self._XI].copy()
        thr, el = super().control(d, state)
        xi_lqr = state[:, self._XI].copy()
        n = len(thr)
        if len(self.solves) != n:
            self.reset_counters(n)
        s = self.schedule
        cmd, vr = state[:, self._CMD], state[:, self._V]
        u_t, x_t = s.sample(cmd, vr, "u_trim", "x_trim")
        xh = state[:, self._X]
        x0 = np.column_stack([xh - x_t, xi_old, state[:, self._S], state[:, self._H + 1:]])
        tabs = self._interp(self.params.mu * xh[:, 4], vr)
        thr, el = np.array(thr, dtype=float), np.array(el, dtype=float)
        e = d["height"] - cmd
        xi = xi_lqr.copy()
        for r in range(n):
            m = {k: v[r] for k, v in tabs.items()}
            qp = self.build_qp(x0[r], x_t[r], u_t[r], float(xh[r, 2]), m)
            ok, u0, res = self.solve_row(r, qp)
            pred = self._record(r, qp, res, ok)
            if not ok:
                continue  # the LQR action and its integral update stay
            thr[r], el[r] = u0
            # Anti-windup: hold the integral while a constraint keeps the craft from the
            # command (clearance above it; alpha from climbing / descending to it).
            clear_active = bool(np.any(pred["dual_clearance"] < -1e-9))
            a_slack = bool(np.any(pred["alpha_slack_rad"] > 1e-6))
            hold = (clear_active and e[r] > 0.0) or a_slack
            xi[r] = xi_old[r] if hold else xi_old[r] + e[r] * self.dt_s / self.params.t_n
        state[:, self._XI] = np.clip(xi, -self._int_limit, self._int_limit)
        return thr, el

    def describe(self) -> dict[str, Any]:
        """The MPC's parameters (for files and logs)."""
        return {"horizon": self.horizon, "z": self.z, "q_h_scale": self.q_h_scale,
                "clearance_from": self.clearance_from,
                "sea_sigma_c": self.sea_sigma_c, "slack_l1": self.slack_l1,
                "slack_l2": self.slack_l2, "eps": self.eps, "max_iter": self.max_iter,
                "mpc_weights": dict(zip(WEIGHT_KEYS, self.mpc_weights, strict=True)),
                "alpha_range_rad": [self._a_lo, self._a_hi],
                "design_turbulence": self.design.describe()}


# ------------------------------------------------------------------------------ tuning
#: The tuning grid (the baselines' objective: mean return on the 64 tuning seeds 500,000+
#: of the task's default conditions; a grid, not Nelder-Mead, to stay within ~25 min).
TUNE_GRID: dict[str, tuple[float, ...]] = {"z": (2.5, 3.5, 4.5),
                                           "clearance_from": (4, 6, 8)}


def tune(task: str = "WIGFlare-v0", level: str | None = None, seeds: int = 64,
         path: Path | str = PARAMS_FILE, log: Any = None) -> dict[str, Any]:
    """Grid search of :data:`TUNE_GRID` on the mean return of ``seeds`` tuning episodes
    (``reset(seed=500_000 + i)``, :func:`agents.batch_rollout.run_batch`) of ``task`` at
    ``level`` (default: the task's default rung); writes the entry to ``path``."""
    import itertools
    import sys
    import time

    import gymnasium as gym

    import wig_gym

    from .batch_rollout import run_batch
    from .evaluation import default_level
    from .tune import TUNING_SEED0

    log = log or sys.stdout
    level = level or default_level(task)
    probe = gym.make(task, gust_level=level)
    t0 = time.perf_counter()
    trials = []
    keys = list(TUNE_GRID)
    for values in itertools.product(*(TUNE_GRID[k] for k in keys)):
        kw = dict(zip(keys, values, strict=True))
        t = time.perf_counter()
        from .controllers import make_controller

        ctl = make_controller("mpc", probe, mpc_file=path, **kw)
        out = run_batch(task, ctl, TUNING_SEED0, seeds, gust_level=level)
        row = {**kw, "mean_return": float(np.mean(out.returns)),
               "contact_rate": float(np.mean(out.surface_contact)),
               "fallbacks": int(ctl.fallback_count.sum()), "solves": int(ctl.solves.sum()),
               "wall_s": round(time.perf_counter() - t, 1)}
        trials.append(row)
        print(task, row, file=log, flush=True)
    best = max(trials, key=lambda r: r["mean_return"])
    params = dict(MPC_DEFAULTS)
    params.update({k: best[k] for k in keys})
    p = Path(path)
    data = json.loads(p.read_text()) if p.exists() else {}
    data.setdefault("controllers", {})[task] = {
        "params": params,
        "tuning": {"objective": "mean episode return", "method": "grid", "grid": TUNE_GRID,
                   "budget_evaluations": len(trials), "evaluations": len(trials),
                   "seeds": {"first": TUNING_SEED0, "count": seeds}, "level": level,
                   "objective_value": best["mean_return"], "trials": trials,
                   "wall_time_s": round(time.perf_counter() - t0, 1),
                   "wig_gym_version": wig_gym.__version__, "osqp_version": osqp.__version__},
    }
    p.write_text(json.dumps(data, indent=2) + "\n")
    probe.close()
    return data["controllers"][task]


if __name__ == "__main__":  # python -m agents.mpc [TASK]: the tuning grid
    import sys

    tune(*(sys.argv[1:2] or ["WIGFlare-v0"]))
