"""Rare surface-contact probabilities: subset simulation over an episode's random inputs.

An episode of a WIG env is a deterministic function of its random inputs (the start
uniforms, the sea's uniforms and the turbulence's normals, ``wig_gym.envs.noise``):
``reset(options={"noise": ...})`` plays the episode those numbers describe. Written as
standard normals ``z`` (uniforms ``u = Phi(z)``), the contact probability per episode is
``p = P(g(z) <= 0)`` with ``g`` the episode's lowest surface clearance (m; contact means
``g <= 0``). Counting contacts needs about ``100 / p`` episodes for a 10 % coefficient of
variation; below ``p ~ 1e-3`` that is out of reach.

**Subset simulation** (Au & Beck, Prob. Eng. Mech. 16(4), 2001) writes ``p`` as a product
of conditional probabilities of nested events ``g <= b_1``, ``g <= b_2``, ...,
``g <= 0``: level 0 is plain Monte Carlo with ``n`` episodes; each threshold ``b_j`` is
the ``p0`` quantile of the level's scores, and the ``p0 n`` episodes below it seed Markov
chains that sample the next level conditionally. The chains use the
preconditioned Crank-Nicolson proposal ``z' = rho z + sqrt(1 - rho^2) xi``, which leaves
the standard normal invariant in any dimension (conditional sampling, Papaioannou et al.,
Prob. Eng. Mech. 41, 2015), accepted when ``g(z') <= b_j``; ``rho`` is adapted between
levels towards an acceptance rate of 0.44. All chains of a level advance together, so each
chain step is one batch of episodes in the vector env (``agents.batch_rollout``).

The estimate of one run is ``p0^(m-1) * P(g <= 0 | level m-1)``. Its interval comes from
``runs`` independent repetitions (Student's t on their mean): honest, with no model of the
chains' correlation. :func:`predicted_cost_ratio` turns the measured per-level variance into
the ratio of brute-force to subset-simulation episodes for the same precision at another
``p``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy import special, stats

from wig_gym.envs.noise import noise_shapes

from .batch_rollout import run_batch

__all__ = ["ContactProblem", "SubsetRun", "brute_force", "predicted_cost_ratio",
           "repeated_subset_simulation", "subset_simulation"]

#: The largest uniform ``Phi(z)`` may give: the noise option takes uniforms in [0, 1).
_U_MAX = 1.0 - 2.0 ** -53


@dataclass
class ContactProblem:
    """Surface contact of ``policy`` in ``env_id`` at rung ``gust_level`` (with
    ``env_kwargs``): the episode as a function of standard normals ``z``."""

    env_id: str
    gust_level: str
    policy: Any
    env_kwargs: Mapping[str, Any] = field(default_factory=dict)
    #: Episodes per batch of the vector env (level 0 is split into batches of this size).
    batch: int = 500

    def __post_init__(self) -> None:
        import gymnasium as gym

        env = gym.make(self.env_id, **dict(self.env_kwargs))
        try:
            shapes = noise_shapes(env, {"gust_level": self.gust_level})
        finally:
            env.close()
        self.shapes = {k: v for k, v in shapes.items() if v is not None}
        self.sizes = {k: int(np.prod(v)) for k, v in self.shapes.items()}
        #: The dimension of ``z``.
        self.dim = sum(self.sizes.values())
        self.episodes = 0  # episodes flown so far

    def noise(self, z: np.ndarray) -> dict[str, np.ndarray]:
        """``options["noise"]`` of the vector env for the rows of ``z`` ``(n, dim)``."""
        out, at, n = {}, 0, len(z)
        for k, shape in self.shapes.items():
            block = z[:, at:at + self.sizes[k]].reshape(n, *shape)
            at += self.sizes[k]
            out[k] = block if k == "turbulence" else np.minimum(special.ndtr(block), _U_MAX)
        return out

    def scores(self, z: np.ndarray) -> np.ndarray:
        """The lowest clearance (m) of each row's episode; ``<= 0`` exactly for the
        episodes that ended in surface contact."""
        out = np.empty(len(z))
        for a in range(0, len(z), self.batch):
            zb = z[a:a + self.batch]
            res = run_batch(self.env_id, self.policy, 0, len(zb),
                            {"gust_level": self.gust_level, "noise": self.noise(zb)},
                            **dict(self.env_kwargs))
            low = res.min_clearance_m
            out[a:a + len(zb)] = np.where(res.surface_contact, np.minimum(low, 0.0),
                                          np.maximum(low, 1e-12))
        self.episodes += len(z)
        return out


@dataclass(frozen=True)
class SubsetRun:
    """One run of subset simulation."""

    p: float  # the estimate
    thresholds: tuple[float, ...]  # b_1, ..., b_{m-1} (m), then 0
    conditional: tuple[float, ...]  # the conditional probability of each level
    acceptance: tuple[float, ...]  # the chains' acceptance rate per level (from level 1)
    episodes: int  # episodes flown
    levels: int  # m


def subset_simulation(problem: ContactProblem, n: int = 1000, p0: float = 0.1,
                      rng: np.random.Generator | None = None, max_levels: int = 10,
                      sigma: float = 0.6,
                      progress: Callable[[str], None] | None = None) -> SubsetRun:
    """One run of subset simulation for ``P(g <= 0)`` with ``n`` episodes per level and
    level probability ``p0`` (``n p0`` and ``1 / p0`` integers). ``sigma`` is the initial
    pCN step (``rho = sqrt(1 - sigma^2)``)."""
    if not 0.0 < p0 < 1.0 or abs(n * p0 - round(n * p0)) > 1e-9 or abs(
            1.0 / p0 - round(1.0 / p0)) > 1e-9:
        raise ValueError(f"p0 must be in (0, 1) with n p0 and 1/p0 integers, got {p0!r}")
    if not isinstance(n, int) or n < 10:
        raise ValueError(f"n must be an integer >= 10, got {n!r}")
    rng = rng or np.random.default_rng()
    start = problem.episodes
    z = rng.standard_normal((n, problem.dim))
    g = problem.scores(z)
    nc, length = round(n * p0), round(1.0 / p0)
    thresholds: list[float] = []
    conditional: list[float] = []
    acceptance: list[float] = []
    p = 1.0
    for level in range(max_levels):
        order = np.argsort(g, kind="stable")
        b = float(g[order[nc - 1]])  # the p0 quantile (its nc-th smallest score)
        hit = float(np.mean(g <= 0.0))
        if b <= 0.0 or level == max_levels - 1:
            conditional.append(hit)
            thresholds.append(0.0)
            p *= hit
            break
        thresholds.append(b)
        conditional.append(p0)
        p *= p0
        if progress:
            progress(f"level {level}: threshold {b:.4g} m, p so far {p:.3g}")
        # Chains from the nc lowest, length 1/p0 (the seed is the first state).
        zc, gc = z[order[:nc]].copy(), g[order[:nc]].copy()
        zs, gs = [zc.copy()], [gc.copy()]
        rho = math.sqrt(max(1.0 - sigma * sigma, 0.0))
        accepted = 0
        for _ in range(length - 1):
            cand = rho * zc + math.sqrt(1.0 - rho * rho) * rng.standard_normal(zc.shape)
            gn = problem.scores(cand)
            ok = gn <= b
            accepted += int(ok.sum())
            zc[ok], gc[ok] = cand[ok], gn[ok]
            zs.append(zc.copy())
            gs.append(gc.copy())
        rate = accepted / (nc * (length - 1))
        acceptance.append(rate)
        # Adapt the step towards 0.44 acceptance (Papaioannou et al. 2015).
        sigma = float(np.clip(sigma * math.exp(rate - 0.44), 0.05, 1.0))
        z, g = np.concatenate(zs), np.concatenate(gs)
    return SubsetRun(p=p, thresholds=tuple(thresholds), conditional=tuple(conditional),
                     acceptance=tuple(acceptance), episodes=problem.episodes - start,
                     levels=len(thresholds))


@dataclass(frozen=True)
class RepeatedEstimate:
    """``runs`` independent subset-simulation runs: their mean and its t interval."""

    p: float
    ci: tuple[float, float]
    runs: tuple[SubsetRun, ...]

    @property
    def episodes(self) -> int:
        return sum(r.episodes for r in self.runs)

    @property
    def cov_per_run(self) -> float:
        """The coefficient of variation of one run's estimate (sample sd / mean)."""
        ps = np.array([r.p for r in self.runs])
        return float(ps.std(ddof=1) / ps.mean()) if ps.mean() > 0 else math.inf


def repeated_subset_simulation(problem: ContactProblem, runs: int = 10, seed: int = 0,
                               confidence: float = 0.95, **kw: Any) -> RepeatedEstimate:
    """``runs`` independent runs (generator ``k``: ``SeedSequence([seed, k])``); the
    estimate is their mean, the interval Student's t on it (clipped at 0)."""
    if not isinstance(runs, int) or runs < 2:
        raise ValueError(f"runs must be an integer >= 2, got {runs!r}")
    out = tuple(subset_simulation(problem, rng=np.random.default_rng(
        np.random.SeedSequence([seed, k])), **kw) for k in range(runs))
    ps = np.array([r.p for r in out])
    m, s = float(ps.mean()), float(ps.std(ddof=1))
    h = float(stats.t.ppf(0.5 + confidence / 2.0, runs - 1)) * s / math.sqrt(runs)
    return RepeatedEstimate(p=m, ci=(max(m - h, 0.0), m + h), runs=out)


def brute_force(problem: ContactProblem, n: int, seed: int) -> tuple[int, int]:
    """``(contacts, n)``: plain Monte Carlo over ``n`` seeded episodes (``seed + i``),
    the env drawing its own numbers."""
    contacts = 0
    for a in range(0, n, problem.batch):
        k = min(problem.batch, n - a)
        res = run_batch(problem.env_id, problem.policy, seed + a, k,
                        {"gust_level": problem.gust_level}, **dict(problem.env_kwargs))
        contacts += int(res.surface_contact.sum())
        problem.episodes += k
    return contacts, n


def predicted_cost_ratio(p_target: float, measured: Sequence[SubsetRun], n: int,
                         p0: float = 0.1) -> float:
    """Brute-force episodes over subset-simulation episodes for the same coefficient of
    variation at ``p_target``, from the runs ``measured`` at another ``p``: the squared
    CoV of one run grows with the number of levels ``m`` (Au & Beck: a sum over levels of
    terms of about equal size), so ``delta^2(m') = delta^2(m) m' / m``; one run costs
    ``n (1 + (m' - 1)(1 - p0))`` episodes, brute force ``(1 - p) / (p delta^2)``."""
    ps = np.array([r.p for r in measured])
    m = float(np.mean([r.levels for r in measured]))
    cov2 = float(ps.var(ddof=1) / ps.mean() ** 2)
    m2 = max(1.0, math.ceil(math.log(p_target) / math.log(p0) - 1e-9))
    cov2_target = cov2 * m2 / m
    per_run = n * (1.0 + (m2 - 1.0) * (1.0 - p0))
    return (1.0 - p_target) / (p_target * cov2_target * per_run)
