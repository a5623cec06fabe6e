"""What the single and the vector env share: task, parameters, state and the kernel.

An :class:`Engine` holds one env (``num_envs=None``, flat storage) or N envs. It builds
the :class:`~wig_gym.envs.state.EnvParams` and :class:`~wig_gym.envs.state.EnvState`,
installs episodes (:meth:`install` from a drawn :class:`~wig_gym.envs.tasks.Episode`,
:meth:`install_batch` for the vector env's autoresets), refills the noise blocks from
each env's own generator, steps through the generated kernel (compiled where it was
built, else the generated Python for one env and the generic NumPy transition for a
batch), and makes the info and the render view from the state. The adapters
(:mod:`wig_gym.envs.single`, :mod:`wig_gym.envs.vector`) add only the Gymnasium API.
"""

from __future__ import annotations

import dataclasses
import inspect
import itertools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from functools import lru_cache
from typing import Any

import numpy as np

from wig_gym.physics import VehicleParams, get_model
from wig_gym.physics import dynamics as _dyn
from wig_gym.physics import marine as _marine
from wig_gym.physics import surface as _surface
from wig_gym.physics.backend import NUMPY
from wig_gym.physics.dynamics import Checks, VehicleConstants
from wig_gym.physics.gusts import GustEvent, GustParameters, gust_parameters, tail_lag
from wig_gym.physics.turbulence import span_m, turbulence_coefficients
from wig_gym.physics.validate import check_number
from wig_gym.physics.wind import WindProfile

from . import constants as C
from . import noise as _noise
from . import transition
from .conditions import CONDITION_KEYS, Conditions, episode_conditions
from .state import CORRUPT, STATE_FIELDS, EnvParams, EnvState, Layout, param_fields
from .tasks import EnvSetup, Episode, Task, check_level

try:
    from wig_gym.physics import _kernel
except ImportError:  # pragma: no cover - no C compiler at install
    _kernel = None
from wig_gym.physics import _kernel_py

_DEG = 180.0 / math.pi
_NB = C.NOISE_BLOCK_STEPS
_BIG = 1.7976931348623157e308  # the largest float: -_BIG < x < _BIG is "finite"


@lru_cache(maxsize=256)
def episode_values(params: VehicleParams, level: str, gust: GustEvent | None,
                   cond: Conditions | None = None) -> dict[str, float]:
    """The per-episode parameters: the turbulence filter (MIL-F-8785C's of ``level``, or
    the marine tables of the conditions' wind), the discrete gust and the mean wind."""
    cond = cond or Conditions(turbulence_model="mil-f-8785c")
    marine = cond.turbulence_model == "marine"
    c = turbulence_coefficients(params, "none" if marine else level, C.DT_S)
    out = dict(zip(c.names(), c.values(), strict=True))
    table = None
    if marine and cond.u10_mps > 0.0:
        table = _marine.marine_coefficient_table(
            cond.u10_mps, params.chord, span_m(params), params.v_ref * params.v_n, C.DT_S)
    out.update(_marine.marine_values(table))
    out["turb_on"] = (0.0 if level == "none" else 1.0) if not marine else (
        0.0 if table is None else 1.0)
    out.update(craft_values(params, gust, cond))
    return out


def craft_values(params: VehicleParams, gust: GustEvent | None, cond: Conditions
                 ) -> dict[str, float]:
    """The per-episode parameters of :func:`episode_values` that depend on the craft's
    units, not on the air: the discrete gust's position and width (``s_n``) and the mean
    wind (``v_n``). A randomised craft (``randomize={"mu": ...}``) gets these of its own
    vehicle; the air's SI values are the nominal vehicle's episode's."""
    g = gust_parameters(gust, params)
    out = {k: getattr(g, k) for k in GustParameters.__dataclass_fields__}
    out.update((cond.wind or WindProfile()).coefficients(params))
    return out


# -- per-episode randomisation of the vehicle ----------------------------------------------

#: The quantities ``randomize`` may vary, in the order their factors are drawn.
RANDOMIZE_KEYS: tuple[str, ...] = ("mu", "iy_over_c", "cm_alpha")
#: The largest relative half-width of a ``randomize`` entry.
RANDOMIZE_MAX_WIDTH = 0.5


def check_randomize(value: object) -> dict[str, float] | None:
    """The constructor's ``randomize``: None (off) or a dict of relative half-widths
    ``w`` in [0, 0.5] keyed by :data:`RANDOMIZE_KEYS` (returned in that order, as
    floats); ``ValueError`` naming ``randomize[...]`` and the range otherwise."""
    if value is None:
        return None
    if not isinstance(value, Mapping):
        raise ValueError(f"randomize must be None or a dict of relative half-widths in "
                         f"[0, {RANDOMIZE_MAX_WIDTH:g}] with keys from {RANDOMIZE_KEYS}, "
                         f"got {value!r}")
    bad = sorted((k for k in value if not (isinstance(k, str) and k in RANDOMIZE_KEYS)),
                 key=repr)
    if bad:
        raise ValueError(f"randomize has unknown keys {bad}; allowed keys are "
                         f"{RANDOMIZE_KEYS}")
    return {k: check_number(f"randomize[{k!r}] (relative half-width)", value[k], 0.0,
                            RANDOMIZE_MAX_WIDTH)
            for k in RANDOMIZE_KEYS if k in value}


def draw_factors(rng: np.random.Generator, widths: Mapping[str, float]) -> dict[str, float]:
    """One episode's factors, ``k -> U[1 - w_k, 1 + w_k]`` for the keys of ``widths``,
    drawn without touching ``rng`` (the env's own stream).

    They come from their own generator: a ``PCG64`` on a ``SeedSequence`` whose entropy is
    four words of a copy of ``rng``'s bit generator *jumped twice* (the sea,
    :meth:`Engine._install_sea`, uses the copy jumped once). The jump puts the words in a
    substream far from the env's draws and the sea's; the SeedSequence hashes them, so
    that two episodes whose streams start only a few draws apart (no turbulence: an
    episode draws just its few uniforms) still get independent factors. One uniform is
    drawn per key of :data:`RANDOMIZE_KEYS` whichever are asked for, so a key's factor
    does not depend on which others are randomised; ``w = 0`` gives exactly 1.0.
    """
    words = rng.bit_generator.jumped(2).random_raw(4)
    gen = np.random.Generator(np.random.PCG64(np.random.SeedSequence(words.tolist())))
    u = gen.random(len(RANDOMIZE_KEYS)).tolist()
    return {k: (1.0 - widths[k]) + 2.0 * widths[k] * x
            for k, x in zip(RANDOMIZE_KEYS, u, strict=True) if k in widths}


def craft_params(params: VehicleParams, factors: Mapping[str, float]) -> VehicleParams:
    """The vehicle of an episode's factors: ``mu`` and the wing loading scaled by
    ``factors["mu"]`` (the mass at fixed geometry: the chord is unchanged), ``iy_over_c``
    by ``factors["iy_over_c"]`` (``C_m,alpha``'s factor is not a vehicle parameter: it
    scales :attr:`VehicleConstants.cma_scale`). ``params`` itself when both are 1."""
    fm = factors.get("mu", 1.0)
    fi = factors.get("iy_over_c", 1.0)
    if fm == 1.0 and fi == 1.0:
        return params
    return replace(params, mu=params.mu * fm, wing_loading=params.wing_loading * fm,
                   iy_over_c=params.iy_over_c * fi)


class CraftSetup(EnvSetup):
    """The :class:`~wig_gym.envs.tasks.EnvSetup` of a randomised craft: its own vehicle
    (units, trim: ``z = h / mu``, the wind in its ``v_n``) on the nominal vehicle's
    aerodynamic tables, which do not depend on ``mu``, ``iy_over_c`` or the
    ``C_m,alpha`` factor (nothing is rebuilt at reset)."""

    def __init__(self, base: EnvSetup, params: VehicleParams) -> None:
        self._tables = base.tables
        super().__init__(params, base.nose_c, base.episode_steps)

    @property
    def tables(self):
        """The nominal vehicle's aerodynamic tables."""
        return self._tables


@dataclass(frozen=True, eq=False)
class Craft:
    """One episode's randomised vehicle: the drawn ``factors``, the perturbed ``params``
    and ``setup``, and ``values``, the per-env parameter rows that depend on the vehicle
    (:meth:`Engine.vehicle_values` of it)."""

    factors: dict[str, float]
    params: VehicleParams
    setup: EnvSetup
    values: dict[str, float]


@dataclass(frozen=True)
class CraftEpisode(Episode):
    """An :class:`~wig_gym.envs.tasks.Episode` drawn for a randomised ``craft``."""

    craft: Craft | None = None


class Engine:
    """The shared core of a WIG env (one, or ``num_envs`` in a batch)."""

    def __init__(self, task: Task, setup: EnvSetup, level: str,
                 num_envs: int | None = None,
                 condition_kwargs: dict[str, Any] | None = None,
                 randomize: Mapping[str, float] | None = None) -> None:
        self.task, self.setup, self.level = task, setup, level
        #: The constructor's condition keywords (each replaces its part of the rung).
        self.condition_kwargs = dict(condition_kwargs or {})
        #: The conditions of episodes whose reset options name none.
        self.conditions = episode_conditions(level, self.condition_kwargs)
        self.wind = self.conditions.wind
        self.num_envs = num_envs
        #: The relative half-widths of the per-episode randomisation (None: off).
        self.randomize = check_randomize(randomize)
        p = setup.params
        self.params_obj = p
        self.lag_m, self.lag_f = tail_lag(p, C.DT_S)
        # The delay line is allocated once, for the longest tail delay the randomisation
        # allows (the lightest craft: the slowest, mu and v_n^2 scale together).
        w = (self.randomize or {}).get("mu", 0.0)
        longest = self.lag_m if w == 0.0 else max(
            self.lag_m, tail_lag(craft_params(p, {"mu": 1.0 - w}), C.DT_S)[0])
        self.hist_len = longest + 2
        #: The current episode's factors: a dict (one env) or ``(keys, N)`` rows (a
        #: batch); None with the randomisation off.
        self.factors: Any = None
        if self.randomize is not None:
            self.factors = ({k: 1.0 for k in self.randomize} if num_envs is None
                            else np.ones((len(self.randomize), num_envs)))
        self.state_layout = Layout(STATE_FIELDS + task.memory_fields)
        self.param_layout = Layout(param_fields(task.param_fields))
        self.compiled = _dyn.STEP_BACKEND == "c"
        lists = not self.compiled and num_envs is None
        self.params = EnvParams(self.param_layout, self._base_values(), num_envs, lists)
        self.state = EnvState(self.state_layout, self.hist_len, task.n_segments, num_envs,
                              lists)
        shape = (len(C.OBS_NAMES),) if num_envs is None else (num_envs, len(C.OBS_NAMES))
        self.obs = np.zeros(shape, dtype=np.float32)
        self.actions = np.zeros((task.action_dim,) if num_envs is None
                                else (num_envs, task.action_dim))
        self.o_list = [0.0] * len(C.OBS_NAMES)
        self._ep_cache: dict[Any, tuple[np.ndarray, np.ndarray]] = {}
        #: Given turbulence rows still to be used, by env (-1: the one env): (rows, next).
        self._injected: dict[int, tuple[np.ndarray, int]] = {}
        self._info_rows: np.ndarray | None = None
        self.build()

    def build(self) -> None:
        """Bind the generated kernels of the task (checking their fields) and the tables."""
        name = self.task.kernel_name
        u = name.upper()
        for what, layout in (("STATE", self.state_layout), ("PARAMS", self.param_layout)):
            if getattr(_kernel_py, f"{u}_{what}") != layout.names:  # pragma: no cover
                raise RuntimeError(f"the generated kernel's {what.lower()} fields differ from "
                                   f"the env's: run `python tools/gen_kernel.py`")
        self.checks = getattr(_kernel_py, f"{u}_CHECKS")
        self.info_keys = getattr(_kernel_py, f"{u}_INFO_KEYS")
        self.initial_c = getattr(_kernel, f"initial_{name}") if self.compiled else None
        self.info_c = getattr(_kernel, f"info_{name}") if self.compiled else None
        self.info_dict_c = getattr(_kernel, f"info_dict_{name}") if self.compiled else None
        self.step1_c = getattr(_kernel, f"step1_{name}") if self.compiled else None
        self.initial_py = getattr(_kernel_py, f"initial_{name}")
        self.info_py = getattr(_kernel_py, f"info_{name}")
        self.kernel_c = getattr(_kernel, f"step_{name}") if self.compiled else None
        self.kernel_py = getattr(_kernel_py, f"step_{name}")
        self.tables = get_model(self.params_obj).tables
        self._bool_info = frozenset(getattr(_kernel_py, f"{u}_INFO_FLAGS"))

    def __getstate__(self) -> dict[str, Any]:
        # Plain data and module-level functions pickle as they are; the tables are the
        # cached ones of the vehicle (rebuilt, not copied, on unpickling).
        d = self.__dict__.copy()
        d["tables"] = None
        return d

    def __setstate__(self, d: dict[str, Any]) -> None:
        self.__dict__.update(d)
        self.__dict__.setdefault("_injected", {})  # pickles of wig-gym <= 0.3.0
        self.tables = get_model(self.params_obj).tables

    # -- parameters ----------------------------------------------------------------------
    @staticmethod
    def vehicle_values(ph: EnvSetup, k: VehicleConstants, lag: tuple[int, float]
                       ) -> dict[str, float]:
        """The per-env parameters of the vehicle ``ph.params``: its constants ``k`` and the
        env's values derived from the vehicle (units, limits, the tail delay ``lag`` =
        :func:`~wig_gym.physics.gusts.tail_lag`). The same for the nominal vehicle
        (:meth:`_base_values`) and an episode's randomised one (:meth:`craft`)."""
        p = ph.params
        vals: dict[str, float] = {n: getattr(k, n) for n in k.names()}
        inv_tn = 1.0 / p.t_n
        lo, hi = C.SPEED_RANGE_OVER_VREF
        lag_m, lag_f = lag
        vals.update(
            dt_tau=ph.dt_tau, v_n=p.v_n, inv_vn=1.0 / p.v_n, s_n=p.s_n, chord=p.chord,
            inv_tn=inv_tn, deg_tn=_DEG / p.t_n, vs_c=p.mu * inv_tn,
            elevator_limit=p.elevator_limit, inv_lim=1.0 / p.elevator_limit, te_c=ph.te_c,
            nose_c=ph.nose_c, v_lo=lo * p.v_ref, v_hi=hi * p.v_ref,
            tail_nd=p.tail_arm_over_c * p.chord / p.s_n, lag_m=float(lag_m),
            lag_f=lag_f, lag_1f=1.0 - lag_f)
        return vals

    def _base_values(self) -> dict[str, float]:
        ph, p, task = self.setup, self.params_obj, self.task
        vals = self.vehicle_values(ph, get_model(p).constants, (self.lag_m, self.lag_f))
        vals.update(
            h_max=task.h_max_c, episode_steps=float(ph.episode_steps),
            seg_steps=float(task.segment_steps), last_seg=float(task.n_segments - 1),
            hist_len=float(self.hist_len))
        vals.update(episode_values(p, self.level, None, self.conditions))
        vals.update(_surface.calm_values())
        vals.update(task.param_values(ph))
        return vals

    # -- per-episode randomisation -------------------------------------------------------
    def craft(self, factors: Mapping[str, float]) -> Craft:
        """The randomised vehicle of an episode's ``factors`` (:func:`draw_factors`):
        :func:`craft_params` of the env's vehicle, its :class:`CraftSetup` and its
        parameter rows (:meth:`vehicle_values`, with ``cma_scale`` times
        ``factors["cm_alpha"]``), all on the nominal vehicle's tables."""
        p = craft_params(self.params_obj, factors)
        ph = self.setup if p is self.params_obj else CraftSetup(self.setup, p)
        k = VehicleConstants.of(p, self.tables)
        fc = factors.get("cm_alpha", 1.0)
        if fc != 1.0:
            k = replace(k, cma_scale=k.cma_scale * fc)
        lag = tail_lag(p, C.DT_S)
        if lag[0] + 2 > self.hist_len:  # pragma: no cover - the range's longest is allocated
            raise RuntimeError(f"the tail delay of {lag[0]} steps does not fit the delay "
                               f"line of {self.hist_len} rows")
        return Craft(dict(factors), p, ph, self.vehicle_values(ph, k, lag))

    def _craft_rows(self, craft: Craft, gust: GustEvent | None, cond: Conditions
                    ) -> tuple[np.ndarray, np.ndarray]:
        """``(field indices, values)`` of an episode's randomised craft: its vehicle rows
        and the episode's parameters in its units (:func:`craft_values`); the turbulence
        filter and the marine tables stay the nominal vehicle's (the air does not depend
        on the craft)."""
        vals = {**craft.values, **craft_values(craft.params, gust, cond)}
        keys = tuple(vals)
        idx = self.__dict__.setdefault("_craft_idx_cache", {}).get(keys)
        if idx is None:
            idx = np.array([self.param_layout.index[n] for n in keys])
            self.__dict__["_craft_idx_cache"][keys] = idx
        return idx, np.array(list(vals.values()))

    def _set_factors(self, factors: Mapping[str, float], col: int | None) -> None:
        if col is None:
            self.factors = dict(factors)
        else:
            self.factors[:, col] = [factors[k] for k in self.randomize]

    def factor_info(self) -> dict[str, Any] | None:
        """``info["randomized"]``: the current episode's factors by key (floats for one env,
        arrays over the batch), or None with the randomisation off."""
        if self.randomize is None:
            return None
        if self.num_envs is None:
            return dict(self.factors)
        return {k: self.factors[j].copy() for j, k in enumerate(self.randomize)}

    # -- episodes ------------------------------------------------------------------------
    def sample(self, rng: np.random.Generator, options: Any) -> Episode:
        """An episode of the task drawn from ``rng`` with the reset ``options``, in the
        env's conditions where the options name none.

        With the randomisation on, the episode's factors are drawn first, from their own
        generator (:func:`draw_factors`: ``rng`` is left as it was), and the episode is
        drawn from ``rng`` exactly as without them, trimmed for the randomised craft
        (a :class:`CraftEpisode`)."""
        raw = None
        if isinstance(options, Mapping) and "noise" in options:
            raw = options["noise"]
            options = {k: v for k, v in options.items() if k != "noise"}
            # The start uniforms are checked first (they shape the episode drawn below).
            start = None if not isinstance(raw, Mapping) or "start" not in raw else \
                _noise.parse_noise({"start": raw["start"]}, self.task.n_uniform,
                                   turbulence=True, sea=None).start
        else:
            start = None
        if self.randomize is None:
            ep = self.task.sample(rng, self.setup, options, self.level,
                                  self.condition_kwargs, start)
        else:
            craft = self.craft(draw_factors(rng, self.randomize))
            ep = self.task.sample(rng, craft.setup, options, self.level,
                                  self.condition_kwargs, start)
            ep = CraftEpisode(**{f.name: getattr(ep, f.name)
                                 for f in dataclasses.fields(ep)}, craft=craft)
        if raw is not None:
            sea = ep.conditions.sea
            noise = _noise.parse_noise(
                raw, self.task.n_uniform, turbulence=ep.gust_level != "none",
                sea=None if sea is None else _noise.sea_components(sea.swell_height_m > 0.0))
            ep = dataclasses.replace(ep, noise=noise)
        return ep

    def _episode_params(self, level: str, gust: GustEvent | None,
                        cond: Conditions | None = None) -> tuple[np.ndarray, np.ndarray]:
        """``(field indices, values)`` of the per-episode parameters (cached)."""
        key = (level, gust, cond)
        hit = self._ep_cache.get(key)
        if hit is None:
            vals = episode_values(self.params_obj, level, gust, cond)
            idx = np.array([self.param_layout.index[k] for k in vals])
            hit = self._ep_cache[key] = (idx, np.array(list(vals.values())))
        return hit

    def _install_sea(self, cond: Conditions, rng: np.random.Generator, col: Any,
                     params: VehicleParams | None = None,
                     uniforms: tuple[np.ndarray, np.ndarray] | None = None) -> None:
        """The episode's sea, drawn from its own generator (``rng`` is left as it was:
        switching the sea on changes no other draw of the episode), in the units of
        ``params`` (default the env's vehicle; a randomised craft's own: the same waves in
        metres and seconds).

        The generator is a ``PCG64`` on a ``SeedSequence`` of four words of a copy of
        ``rng``'s bit generator jumped once (wig-gym 0.3; 0.2 drew from the jumped copy
        itself, so that without turbulence, where an episode advances ``rng`` by only its
        few uniforms, consecutive episodes of one env shared 30 of their 32 wave phases).
        ``uniforms`` (``options["noise"]["sea"]``) replace that generator's draws.
        """
        idx = self._sea_idx
        if cond.sea is None:
            if self._sea_on(col):
                self.params.assign(idx, np.zeros(len(idx)), col)
            return
        words = rng.bit_generator.jumped().random_raw(4)
        sea_rng = np.random.Generator(np.random.PCG64(np.random.SeedSequence(words.tolist())))
        ph = self.setup
        self.params.assign(idx, cond.sea.values(sea_rng, params or self.params_obj, ph.te_c,
                                                ph.nose_c, cond.wave_direction,
                                                uniforms=uniforms), col)

    @property
    def _sea_idx(self) -> np.ndarray:
        """The parameter rows of the sea's fields (cached)."""
        idx = self.__dict__.get("_sea_idx_cache")
        if idx is None:
            idx = np.array([self.param_layout.index[n] for n in _surface.field_names()])
            self.__dict__["_sea_idx_cache"] = idx
        return idx

    def _sea_on(self, col: Any) -> bool:
        on = np.asarray(self.params.p[self.param_layout.index["sea_on"]])
        return bool(on.any() if col is None or on.size == 1 else on[col] > 0.5)

    # -- injected noise (options["noise"]["turbulence"]) ------------------------------
    def _set_injected(self, col: int | None, rows: np.ndarray | None) -> None:
        """Env ``col``'s given turbulence rows for its new episode (None: none given)."""
        key = -1 if col is None else col
        if rows is None:
            self._injected.pop(key, None)
        else:
            self._injected[key] = (rows, 0)

    def _inject(self, col: int | None, noise: Any) -> None:
        """Overwrite env ``col``'s just-drawn noise block with its next given rows, if
        any are left (the generator has drawn the block as usual: the stream is kept)."""
        key = -1 if col is None else col
        hit = self._injected.get(key)
        if hit is None:
            return
        rows, at = hit
        _noise.inject_rows(noise, rows[at:at + _NB])
        if at + _NB >= len(rows):
            del self._injected[key]
        else:
            self._injected[key] = (rows, at + _NB)

    def install(self, ep: Episode, rng: np.random.Generator, col: int | None = None) -> None:
        """Start the episode ``ep`` (drawn by :meth:`Task.sample` from ``rng``) in the one
        env (``col=None``) or in env ``col`` of the batch; draws its first noise block."""
        st, P = self.state, self.params
        idx, vals = self._episode_params(ep.gust_level, ep.gust, ep.conditions)
        noise = st.noise if col is None else st.noise[col]
        turb = ep.gust_level != "none"
        P.assign(idx, vals, col)
        craft = getattr(ep, "craft", None)
        if craft is not None:  # the randomised vehicle's rows over the nominal ones
            P.assign(*self._craft_rows(craft, ep.gust, ep.conditions), col)
            self._set_factors(craft.factors, col)
        injected = None if ep.noise is None else ep.noise
        self._install_sea(ep.conditions, rng, col, None if craft is None else craft.params,
                          None if injected is None else injected.sea)
        self._set_injected(col, None if injected is None else injected.turbulence)
        if isinstance(P.p, list):  # the pure-Python single env: lists
            noise[:] = rng.standard_normal(_NB * 4).tolist() if turb else [0.0] * len(noise)
            if turb:
                self._inject(col, noise)
            st.targets[:] = list(ep.targets_c)
            self.initial_py(P.p, st.s, st.noise, st.hist, st.targets, self.o_list, *ep.state,
                            *ep.control)
            self.obs[:] = self.o_list
            return
        if col is None:
            st.targets[:] = ep.targets_c
        else:
            st.targets[col] = ep.targets_c
        if turb:
            rng.standard_normal(out=noise)
            self._inject(col, noise)
        else:
            noise[:] = 0.0
        self._initial(np.array([*ep.state, *ep.control]),
                      None if col is None else np.array([col]))

    def _initial(self, inputs: np.ndarray, ids: np.ndarray | None) -> None:
        """The episode's start in the envs ``ids`` (all, or the one env): ``inputs`` rows
        ``(v, gamma, theta, q, z, x, throttle, elevator)``, one per env."""
        st, P = self.state, self.params
        if self.compiled:
            code, env = self.initial_c(P.buffer, st.buffer, st.noise, st.hist, st.targets,
                                       np.ascontiguousarray(inputs), self.obs, ids)
            if code:  # pragma: no cover - the inputs are checked episodes
                self._fail(code, env)
            return
        cols = ids
        x = inputs.reshape(-1, 8).T
        o = transition.initial(NUMPY, P.view(cols), st.view(cols), st.buffers(cols),
                               self.task, tuple(x[:6]), x[6], x[7])
        a = np.array(o, dtype=np.float32)
        np.clip(a, -C.OBS_LIMIT, C.OBS_LIMIT, out=a)
        self.obs[slice(None) if ids is None else ids] = a.T

    def install_batch(self, ids: np.ndarray, rngs: Sequence[np.random.Generator]) -> None:
        """Start new episodes without options in envs ``ids`` (the vector env's resets):
        only the random draws loop over envs, each on its own generator in the single
        env's order; the rest is the generic arithmetic on arrays."""
        if self.randomize is not None:
            # Each env's craft differs (its units, its trim): the single env's path, env
            # by env, on each env's own generator.
            for i in ids.tolist():
                self.install(self.sample(rngs[i], None), rngs[i], i)
            return
        task, ph, st = self.task, self.setup, self.state
        turb = self.level != "none"
        nu = task.n_uniform
        if self._injected:
            for i in ids.tolist():
                self._injected.pop(i, None)
        rows = []
        for i in ids.tolist():
            rng = rngs[i]
            rows.append(rng.random(nu))
            self._install_sea(self.conditions, rng, i)
            if turb:
                rng.standard_normal(out=st.noise[i])
        if not turb:
            st.noise[ids] = 0.0
        u = np.array(rows)
        h0, targets, gamma = task.from_uniform(NUMPY, list(u.T))
        # Starts from the task's ranges were validated at construction (check_starts).
        v, th, thr, de = ph.trim_batch(h0, gamma, check=False, wind=self.wind)
        zero = np.zeros(len(ids))
        st.targets[ids] = np.stack(targets, axis=1)
        idx, vals = self._episode_params(self.level, None, self.conditions)
        self.params.assign(idx, vals, ids)
        inputs = np.stack((v, gamma * np.ones_like(v), th, zero, h0 / ph.mu, zero, thr, de),
                          axis=1)
        self._initial(inputs, np.ascontiguousarray(ids, dtype=np.int64))

    def refill(self, rngs: Sequence[np.random.Generator] | np.random.Generator,
               ids: np.ndarray | None = None) -> None:
        """New noise blocks for the envs whose block is used up (only those with
        turbulence draw; the others restart their block of zeros)."""
        st = self.state
        k = self.state_layout.index["noise_row"]
        if self.num_envs is None:
            if st.s[k] == _NB:
                if self.params.view().turb_on > 0.5:
                    assert isinstance(rngs, np.random.Generator)
                    if isinstance(st.noise, list):
                        st.noise[:] = rngs.standard_normal(_NB * 4).tolist()
                    else:
                        rngs.standard_normal(out=st.noise)
                    self._inject(None, st.noise)
                st.s[k] = 0.0
            return
        row = st.s[k]
        full = row == _NB
        if ids is not None:
            sel = np.zeros_like(full)
            sel[ids] = True
            full &= sel
        if full.any():
            on = self.params.p[self.param_layout.index["turb_on"]] > 0.5
            for i in np.flatnonzero(full & on).tolist():  # (on broadcasts when shared)
                rngs[i].standard_normal(out=st.noise[i])  # type: ignore[index]
                if self._injected:
                    self._inject(i, st.noise[i])
            row[full] = 0.0

    # -- stepping ------------------------------------------------------------------------
    def step(self, ids: np.ndarray | None = None) -> None:
        """One transition of every env of the batch (or of envs ``ids``) under
        :attr:`actions`; the observations land in :attr:`obs`, everything else in the
        state. (The one env steps by :meth:`step_one`.)"""
        st, P = self.state, self.params
        if self.compiled:
            code, env = self.kernel_c(P.buffer, st.buffer, st.noise, st.hist, st.targets,
                                      self.tables.flat, self.actions, self.obs, ids)
            if code:
                self._fail(code, env)
            return
        sel = slice(None) if ids is None else ids
        n = self.num_envs if ids is None else len(ids)
        checks = Checks(n)
        a = self.actions[sel]
        with np.errstate(all="ignore"):
            o = transition.step(NUMPY, P.view(ids), st.view(ids), st.buffers(ids), self.task,
                                self.tables, a[:, 0],
                                a[:, 1] if self.task.action_dim == 2 else 0.0, checks)
        bad = checks.first()
        if bad is not None:  # pragma: no cover - states are validated at reset
            raise ValueError(f"env {bad[0] if ids is None else int(ids[bad[0]])}: {bad[1]}")
        out = np.array(o, dtype=np.float32)
        np.clip(out, -C.OBS_LIMIT, C.OBS_LIMIT, out=out)
        self.obs[sel] = out.T

    def step_one(self, action: Any, rng: np.random.Generator,
                 parse: Any) -> tuple[float, bool, bool, dict[str, Any]]:
        """The one env's step under ``action``: ``(reward, terminated, truncated, info)``.

        Compiled: one kernel call for the step and the info, which takes a float32/float64
        array as it is; anything else goes through ``parse(action) -> float64 array`` (the
        adapter's check). A used-up noise block is refilled from ``rng`` first.
        """
        st = self.state
        if self.step1_c is not None:
            call = self.step1_c
            args = (self.params.buffer, st.buffer, st.noise, st.hist, st.targets,
                    self.tables.flat)
            code, r, term, trunc, info = call(*args, action, self.obs)
            if code == _kernel_py.NEED_NOISE:
                self.refill(rng)
                code, r, term, trunc, info = call(*args, action, self.obs)
            if code == _kernel_py.NEED_ACTION:
                self.actions[:] = parse(action)
                code, r, term, trunc, info = call(*args, self.actions, self.obs)
            if code:
                self._fail(code, int(r))
            if self.factors is not None:
                info["randomized"] = dict(self.factors)
            return r, term, trunc, info
        # The generated Python: a float array of the right shape and finite values goes in
        # as floats (comparisons are False for NaN); anything else through ``parse``.
        k = self.state_layout.index
        vals = None
        if (type(action) is np.ndarray and action.shape == (self.task.action_dim,)
                and action.dtype.kind == "f"):
            vals = action.tolist()
            if not all(-_BIG < x < _BIG for x in vals):
                vals = None
        if vals is None:
            vals = parse(action).tolist()
        if st.s[k["noise_row"]] == _NB:
            self.refill(rng)
        code = _kernel_py.run(self.kernel_py, self.params.p, st.s, st.noise, st.hist,
                              st.targets, self.tables.rows, self.o_list, vals[0],
                              vals[1] if len(vals) > 1 else 0.0)
        if code:
            self._fail(code, 0)
        self.obs[:] = self.o_list
        s = st.s
        return (float(s[k["reward"]]), bool(s[k["terminated"]]), bool(s[k["truncated"]]),
                self.info())

    def _fail(self, code: int, env: int) -> None:
        if code == _kernel_py.OOB:
            msg = CORRUPT
        elif code < 0 or code > len(self.checks):
            msg = self.checks[-1]
        else:
            msg = self.checks[code - 1]
        raise ValueError(f"env {env}: {msg}")

    # -- reading the state ---------------------------------------------------------------
    def info(self) -> dict[str, Any]:
        """The info entries (floats for one env, arrays for a batch), with
        ``"randomized"`` (:meth:`factor_info`) when the randomisation is on."""
        out = self._info()
        if self.randomize is not None:
            out["randomized"] = self.factor_info()
        return out

    def _info(self) -> dict[str, Any]:
        st = self.state
        if self.num_envs is None:
            # transition.info, compiled (a dict made in C), or generated as straight-line
            # Python (tools/gen_kernel.py).
            if self.compiled:
                return self.info_dict_c(self.params.buffer, st.buffer)
            return dict(zip(self.info_keys, self.info_py(self.params.p, st.s), strict=True))
        if self.compiled:
            # transition.info, compiled: one row per entry (bools as 0/1).
            # (A buffer kept between calls: a fresh one of this size would be new pages from
            # the OS each time, whose first touch costs more than the kernel.)
            n = self.num_envs
            rows = self._info_rows
            if rows is None or rows.shape[1] != st.buffer.shape[1]:
                rows = self._info_rows = np.empty((len(self.info_keys), st.buffer.shape[1]))
            self.info_c(self.params.buffer, st.buffer, rows, n)
            return {k: (r[:n] > 0.5 if k in self._bool_info else r[:n].copy())
                    for k, r in zip(self.info_keys, rows, strict=True)}
        out = transition.info(NUMPY, self.params.view(), st.view(), self.task)
        # Copies of the state's rows (views), which the next step overwrites.
        return {k: (v.copy() if isinstance(v, np.ndarray) and v.base is not None else v)
                for k, v in out.items()}

    def render_view(self, col: int | None, history: Sequence[tuple[float, float]]
                    ) -> dict[str, Any]:
        """The physical quantities a renderer draws (m, deg, s), as the view contract of
        :mod:`wig_gym.envs.rendering` asks."""
        d = self.state.as_dict(col)
        ph = self.setup
        chord = ph.chord
        # The env's own units (a randomised craft's differ from the nominal vehicle's).
        u = self._param_values(col, ("mu", "v_n"))
        from .state import FieldView

        s = FieldView([d[n] for n in self.state_layout.names], self.state_layout)
        return {
            "t_s": d["t"] / transition.STEPS_PER_S,
            "height_m": d["z"] * u["mu"] * chord,
            "target_height_m": d["h_ref"] * chord,
            "pitch_deg": d["theta"] * _DEG,
            "alpha_deg": (d["theta"] - d["gamma"]) * _DEG,
            "flight_path_deg": d["gamma"] * _DEG,
            "speed_mps": d["v"] * u["v_n"],
            "chord_m": chord,
            "trailing_edge_behind_cg_m": ph.te_c * chord,
            "nose_ahead_of_cg_m": ph.nose_c * chord,
            "transition_band_m": (C.TRANSITION_BAND_C[0] * chord,
                                  C.TRANSITION_BAND_C[1] * chord),
            "gust_w_mps": d["gust_w_mps"],
            "gust_u_mps": d["gust_u_mps"],
            "history_t_s": [p[0] for p in history],
            "history_h_m": [p[1] for p in history],
            "throttle": d["throttle"],
            "elevator_deg": d["elevator"] * _DEG,
            "title": self.task.env_id,
            "terminated_reason": transition.terminated_reason(s),
            "wind_mps": d["wind"] * u["v_n"],
            "sea_surface_m": self._sea_surface(col, d),
        }

    def _param_values(self, col: int | None, names: Sequence[str]) -> dict[str, float]:
        """The parameters ``names`` of the one env (``col=None``) or of env ``col``."""
        view = self.params.view()
        out = {}
        for n in names:
            a = np.asarray(getattr(view, n)).ravel()
            out[n] = float(a[0 if col is None or a.size == 1 else col])
        return out

    def _sea_surface(self, col: int | None, d: dict[str, float]
                     ) -> list[tuple[float, float]] | None:
        """The sea under and around the craft (``(x_offset_m, elevation_m)``, 8 chords
        behind to 8 ahead of the c.g.) for the renderer, or None over a flat sea: the same
        components as the step's (``wig_gym.physics.surface``), evaluated in NumPy."""
        p = self._param_values(col, (*_surface.field_names(), "s_n", "dt_tau"))
        if p["sea_on"] < 0.5:
            return None
        ph = self.setup
        dx = np.linspace(-8.0, 8.0, 161) * ph.chord  # metres from the c.g.
        x = d["x"] + dx / p["s_n"]
        t = d["t"] * p["dt_tau"]
        eta = np.zeros_like(dx)
        for i in range(_surface.N_SEA):
            a = p[f"sea_a{i}"]
            if a != 0.0:
                eta += a * np.cos(p[f"sea_k{i}"] * x - p[f"sea_w{i}"] * t + p[f"sea_p{i}"])
        return list(zip(dx.tolist(), (eta * ph.chord).tolist(), strict=True))


def env_signature(task_class: type[Task], vector: bool = False) -> inspect.Signature:
    """The constructor signature of an env of ``task_class``: the common arguments, then
    the task's settings with their defaults (from the task's own ``__init__``, their one
    writing), for ``help()``, IDEs and ``inspect``."""
    kw = inspect.Parameter.KEYWORD_ONLY
    common = [
        inspect.Parameter("params", kw, default=VehicleParams(), annotation="VehicleParams"),
        inspect.Parameter("gust_level", kw, default=None, annotation="str | None"),
        inspect.Parameter("episode_steps", kw, default=C.EPISODE_STEPS, annotation="int"),
        inspect.Parameter("nose_ahead_of_cg_over_c", kw, default=C.NOSE_AHEAD_OF_CG_OVER_C,
                          annotation="float"),
        inspect.Parameter("render_mode", kw, default=None, annotation="str | None"),
        inspect.Parameter("wind_speed_mps", kw, default=0.0, annotation="float"),
        inspect.Parameter("wind_direction_deg", kw, default=0.0, annotation="float"),
        inspect.Parameter("wind_model", kw, default="log", annotation="str"),
        inspect.Parameter("significant_wave_height_m", kw, default=0.0, annotation="float"),
        inspect.Parameter("peak_period_s", kw, default=None, annotation="float | None"),
        inspect.Parameter("swell_height_m", kw, default=0.0, annotation="float"),
        inspect.Parameter("swell_period_s", kw, default=None, annotation="float | None"),
        inspect.Parameter("turbulence_model", kw, default="marine", annotation="str"),
        inspect.Parameter("randomize", kw, default=None,
                          annotation="Mapping[str, float] | None"),
    ]
    if vector:
        common = [inspect.Parameter("num_envs", inspect.Parameter.POSITIONAL_OR_KEYWORD,
                                    default=1, annotation="int"), *common,
                  inspect.Parameter("autoreset_mode", kw, default="next_step",
                                    annotation="str | AutoresetMode")]
    task = [q.replace(kind=kw) for name, q in
            inspect.signature(task_class.__init__).parameters.items() if name != "self"]
    return inspect.Signature([*common, *task], return_annotation=None)


def check_randomize_range(task: Task, setup: EnvSetup, widths: Mapping[str, float],
                          wind: WindProfile | None) -> None:
    """``ValueError`` naming ``randomize`` unless every corner of the randomisation's box
    is a valid vehicle (:class:`~wig_gym.physics.VehicleParams`' bounds, with the
    ``C_m,alpha`` factor as its ``cm_alpha_scale``: the fastest mode, the tail delay) and
    the task's random starts trim for the lightest and the heaviest craft."""
    p = setup.params
    keys = [k for k in RANDOMIZE_KEYS if widths.get(k, 0.0) > 0.0]
    for corner in itertools.product((-1.0, 1.0), repeat=len(keys)):
        f = {k: 1.0 + s * widths[k] for k, s in zip(keys, corner, strict=True)}
        try:
            replace(craft_params(p, f),
                    cm_alpha_scale=p.cm_alpha_scale * f.get("cm_alpha", 1.0))
        except ValueError as exc:
            raise ValueError(f"randomize: the craft at the corner {f} of the range is not "
                             f"a valid vehicle: {exc}") from None
    if "mu" in keys:
        for fm in (1.0 - widths["mu"], 1.0 + widths["mu"]):
            try:
                task.check_starts(CraftSetup(setup, craft_params(p, {"mu": fm})), wind)
            except ValueError as exc:
                raise ValueError(f"randomize: no start of the task trims for the craft "
                                 f"with mu x {fm:g}: {exc}") from None


def make_engine(task_class: type[Task], task_kwargs: dict[str, Any], params: VehicleParams,
                gust_level: str | None, episode_steps: int, nose_ahead_of_cg_over_c: float,
                num_envs: int | None, randomize: Mapping[str, float] | None = None
                ) -> Engine:
    """Validate the constructor arguments (``ValueError`` naming the argument) and build
    the :class:`Engine`."""
    widths = check_randomize(randomize)
    task_kwargs = dict(task_kwargs)
    cond_kwargs = {k: task_kwargs.pop(k) for k in CONDITION_KEYS if k in task_kwargs}
    task = task_class(**task_kwargs)
    setup = EnvSetup(params, nose_ahead_of_cg_over_c, episode_steps)
    task.configure(setup)
    level = check_level("gust_level", task.default_gust_level if gust_level is None
                        else gust_level)
    cond = episode_conditions(level, cond_kwargs)
    task.check_starts(setup, cond.wind)
    if widths:
        check_randomize_range(task, setup, widths, cond.wind)
    return Engine(task, setup, level, num_envs, cond_kwargs, widths)
