"""Episode metrics and the report statistics of eval.py.

Two layers:

* the **report statistics** of ``eval.py`` (:func:`row_stats`): each row of the report
  summarises the episodes of one (task, controller, row) from the raw per-episode file
  (``episodes.csv.gz``, one row per episode as :meth:`agents.batch_rollout.BatchOutcome.rows`
  gives it; ``docs/evaluation.md``);
* the **trajectory metrics** of one recorded episode (:class:`Trajectory`,
  :func:`episode_metrics`, :func:`aggregate`), for traces and settling analyses.

Definitions (the glossary of the documentation site, ``docs/glossary.md``, is generated
from this list, one entry per column of ``agents.evaluation.COLUMNS``):

* ``success`` - share of episodes that ended successfully: the env's ``info["success"]``
  on the last step (the task's rule: reached the time limit, not terminated, and held or
  captured the target as the task asks); in the report with its Wilson score 95 %
  interval (:func:`wilson_interval`).
* ``early_end`` - share of episodes terminated before the time limit (``terminated``), with
  its Wilson 95 % interval; the report splits them by cause (``info["end_cause"]``, the
  names of ``wig_gym.envs.END_CAUSES``) and into those within the first
  :data:`WARMUP_S` seconds (the warm-up window) and after.
* ``surface_contact`` - share of episodes that ended in surface contact (the env's flag),
  with its Wilson 95 % interval.
* ``return`` - sum of rewards over the episode, averaged over episodes.
* ``return_ci`` - 95 % confidence interval of the mean return: Student's t interval
  ``mean +- t(0.975, n-1) s / sqrt(n)`` (:func:`mean_ci`), stored as ``return_ci_low``
  and ``return_ci_high``.
* ``cvar10`` - conditional value at risk of the return at 10 %: the mean return of the
  worst ``ceil(0.1 n)`` episodes (:func:`cvar`).
* ``cost`` - the safety cost (the sum of the env's per-step ``info["cost"]``: steps spent
  in an unsafe condition), averaged over episodes.
* ``rms_height_error_m`` - root mean square of ``h - ref`` over the steps flown, m,
  averaged over episodes.
* ``action_change`` - mean over steps of ``|a_t - a_{t-1}|^2`` (summed over components,
  actions in [-1, 1]; the first action is compared with the applied one before the first
  step), averaged over episodes: the batched rollout's ``mean_sq_action_change``.
* ``settling_time_s`` - (trajectory metric) time from the last change of the reference (or
  the start) until ``|h - ref|`` enters and stays within ``band_m`` (0.1 chord) to the
  end, s; NaN (shown ``-``) if it never does, and averaged over the episodes that settle.
* ``overshoot_m`` - (trajectory metric) the largest excursion beyond the last reference, in
  the direction of the step towards it (``max(0, max(sign(ref - h_0) (h - ref)))`` over
  that segment), where ``h_0`` is the height when the reference last changed, m.
* ``control_effort`` - (trajectory metric) mean over steps of the squared action, summed
  over components (actions in [-1, 1]).
* ``control_variation`` - (trajectory metric) mean over steps of ``|a_t - a_{t-1}|``, summed
  over components (the first action is compared with the second).

:func:`aggregate` gives the trajectory metrics' means with ``settled_share`` (share of
episodes that settle), ``length_s`` (mean episode length) and ``episodes``, and a
percentile-bootstrap CI of the mean return (:func:`bootstrap_ci`).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

#: The warm-up window, s: early ends at or before this time are reported apart from the
#: later ones (the start transient against the flight itself).
WARMUP_S = 10.0
#: The share of worst episodes of :func:`cvar` in the report.
CVAR_ALPHA = 0.1


@dataclass
class Trajectory:
    """One recorded episode: per-step arrays after each step and end-of-episode flags.

    Attributes:
        t: time after each step, s.
        h: c.g. height after each step, m.
        ref: commanded height after each step, m.
        actions: the actions sent, ``(steps, action_dim)``, in [-1, 1].
        rewards: the rewards.
        success: the env's ``info["success"]`` on the last step.
        surface_contact: whether the episode ended in surface contact.
        terminated: whether it was terminated (not truncated).
        extra: further per-step info entries (``pitch_deg``, ``throttle``, ...), or ``None``.
        h_start_m: height before the first step, m, or ``None``.
    """

    t: np.ndarray
    h: np.ndarray
    ref: np.ndarray
    actions: np.ndarray
    rewards: np.ndarray
    success: bool
    surface_contact: bool
    terminated: bool
    extra: dict[str, np.ndarray] | None = None
    h_start_m: float | None = None  # height before the first step

    def __post_init__(self) -> None:
        n = len(self.t)
        self.actions = np.asarray(self.actions, dtype=float).reshape(n, -1)
        for name in ("h", "ref", "rewards"):
            if len(getattr(self, name)) != n:
                raise ValueError(f"{name} must have one entry per step ({n}), "
                                 f"got {len(getattr(self, name))}")


def _last_segment(ref: np.ndarray) -> int:
    changes = np.nonzero(np.diff(ref) != 0)[0]
    return int(changes[-1] + 1) if len(changes) else 0


def settling_time(t: np.ndarray, err: np.ndarray, start: int, band: float) -> float:
    """Settling time of ``err`` after step ``start`` (the module docstring): from the
    last reference change (or 0) until ``|err|`` enters ``band`` for good, s; NaN if it
    never does (or is still outside on the last step).
    """
    if band <= 0:
        raise ValueError(f"band_m must be > 0, got {band!r}")
    outside = np.nonzero(np.abs(err[start:]) > band)[0]
    t0 = t[start - 1] if start > 0 else 0.0
    if len(outside) == 0:
        return float(t[start] - t0) if start < len(t) else float("nan")
    last = start + int(outside[-1])
    if last == len(t) - 1:
        return float("nan")
    return float(t[last + 1] - t0)


def episode_metrics(tr: Trajectory, band_m: float, h_start_m: float | None = None
                    ) -> dict[str, float]:
    """Metrics of one episode (see the module docstring). ``h_start_m``: height before the
    first step (for the overshoot of an episode whose reference never changes)."""
    err = tr.h - tr.ref
    start = _last_segment(tr.ref)
    if start > 0:
        h0 = tr.h[start - 1]
    else:
        h0 = tr.h[0] if h_start_m is None else h_start_m
    direction = np.sign(tr.ref[start] - h0)
    overshoot = float(max(0.0, np.max(direction * err[start:]))) if direction != 0 else 0.0
    a = tr.actions
    variation = float(np.mean(np.abs(np.diff(a, axis=0)).sum(axis=1))) if len(a) > 1 else 0.0
    return {
        "return": float(np.sum(tr.rewards)),
        "rms_height_error_m": float(np.sqrt(np.mean(err**2))),
        "success": float(tr.success),
        "surface_contact": float(tr.surface_contact),
        "settling_time_s": settling_time(tr.t, err, start, band_m),
        "overshoot_m": overshoot,
        "control_effort": float(np.mean(np.sum(a**2, axis=1))),
        "control_variation": variation,
        "length_s": float(tr.t[-1]) if len(tr.t) else 0.0,
    }


def bootstrap_ci(values: np.ndarray, confidence: float = 0.95, n_resamples: int = 2000,
                 seed: int = 0) -> tuple[float, float]:
    """Percentile-bootstrap confidence interval of the mean (scipy.stats.bootstrap)."""
    from scipy.stats import bootstrap

    x = np.asarray(values, dtype=float)
    x = x[np.isfinite(x)]
    if len(x) < 2 or np.all(x == x[0]):
        m = float(x.mean()) if len(x) else float("nan")
        return m, m
    res = bootstrap((x,), np.mean, confidence_level=confidence, n_resamples=n_resamples,
                    method="percentile", random_state=np.random.default_rng(seed))
    return float(res.confidence_interval.low), float(res.confidence_interval.high)


def aggregate(rows: list[dict[str, float]]) -> dict[str, float]:
    """Mean of each metric over episodes (NaN-aware for settling time), the success and
    contact rates, and a 95 % bootstrap CI of the mean return."""
    if not rows:
        raise ValueError("rows must hold at least one episode")
    keys = rows[0].keys()
    out: dict[str, float] = {}
    for k in keys:
        v = np.array([r[k] for r in rows], dtype=float)
        out[k] = float(np.nanmean(v)) if np.isfinite(v).any() else float("nan")
    lo, hi = bootstrap_ci(np.array([r["return"] for r in rows]))
    out["return_ci_low"], out["return_ci_high"] = lo, hi
    out["settled_share"] = float(np.mean([np.isfinite(r["settling_time_s"]) for r in rows]))
    out["episodes"] = float(len(rows))
    return out


# ----------------------------------------------------------------- report statistics
def _z(confidence: float) -> float:
    from scipy.stats import norm

    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence must be in (0, 1), got {confidence!r}")
    return float(norm.ppf(0.5 + confidence / 2.0))


def wilson_interval(k: int, n: int, confidence: float = 0.95) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion ``k / n`` (Wilson 1927; no
    continuity correction; statsmodels' ``proportion_confint(method="wilson")``,
    scipy's ``binomtest(k, n).proportion_ci(method="wilson")``):

    ``(p + z^2/2n -+ z sqrt(p (1 - p)/n + z^2/4n^2)) / (1 + z^2/n)``, ``p = k/n``, ``z``
    the normal quantile of ``(1 + confidence)/2``. ``(nan, nan)`` for ``n = 0``; raises
    ValueError unless ``0 <= k <= n``.
    """
    if n < 0 or k < 0 or k > n:
        raise ValueError(f"need 0 <= k <= n, got k={k!r}, n={n!r}")
    if n == 0:
        return float("nan"), float("nan")
    z = _z(confidence)
    p = k / n
    z2n = z * z / n
    centre = (p + z2n / 2.0) / (1.0 + z2n)
    half = z * math.sqrt(p * (1.0 - p) / n + z2n / (4.0 * n)) / (1.0 + z2n)
    # Exact at the ends (rounding can leave 1e-17 outside [0, 1]).
    lo = 0.0 if k == 0 else max(0.0, centre - half)
    hi = 1.0 if k == n else min(1.0, centre + half)
    return lo, hi


def mean_ci(values: Sequence[float] | np.ndarray, confidence: float = 0.95
            ) -> tuple[float, float]:
    """Student's t confidence interval of the mean: ``mean +- t s / sqrt(n)`` with the
    sample standard deviation ``s`` (``ddof=1``) and ``t`` the ``(1 + confidence)/2``
    quantile with ``n - 1`` degrees of freedom; ``(mean, mean)`` for fewer than two
    values or no spread, ``(nan, nan)`` for none."""
    from scipy.stats import t as student_t

    x = np.asarray(values, dtype=float)
    if len(x) == 0:
        return float("nan"), float("nan")
    m = float(x.mean())
    if len(x) < 2 or np.all(x == x[0]):
        return m, m
    half = float(student_t.ppf(0.5 + confidence / 2.0, len(x) - 1)
                 * x.std(ddof=1) / math.sqrt(len(x)))
    return m - half, m + half


def cvar(values: Sequence[float] | np.ndarray, alpha: float = CVAR_ALPHA) -> float:
    """Conditional value at risk of a return (higher is better) at level ``alpha``: the
    mean of the worst ``ceil(alpha n)`` values (at least one); NaN for no values."""
    if not 0.0 < alpha <= 1.0:
        raise ValueError(f"alpha must be in (0, 1], got {alpha!r}")
    x = np.sort(np.asarray(values, dtype=float))
    if len(x) == 0:
        return float("nan")
    k = max(1, math.ceil(alpha * len(x) - 1e-9))
    return float(x[:k].mean())


def _rate(prefix: str, flags: np.ndarray, out: dict[str, Any]) -> None:
    k, n = int(flags.sum()), len(flags)
    lo, hi = wilson_interval(k, n)
    out[prefix] = k / n
    out[f"{prefix}_count"] = k
    out[f"{prefix}_ci_low"], out[f"{prefix}_ci_high"] = lo, hi


def row_stats(episodes: Iterable[Mapping[str, Any]], warmup_s: float = WARMUP_S,
              alpha: float = CVAR_ALPHA) -> dict[str, Any]:
    """The report statistics of one row from its raw episodes (dicts with the keys of
    the raw file: ``success``, ``terminated``, ``surface_contact``, ``returns``, ``cost``,
    ``rms_height_error_m``, ``mean_sq_action_change``, ``t_end_s`` and ``end_cause_name``).

    Returns ``episodes``; for ``success``, ``early_end``, ``surface_contact``,
    ``early_end_warmup`` (terminated at ``t <= warmup_s``) and ``early_end_after``: the
    rate, ``<key>_count`` and the Wilson 95 % interval ``<key>_ci_low``/``_ci_high``;
    ``early_end_causes`` (cause name -> count of early ends, most frequent first);
    ``return`` with its t interval ``return_ci_low``/``_high``; ``cvar10``; the means
    ``cost``, ``rms_height_error_m``, ``action_change`` and ``min_clearance_m`` (where
    present). Raises ValueError for no episodes."""
    eps = list(episodes)
    if not eps:
        raise ValueError("episodes must hold at least one episode")

    def col(key: str) -> np.ndarray:
        return np.array([e[key] for e in eps], dtype=float)

    out: dict[str, Any] = {"episodes": len(eps)}
    term = col("terminated") > 0
    _rate("success", col("success") > 0, out)
    _rate("early_end", term, out)
    _rate("surface_contact", col("surface_contact") > 0, out)
    t_end = col("t_end_s")
    _rate("early_end_warmup", term & (t_end <= warmup_s), out)
    _rate("early_end_after", term & (t_end > warmup_s), out)
    causes: dict[str, int] = {}
    for e, t in zip(eps, term, strict=True):
        if t:
            name = str(e.get("end_cause_name") or "none")
            causes[name] = causes.get(name, 0) + 1
    out["early_end_causes"] = dict(sorted(causes.items(), key=lambda kv: (-kv[1], kv[0])))
    ret = col("returns")
    out["return"] = float(ret.mean())
    out["return_ci_low"], out["return_ci_high"] = mean_ci(ret)
    out["cvar10"] = cvar(ret, alpha)
    out["cost"] = float(col("cost").mean())
    out["rms_height_error_m"] = float(col("rms_height_error_m").mean())
    out["action_change"] = float(col("mean_sq_action_change").mean())
    if all("min_clearance_m" in e for e in eps):
        out["min_clearance_m"] = float(col("min_clearance_m").mean())
    return out
