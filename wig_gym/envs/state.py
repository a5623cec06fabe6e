"""Explicit env state and parameters: every per-env field declared once, with its unit.

:class:`EnvState` and :class:`EnvParams` hold one env (flat arrays, or Python lists for
the pure-Python step) or N envs (``(fields, N)`` NumPy arrays, one row per field: the
layout the compiled kernel reads). Their fields are declared here (:data:`STATE_FIELDS`,
:func:`param_fields`) plus each task's named memory and settings; the generic transition
(:mod:`wig_gym.envs.transition`) reads and writes them by name through
:class:`FieldView`. Both are plain data, so pickling and ``copy.deepcopy`` need nothing
special.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from wig_gym.physics import marine as _marine
from wig_gym.physics import surface as _surface
from wig_gym.physics.dynamics import VehicleConstants
from wig_gym.physics.gusts import GustParameters
from wig_gym.physics.turbulence import N_NOISE, TurbulenceCoefficients

from . import constants as C


@dataclass(frozen=True)
class Field:
    """One per-env number: its name, unit and meaning."""

    name: str
    unit: str
    doc: str


def _f(name: str, unit: str, doc: str) -> Field:
    return Field(name, unit, doc)


#: The per-env state every task has (the task's memory fields follow these).
STATE_FIELDS: tuple[Field, ...] = (
    # vehicle state, in the model's units (wig_gym.physics.dynamics)
    _f("v", "v_n", "speed V / v_n"),
    _f("gamma", "rad", "flight-path angle, + climbing"),
    _f("theta", "rad", "pitch angle"),
    _f("q", "rad/tau", "pitch rate d theta / d tau"),
    _f("z", "s_n", "c.g. height z / s_n (h/c = mu z)"),
    _f("x", "s_n", "downrange distance"),
    # applied controls
    _f("throttle", "1", "throttle applied over the last step, [0, 1]"),
    _f("elevator", "rad", "elevator applied over the last step"),
    _f("elevator_trim", "rad", "elevator at reset (the pitch damper's trim)"),
    _f("action0", "1", "last throttle action, [-1, 1] (for the action-change penalty)"),
    _f("action1", "1", "last elevator action, [-1, 1]"),
    # time and command
    _f("t", "steps", "steps since reset"),
    _f("h_ref", "chord", "commanded height now"),
    # disturbances
    _f("turb_s0", "-", "Dryden w filter state 0"),
    _f("turb_s1", "-", "Dryden w filter state 1"),
    _f("turb_s2", "m/s", "span filter state: the span-averaged w"),
    _f("turb_s3", "-", "Dryden u filter state"),
    _f("noise_row", "rows", "rows of the noise block used so far"),
    _f("hist_pos", "row", "position of the newest w in the tail delay line"),
    _f("alpha_gust_wing", "rad", "gust angle at the wing, w / V_air, held over the next step"),
    _f("alpha_gust_tail", "rad", "gust angle at the tail, held over the next step"),
    _f("u_gust", "v_n", "headwind gust / v_n, held over the next step"),
    _f("gust_w_mps", "m/s", "vertical gust at the wing now, + up"),
    _f("gust_u_mps", "m/s", "headwind gust now"),
    _f("wind", "v_n", "mean headwind at the c.g. (wig_gym.physics.wind), + = headwind"),
    _f("airspeed", "v_n", "airspeed in the mean wind (without the gusts)"),
    _f("air_angle", "rad", "angle from the air-relative velocity up to the flight path"),
    # the sea surface under the craft (wig_gym.physics.surface), above mean sea level
    _f("sea_cg", "chord", "surface elevation under the c.g."),
    _f("sea_avg", "chord", "surface elevation averaged over the chord"),
    _f("sea_mid", "chord", "sea_avg half a step ahead on the present path (RK4 stages)"),
    _f("sea_end", "chord", "sea_avg a step ahead on the present path (RK4 stages)"),
    _f("sea_stern", "chord", "surface elevation under the trailing edge / hull step"),
    _f("sea_bow", "chord", "surface elevation under the bow"),
    # the last evaluation
    _f("reward", "1", "reward of the last step"),
    _f("terminated", "bool", "the last step ended the episode (contact, stall, envelope)"),
    _f("truncated", "bool", "the last step reached the time limit"),
    _f("contact", "bool", "lowest point at or below the surface"),
    _f("stalled", "bool", "alpha above alpha_stall"),
    _f("outside", "bool", "outside the flight envelope"),
    _f("success", "bool", "the episode succeeded (true on its last step only)"),
    _f("end_cause", "code", "why the last step ended the episode (constants.END_CAUSES)"),
    _f("cost", "1", "safety cost of the last step (transition.evaluate)"),
    _f("clearance", "chord", "height of the lowest point of the craft"),
    _f("vertical_speed", "chord/s", "dh/dt / c"),
)

#: Per-env parameters of the env (beside the vehicle's and the disturbances').
ENV_PARAM_FIELDS: tuple[Field, ...] = (
    _f("dt_tau", "tau", "env step in the model's time unit"),
    _f("v_n", "m/s", "unit of speed"),
    _f("inv_vn", "s/m", "1 / v_n"),
    _f("s_n", "m", "unit of length"),
    _f("chord", "m", "mean chord"),
    _f("inv_tn", "1/s", "1 / t_n"),
    _f("deg_tn", "deg/s per rad/tau", "pitch rate per tau -> deg/s: (180/pi) / t_n"),
    _f("vs_c", "chord/s per s_n/tau", "dz/dtau -> chords per second: mu / t_n"),
    _f("elevator_limit", "rad", "elevator deflection limit"),
    _f("inv_lim", "1/rad", "1 / elevator_limit"),
    _f("te_c", "chord", "c.g. to trailing edge / hull step"),
    _f("nose_c", "chord", "lowest nose point ahead of the c.g."),
    _f("h_max", "chord", "upper edge of the height envelope"),
    _f("v_lo", "v_n", "lower speed limit"),
    _f("v_hi", "v_n", "upper speed limit"),
    _f("episode_steps", "steps", "time limit"),
    _f("seg_steps", "steps", "steps per command segment"),
    _f("last_seg", "1", "index of the last command segment"),
    _f("tail_nd", "s_n", "tail arm l_t / s_n (discrete gusts)"),
    _f("lag_m", "steps", "whole steps of the tail delay"),
    _f("lag_f", "1", "fraction of a step of the tail delay"),
    _f("lag_1f", "1", "1 - lag_f"),
    _f("hist_len", "rows", "length of the tail delay line (lag_m + 2)"),
    _f("turb_on", "bool", "turbulence on this episode (the noise blocks are drawn)"),
)


def param_fields(task_fields: Sequence[Field]) -> tuple[Field, ...]:
    """Every per-env parameter: vehicle, env, turbulence model, discrete gust, task."""
    veh = tuple(_f(n, "-", "vehicle (wig_gym.physics.dynamics.VehicleConstants)")
                for n in VehicleConstants.names())
    turb = tuple(_f(n, "-", "Dryden filter (wig_gym.physics.turbulence)")
                 for n in TurbulenceCoefficients.names())
    gust = tuple(_f(n, "-", "discrete gust (wig_gym.physics.gusts.GustParameters)")
                 for n in GustParameters.__dataclass_fields__)
    sea = tuple(_f(n, "-", "sea surface component (wig_gym.physics.surface)")
                for n in _surface.field_names())
    marine = tuple(_f(n, "-", "marine turbulence filter per grid height "
                      "(wig_gym.physics.marine)") for n in _marine.marine_field_names())
    return veh + ENV_PARAM_FIELDS + turb + marine + gust + sea + tuple(task_fields)


class Layout:
    """Field names in storage order, with their index."""

    def __init__(self, fields: Sequence[Field]) -> None:
        self.fields = tuple(fields)
        self.names = tuple(f.name for f in self.fields)
        self.index = {n: k for k, n in enumerate(self.names)}
        if len(self.index) != len(self.names):
            dup = sorted({n for n in self.names if self.names.count(n) > 1})
            raise ValueError(f"duplicate field names {dup}")

    def __len__(self) -> int:
        return len(self.names)

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Layout) and self.names == other.names

    __hash__ = None  # type: ignore[assignment]


class FieldView:
    """Named access to a struct of arrays: ``view.v`` is ``data[index['v']]`` (a float
    for one env, a row for N envs, or the columns ``cols`` of it); assigning writes."""

    __slots__ = ("_cols", "_data", "_index")

    def __init__(self, data: Any, layout: Layout, cols: Any = None) -> None:
        object.__setattr__(self, "_data", data)
        object.__setattr__(self, "_index", layout.index)
        object.__setattr__(self, "_cols", cols)

    def __getattr__(self, name: str) -> Any:
        try:
            k = self._index[name]
        except KeyError:
            raise AttributeError(name) from None
        if self._cols is None:
            return self._data[k]
        return self._data[k, self._cols]

    def __setattr__(self, name: str, value: Any) -> None:
        k = self._index[name]
        if self._cols is None:
            self._data[k] = value
        else:
            self._data[k, self._cols] = value


#: The message for a buffer index outside its buffer (the kernels' OOB code).
CORRUPT = "a buffer index of the state is outside its buffer (corrupt state)"


class BufferView:
    """A per-env buffer read and written at per-env rows: ``get(i)`` / ``set(i, x)``."""

    __slots__ = ("cols", "data")

    def __init__(self, data: Any, cols: Any = None) -> None:
        self.data, self.cols = data, cols

    def _where(self, i: Any) -> Any:
        # Buffers are env-major: (N, rows), or (rows,) for one env. An index that is not
        # a whole number of rows inside the buffer is a corrupt state (the kernel's OOB).
        rows = len(self.data) if not isinstance(self.data, np.ndarray) else self.data.shape[-1]
        if isinstance(i, np.ndarray):
            cols = np.arange(self.data.shape[0]) if self.cols is None else self.cols
            bad = ~((i >= 0.0) & (i < rows) & (i == np.trunc(i)))
            if bad.any():
                env = int(np.broadcast_to(cols, bad.shape)[np.flatnonzero(bad)[0]])
                raise ValueError(f"env {env}: {CORRUPT}")
            return cols, i.astype(np.intp)
        if not (0.0 <= i < rows and i == int(i)):
            raise ValueError(f"env {0 if self.cols is None else self.cols}: {CORRUPT}")
        if not isinstance(self.data, np.ndarray) or self.data.ndim == 1:
            return int(i)
        return (slice(None) if self.cols is None else self.cols), int(i)

    def get(self, i: Any) -> Any:
        """The value at row ``i`` (a float, or an array of per-env rows ``i`` for the
        envs ``cols``); ValueError (:data:`CORRUPT`) if a row is not a whole index
        inside the buffer."""
        return self.data[self._where(i)]

    def set(self, i: Any, value: Any) -> None:
        """Write ``value`` at row ``i`` (per env, as :meth:`get` reads); ValueError
        (:data:`CORRUPT`) for a row outside the buffer."""
        self.data[self._where(i)] = value

    def fill(self, value: Any) -> None:
        """Every row of each env's buffer set to its ``value``."""
        if not isinstance(self.data, np.ndarray):
            self.data[:] = [value] * len(self.data)
        elif self.data.ndim == 1:
            self.data[:] = value
        elif self.cols is None:
            self.data[:] = np.asarray(value)[:, None]
        else:
            self.data[self.cols] = np.asarray(value)[:, None]


def padded(n: int) -> int:
    """The row length that stores ``n`` envs: rows of a power-of-two number of float64 map
    to the same cache sets, which costs the kernel several times its arithmetic, so
    batches of 16 or more get 8 spare slots per row."""
    return n + 8 if n >= 16 else n


class EnvState:
    """The per-env state: scalar fields (:data:`STATE_FIELDS` + the task's memory) and
    three buffers: the noise block (``NOISE_BLOCK_STEPS x 4`` standard normals), the
    tail delay line of ``w`` (m/s) and the command schedule (chords, one per segment).

    ``num_envs=None`` holds one env in flat storage (``python_lists=True``: Python lists,
    for the pure-Python step; else 1-D float64 arrays); an int holds N envs, one row per
    field (``(fields, N)`` float64) and each buffer env-major (``(N, rows)``).
    """

    def __init__(self, layout: Layout, hist_len: int, n_segments: int,
                 num_envs: int | None = None, python_lists: bool = False) -> None:
        self.layout = layout
        self.num_envs = num_envs
        nb = C.NOISE_BLOCK_STEPS * N_NOISE
        sizes = (len(layout), nb, hist_len, n_segments)
        if num_envs is None:
            arrays = [[0.0] * k if python_lists else np.zeros(k) for k in sizes]
        else:  # fields (F, N) in padded rows; buffers env-major (N, rows)
            arrays = [np.zeros((sizes[0], padded(num_envs)))] + [np.zeros((num_envs, k))
                                                                  for k in sizes[1:]]
        #: The scalar fields' storage as the kernel reads it (rows padded for a batch).
        self.buffer, self.noise, self.hist, self.targets = arrays

    @property
    def s(self) -> Any:
        """The scalar fields: ``(fields, N)`` (a view of :attr:`buffer`), or flat."""
        if self.num_envs is None:
            return self.buffer
        return self.buffer[:, :self.num_envs]

    def view(self, cols: Any = None) -> FieldView:
        """Named access to the scalar fields (all envs, or the envs ``cols``); writes
        go to the state."""
        return FieldView(self.s, self.layout, cols)

    def buffers(self, cols: Any = None) -> tuple[BufferView, BufferView, BufferView]:
        """``(noise, hist, targets)`` views."""
        return (BufferView(self.noise, cols), BufferView(self.hist, cols),
                BufferView(self.targets, cols))

    def as_dict(self, col: int | None = None) -> dict[str, float]:
        """The scalar fields by name (one env, or env ``col`` of a batch)."""
        if self.num_envs is None:
            vals = list(self.s)
        else:
            vals = self.s[:, col].tolist()
        return dict(zip(self.layout.names, (float(v) for v in vals), strict=True))


class EnvParams:
    """The per-env parameters (:func:`param_fields`): one env (flat), or N envs as
    ``(fields, N)`` (stored env-major, ``(N, fields)``), so that the kernel can take
    different parameters per env. While every env has the same values they are stored
    once, ``(1, fields)`` (:attr:`shared`; the kernel reads them for every env), and
    expanded on the first per-env write."""

    def __init__(self, layout: Layout, values: dict[str, float], num_envs: int | None = None,
                 python_lists: bool = False) -> None:
        missing = set(layout.names) - set(values)
        if missing:
            raise ValueError(f"EnvParams: missing values for {sorted(missing)}")
        self.layout = layout
        self.num_envs = num_envs
        flat = [float(values[n]) for n in layout.names]
        if num_envs is None:
            self.buffer: Any = flat if python_lists else np.array(flat)
        else:
            self.buffer = np.array(flat)[None, :]

    @property
    def p(self) -> Any:
        """The values: flat, ``(fields, 1)`` shared, or ``(fields, N)`` (views of the
        env-major :attr:`buffer` the kernel reads: one contiguous row of fields per env,
        so that an env's step reads its parameters from consecutive cache lines)."""
        if self.num_envs is None:
            return self.buffer
        if self.buffer.shape[0] == 1:
            return self.buffer.T
        return self.buffer[:self.num_envs].T

    @property
    def shared(self) -> bool:
        """Whether one row serves every env of a batch."""
        return self.num_envs is not None and self.buffer.shape[0] == 1 and self.num_envs > 1

    def view(self, cols: Any = None) -> FieldView:
        """Named access to the values (all envs, or the envs ``cols``); while
        :attr:`shared`, ``cols`` is ignored and each field reads as its single column."""
        if self.num_envs is not None and self.buffer.shape[0] == 1:
            return FieldView(self.p, self.layout)  # rows of one value broadcast over envs
        return FieldView(self.p, self.layout, cols)

    def assign(self, idx: np.ndarray, vals: np.ndarray, cols: Any = None) -> None:
        """Set the fields ``idx`` to ``vals`` for all envs (``cols=None``) or envs ``cols``."""
        if isinstance(self.p, list):
            for k, x in zip(idx.tolist(), np.asarray(vals).tolist(), strict=True):
                self.p[k] = x
            return
        if self.num_envs is None:
            self.p[idx] = vals
            return
        if cols is None:
            self.p[idx] = np.asarray(vals).reshape(len(idx), -1)
            return
        cols = np.atleast_1d(np.asarray(cols))
        if self.buffer.shape[0] == 1:
            if np.array_equal(self.buffer[0, idx], vals):
                return  # the shared values already
            full = np.empty((padded(self.num_envs), self.buffer.shape[1]))
            full[:] = self.buffer
            self.buffer = full
        self.p[np.ix_(idx, cols)] = np.asarray(vals).reshape(len(idx), 1)

    def set(self, values: dict[str, float], cols: Any = None) -> None:
        """Write ``values`` (by field name) for all envs or the envs ``cols``."""
        idx = np.array([self.layout.index[k] for k in values])
        self.assign(idx, np.array([float(v) for v in values.values()]), cols)
