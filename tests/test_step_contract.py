"""One step contract for every backend.

For every input, the compiled kernel (``wig_gym/physics/_kernel.c``), the generated
straight-line Python (``_kernel_py.py``) and the NumPy paths give the same bits, or the
same ``ValueError`` naming the input. Both backends run in this one process: the Model
methods read ``wig_gym.physics.dynamics.STEP_BACKEND`` at each call and an env's engine
reads it when it is built, so :func:`backend` switches between them (the compiled one is
skipped where it was not built). ``test_a_pure_python_process_gives_the_same_bits`` checks
that the switch is what ``WIG_GYM_PURE_PYTHON=1`` gives a fresh process.

The violations this file found at first (a NaN height reaching the NumPy table lookup, a
diverged step's message in the generated Python, ``step_batch``'s conversion of an
emptied list, the table lookup not bounded by the table buffer, unchecked buffer indices
in the NumPy and generated-Python paths) are fixed; their tests pass.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import re
import shutil
import subprocess
import sys
import sysconfig
import textwrap
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import wig_gym  # noqa: F401  (registers the envs)
from wig_gym.envs.single import WIGHeightEnv, WIGThrustAltitudeEnv
from wig_gym.envs.vector import (
    VECTOR_ENV_CLASSES,
    WIGHeightVectorEnv,
    WIGThrustAltitudeVectorEnv,
)
from wig_gym.physics import X113, dynamics, get_model

ROOT = Path(__file__).resolve().parents[1]
HAVE_C = dynamics._kernel is not None
BACKENDS = ("c", "python") if HAVE_C else ("python",)
DT = 0.05
MODEL = get_model(X113)
STATE = (1.0, 0.0, 0.05, 0.0, 0.03, 0.0)
CONTROL = (0.5, 0.01)
GUST = (0.001, -0.002, 0.003)


@contextlib.contextmanager
def backend(name: str) -> Iterator[None]:
    """Run the Model methods (and build envs) on ``name``: "c" or "python"."""
    old = dynamics.STEP_BACKEND
    dynamics.STEP_BACKEND = name
    try:
        yield
    finally:
        dynamics.STEP_BACKEND = old


def outcome(fn: Callable[[], Any]) -> tuple[str, Any]:
    """``("ok", bits)`` or ``(exception type, message)``: the thing compared across
    backends. Any exception is recorded (so a comparison shows every backend's answer);
    the tests then require ``ValueError`` where the contract says so."""
    try:
        r = fn()
    except Exception as exc:
        return type(exc).__name__, str(exc)
    return "ok", np.asarray(r, dtype=np.float64).tobytes()


def model_outcomes(y: Any, u: Any, g: Any, substeps: int = 1) -> dict[str, tuple[str, Any]]:
    """Every Model step path on ``(N, 6)`` states ``y``, ``(N, 2)`` controls and ``(N, 3)``
    gusts; results as ``(N, 6)`` bits. The scalar paths run where ``N == 1``."""
    y, u, g = (np.asarray(a, dtype=np.float64) for a in (y, u, g))
    m = MODEL
    out: dict[str, tuple[str, Any]] = {}
    for be in BACKENDS:
        with backend(be):
            out[f"step_batch[{be}]"] = outcome(lambda: m.step_batch(y, u, DT, g, substeps))
            out[f"step_rows[{be}]"] = outcome(
                lambda: m.step_rows(y.T, *u.T, *g.T, DT, substeps).T)
            if len(y) == 1:
                out[f"step_scalar[{be}]"] = outcome(
                    lambda: m.step_scalar(tuple(y[0]), tuple(u[0]), DT, tuple(g[0]),
                                          substeps))
    out["step_rows_numpy"] = outcome(lambda: m.step_rows_numpy(y.T, *u.T, *g.T, DT,
                                                               substeps).T)
    if len(y) == 1:
        out["step_scalar_python"] = outcome(
            lambda: m.step_scalar_python(tuple(y[0]), tuple(u[0]), DT, tuple(g[0]), substeps))
    return out


def env_digest(obs: Any, rew: Any, term: Any, trunc: Any, info: dict[str, Any]) -> tuple:
    """The bits of one step's (or reset's) return."""
    def bits(x: Any) -> Any:
        a = np.asarray(x)
        return (a.dtype.str, a.tobytes()) if a.dtype != object else repr(x)
    return (bits(obs), bits(rew), bits(term), bits(trunc),
            tuple((k, bits(v)) for k, v in sorted(info.items())))


def reset_digest(obs: Any, info: dict[str, Any]) -> tuple:
    return env_digest(obs, 0.0, False, False, info)


def rollout(env: Any, actions: Any) -> list[tuple]:
    return [env_digest(*env.step(a)) for a in actions]


def all_equal(results: dict[str, Any]) -> bool:
    vals = list(results.values())
    return all(v == vals[0] for v in vals[1:])


def rng_actions(shape: tuple[int, ...], seed: int = 0) -> np.ndarray:
    """float32 actions (what SB3 sends), partly outside [-1, 1] (they saturate)."""
    return np.random.default_rng(seed).uniform(-1.2, 1.2, shape).astype(np.float32)


def test_both_backends_are_under_test():
    if shutil.which("gcc") is not None or shutil.which("cc") is not None:
        assert HAVE_C, "a C compiler is here but the compiled kernel was not built"
    for be in BACKENDS:
        with backend(be):
            assert WIGHeightEnv().engine.compiled == (be == "c")
            assert WIGHeightVectorEnv(2).engine.compiled == (be == "c")


# -- 1. NaN, inf and zero-speed states ---------------------------------------------------

_NAN, _INF = math.nan, math.inf


def _bad(state: tuple[float, ...], message: str) -> Any:
    return pytest.param(state, message, id=message + ": " + ", ".join(map(str, state)))


BAD_STATES = [
    _bad((_NAN, 0.0, 0.05, 0.0, 0.03, 0.0), "state v must be finite"),
    _bad((1.0, _NAN, 0.05, 0.0, 0.03, 0.0), "state gamma must be finite"),
    _bad((1.0, 0.0, _INF, 0.0, 0.03, 0.0), "state theta must be finite"),
    _bad((1.0, 0.0, 0.05, -_INF, 0.03, 0.0), "state q must be finite"),
    _bad((1.0, 0.0, 0.05, 0.0, _NAN, 0.0), "state z must be finite"),
    _bad((1.0, 0.0, 0.05, 0.0, 0.03, _INF), "state x must be finite"),
    _bad((_INF, 0.0, 0.05, 0.0, 0.03, 0.0), "state v must be finite"),
    _bad((0.0, 0.0, 0.05, 0.0, 0.03, 0.0), "state v (speed) must be > 0"),
    _bad((-0.0, 0.0, 0.05, 0.0, 0.03, 0.0), "state v (speed) must be > 0"),
    _bad((-1.0, 0.0, 0.05, 0.0, 0.03, 0.0), "state v (speed) must be > 0"),
    # Several faults: the first check in order (finiteness of each field, then speed).
    _bad((0.0, 0.0, 0.05, 0.0, _NAN, _INF), "state z must be finite"),
]


@pytest.mark.parametrize(("state", "message"), BAD_STATES)
def test_nan_inf_and_zero_speed_states_raise_the_same_value_error_in_every_backend(
        state, message):
    got = model_outcomes([state], [CONTROL], [GUST], substeps=2)
    want = ("ValueError", f"state of row 0: {message}")
    assert got == dict.fromkeys(got, want)


def test_a_bad_row_of_a_batch_is_named_by_its_index_in_every_batch_backend():
    got = _bad_rows()
    assert got == dict.fromkeys(got, ("ValueError", "state of row 3: state z must be finite"))


def test_a_bad_row_of_a_batch_is_named_by_its_index_by_the_compiled_batch_steps():
    if not HAVE_C:
        pytest.skip("compiled kernel not built")
    got = {k: v for k, v in _bad_rows().items() if k.endswith("[c]")}
    assert got == dict.fromkeys(got, ("ValueError", "state of row 3: state z must be finite"))
    assert len(got) == 2


def _bad_rows() -> dict[str, tuple[str, Any]]:
    y = np.array([STATE] * 5)
    y[3, 4] = math.nan  # row 3: z
    y[4, 0] = 0.0  # row 4: speed (reported after row 3: the first env in order)
    return model_outcomes(y, [CONTROL] * 5, [GUST] * 5, substeps=3)


@pytest.mark.parametrize(("state", "control", "gust"), [
    ((1.0, 0.0, 0.0, 1e300, 0.03, 0.0), CONTROL, GUST),  # pitch rate: the step overflows
    ((1e300, 0.0, 0.0, 0.0, 0.03, 0.0), CONTROL, GUST),  # speed
    (STATE, (math.nan, 0.0), GUST),  # a NaN control (Model does not check controls)
    (STATE, CONTROL, (0.0, 0.0, math.inf)),  # an infinite headwind
], ids=["pitch-rate", "speed", "nan-throttle", "inf-gust"])
def test_a_step_that_diverges_raises_the_same_value_error_in_every_backend(state, control,
                                                                           gust):
    got = model_outcomes([state], [control], [gust])
    want = ("ValueError", "state of row 0: the step from this state diverged (non-finite "
            "result)")
    assert got == dict.fromkeys(got, want)


# -- 2. float32, non-contiguous and read-only inputs ---------------------------------------

def _valid_batch(n: int = 5, seed: int = 1) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Valid states, controls and gusts, exactly representable in float32."""
    r = np.random.default_rng(seed)
    y = np.array(STATE) + r.normal(0.0, 1.0, (n, 6)) * [0.05, 0.02, 0.02, 0.05, 0.005, 1.0]
    u = np.stack([r.uniform(0.2, 0.9, n), r.uniform(-0.05, 0.05, n)], axis=1)
    g = r.normal(0.0, 0.01, (n, 3))
    return tuple(a.astype(np.float32).astype(np.float64) for a in (y, u, g))


def _variants(a: np.ndarray) -> dict[str, np.ndarray]:
    """``a`` (float64, C-contiguous) as float32, as views that are not C-contiguous, and
    read-only: every one holds the same values."""
    big = np.zeros((2 * a.shape[0], 3 * a.shape[1]))
    big[::2, ::3] = a
    ro = a.copy()
    ro.setflags(write=False)
    ro32 = a.astype(np.float32)
    ro32.setflags(write=False)
    return {"float32": a.astype(np.float32), "fortran": np.asfortranarray(a),
            "transposed": np.ascontiguousarray(a.T).T, "strided": big[::2, ::3],
            "read-only": ro, "read-only-float32": ro32,
            "reversed": a[::-1].copy()[::-1]}


def test_float32_strided_and_read_only_model_inputs_give_the_bits_of_float64_input():
    y, u, g = _valid_batch()
    ref = model_outcomes(y, u, g, substeps=2)
    assert ref["step_rows_numpy"][0] == "ok" and all_equal(ref), ref
    want = ref["step_rows_numpy"]
    for which in range(3):
        base = (y, u, g)[which]
        for label, arr in _variants(base).items():
            assert not (label in ("fortran", "transposed", "strided", "reversed")
                        and arr.flags.c_contiguous)
            args = [y, u, g]
            args[which] = arr
            before = np.array(arr, copy=True)
            for be in BACKENDS:
                with backend(be):
                    got = outcome(lambda a=args: MODEL.step_batch(a[0], a[1], DT, a[2], 2))
                assert got == want, (be, ("state", "control", "gust")[which], label)
                np.testing.assert_array_equal(arr, before)  # the input is left alone
    # One state as a float32 / read-only array, through the scalar paths.
    y32 = y[0].astype(np.float32)
    y32.setflags(write=False)
    one = model_outcomes(y[:1], u[:1], g[:1], substeps=2)
    for be in BACKENDS:
        with backend(be):
            got = outcome(lambda: MODEL.step_scalar(y32, u[0].astype(np.float32), DT,
                                                    g[0].astype(np.float32), 2))
        assert got == one["step_rows_numpy"], be
    assert outcome(lambda: MODEL.step_scalar_python(y32, u[0], DT, g[0], 2)) == \
        one["step_rows_numpy"]


@pytest.mark.parametrize("env_cls", [WIGHeightEnv, WIGThrustAltitudeEnv])
def test_single_env_float32_actions_give_the_bits_of_float64_actions(env_cls):
    n_act = env_cls().action_space.shape[0]
    acts = rng_actions((12, n_act), seed=2)
    got = {}
    for be in BACKENDS:
        for kind, seq in (("float32", list(acts)),
                          ("float64", [a.astype(np.float64) for a in acts]),
                          ("list", [a.tolist() for a in acts]),
                          ("strided", [np.repeat(a, 2)[::2] for a in acts]),
                          ("read-only", [_readonly(a) for a in acts])):
            with backend(be):
                env = env_cls()
            got[f"{be}/{kind}"] = [reset_digest(*env.reset(seed=3)), *rollout(env, seq)]
    assert all_equal(got), [k for k in got if got[k] != got["python/float64"]]


def _readonly(a: np.ndarray) -> np.ndarray:
    b = a.copy()
    b.setflags(write=False)
    return b


@pytest.mark.parametrize("env_cls", [WIGHeightVectorEnv, WIGThrustAltitudeVectorEnv])
def test_vector_env_float32_strided_and_read_only_actions_give_the_bits_of_float64(env_cls):
    n = 4
    n_act = env_cls(1).single_action_space.shape[0]
    acts = rng_actions((10, n, n_act), seed=4)
    ref64 = [a.astype(np.float64) for a in acts]
    # An (N, n) view that is not C-contiguous: every other column of a wider array.
    wide = np.zeros((10, n, 2 * n_act), dtype=np.float32)
    wide[:, :, ::2] = acts
    strided = [w[:, ::2] for w in wide]
    transposed = [np.ascontiguousarray(a.T).T for a in ref64]  # (N, 1): still contiguous
    assert not strided[0].flags.c_contiguous
    assert n_act == 1 or not transposed[0].flags.c_contiguous
    got = {}
    for be in BACKENDS:
        for kind, seq in (("float64", ref64), ("float32", list(acts)), ("strided", strided),
                          ("transposed", transposed), ("read-only", [_readonly(a) for a in acts]),
                          ("list", [a.tolist() for a in acts])):
            with backend(be):
                env = env_cls(n)
            got[f"{be}/{kind}"] = [reset_digest(*env.reset(seed=5)), *rollout(env, seq)]
    assert all_equal(got), [k for k in got if got[k] != got["python/float64"]]


# -- 3. batches of N = 0; num_envs >= 1 ----------------------------------------------------

def test_a_kernel_batch_of_zero_envs_returns_an_empty_result():
    z = np.zeros(0)
    for be in BACKENDS:
        with backend(be):
            for u, g in ((np.zeros((0, 2)), np.zeros((0, 3))), (CONTROL, GUST), (CONTROL, None)):
                out = MODEL.step_batch(np.zeros((0, 6)), u, DT, g, substeps=2)
                assert out.shape == (0, 6) and out.dtype == np.float64, be
            out = MODEL.step_rows(np.zeros((6, 0)), z, z, z, z, z, DT)
            assert out.shape == (6, 0) and out.dtype == np.float64, be
    out = MODEL.step_rows_numpy(np.zeros((6, 0)), z, z, z, z, z, DT)
    assert out.shape == (6, 0) and out.dtype == np.float64


@pytest.mark.parametrize("num_envs", [0, -1, True, 1.5, None, "4"])
def test_the_vector_env_needs_at_least_one_env(num_envs):
    for be in BACKENDS:
        with backend(be):
            for cls in VECTOR_ENV_CLASSES.values():
                with pytest.raises(ValueError, match="num_envs"):
                    cls(num_envs)
            with pytest.raises(ValueError, match="num_envs"):
                gym.make_vec("WIGHeight-v0", num_envs=num_envs,
                             vectorization_mode="vector_entry_point")


# -- 4. what an action must be -------------------------------------------------------------

def _messages(make: Callable[[], Any], bad: list[Any], good: np.ndarray, steps: int = 3
              ) -> dict[str, Any]:
    """Per backend: the outcome of each bad action (each after a good step), then the
    rollout of the env against a twin that never saw the bad ones."""
    out = {}
    for be in BACKENDS:
        with backend(be):
            env, twin = make(), make()
        env.reset(seed=7)
        twin.reset(seed=7)
        msgs = []
        for a in bad:
            try:
                env.step(a)
                msgs.append(("ok", None))
            except Exception as exc:
                msgs.append((type(exc).__name__, str(exc)))
        # A rejected step changes nothing: the env goes on as its twin.
        assert rollout(env, [good] * steps) == rollout(twin, [good] * steps), be
        out[be] = msgs
    return out


VECTOR_BAD_ACTIONS = {
    "transposed (n, N)": (lambda n, k: np.zeros((k, n)), r"shape \({n}, {k}\), got \({k}, {n}\)"),
    "flat (N*n,)": (lambda n, k: np.zeros(n * k), r"shape \({n}, {k}\), got \({nk},\)"),
    "extra axis": (lambda n, k: np.zeros((n, k, 1)), r"shape \({n}, {k}\), got \({n}, {k}, 1\)"),
    "one env short": (lambda n, k: np.zeros((n - 1, k)), r"shape \({n}, {k}\)"),
    "scalar": (lambda n, k: 0.5, r"shape \({n}, {k}\), got \(\)"),
    "complex": (lambda n, k: np.zeros((n, k), dtype=complex), "real numbers.*complex128"),
    "complex64 zero imag": (lambda n, k: np.full((n, k), 0.5 + 0j, dtype=np.complex64),
                            "real numbers.*complex64"),
    "object of floats": (lambda n, k: np.full((n, k), 0.5, dtype=object), "real numbers.*object"),
    "strings": (lambda n, k: np.full((n, k), "0.5"), "real numbers"),
    "nan": (lambda n, k: np.where(np.eye(n, k) > 0, np.nan, 0.0), "finite"),
    "inf": (lambda n, k: np.full((n, k), np.inf, dtype=np.float32), "finite"),
    "-inf in the last env": (lambda n, k: np.vstack([np.zeros((n - 1, k)), [[-np.inf] * k]]),
                             "finite"),
    "datetime": (lambda n, k: np.zeros((n, k), dtype="M8[s]"), "real numbers"),
    "ragged list": (lambda n, k: [[0.1] * k] * (n - 1) + [[0.1] * (k + 1)], r"shape \({n}, {k}\)"),
    "nested too deep": (lambda n, k: [[0.1] * k] * (n - 1) + [[[0.1]] * k], r"shape \({n}, {k}\)"),
    "None in the list": (lambda n, k: [[0.1] * k] * (n - 1) + [None], "actions"),
}


@pytest.mark.parametrize(("env_cls", "n_act"), [(WIGHeightVectorEnv, 2),
                                                 (WIGThrustAltitudeVectorEnv, 1)])
def test_vector_actions_must_be_exactly_n_envs_by_n_actions_of_finite_reals(env_cls, n_act):
    n = 4  # != n_act, so a transposed array has another shape
    bad = {k: f(n, n_act) for k, (f, _) in VECTOR_BAD_ACTIONS.items()}
    got = _messages(lambda: env_cls(n), list(bad.values()), np.full((n, n_act), 0.1))
    assert all_equal(got), got
    for (label, (_, pattern)), (kind, msg) in zip(VECTOR_BAD_ACTIONS.items(), got[BACKENDS[0]],
                                                  strict=True):
        assert kind == "ValueError", (label, kind, msg)
        assert re.search(pattern.format(n=n, k=n_act, nk=n * n_act), msg), (label, msg)
        assert "action" in msg, (label, msg)


SINGLE_BAD_ACTIONS = {
    "complex": np.array([0.1, 0.2], dtype=complex),
    "complex64 zero imag": np.array([0.5 + 0j, 0.5 + 0j], dtype=np.complex64),
    "complex python": [0.1 + 0j, 0.2],
    "one short": np.array([0.1], dtype=np.float32),
    "one long": [0.1, 0.2, 0.3],
    "empty": [],
    "scalar": 0.5,
    "nan": np.array([np.nan, 0.0], dtype=np.float32),
    "nan in a list": [0.0, math.nan],
    "inf": np.array([0.0, np.inf]),
    "-inf": [-math.inf, 0.0],
    "string": "0.1",
    "strings": ["0.1", "0.2"],
    "string array": np.array(["a", "b"]),
    "bytes": b"ab",
    "object of floats": np.array([0.1, 0.2], dtype=object),
    "None": None,
    "dict": {"throttle": 0.1, "elevator": 0.2},
    "ragged list": [[0.1], [0.2, 0.3]],
}


def test_single_env_rejects_complex_wrong_length_nan_inf_and_string_actions():
    good = np.array([0.1, -0.1], dtype=np.float32)
    got = _messages(WIGHeightEnv, list(SINGLE_BAD_ACTIONS.values()), good)
    assert all_equal(got), got
    for label, (kind, msg) in zip(SINGLE_BAD_ACTIONS, got[BACKENDS[0]], strict=True):
        assert kind == "ValueError", (label, kind, msg)
        assert msg.startswith("action must be 2 finite real numbers"), (label, msg)
    # The one-action task: two numbers are the wrong length.
    got = _messages(WIGThrustAltitudeEnv, [[0.1, 0.2], np.zeros(2, np.float32), [math.nan]],
                    np.array([0.3], dtype=np.float32))
    assert all_equal(got), got
    assert all(k == "ValueError" and m.startswith("action must be 1 finite real numbers")
               for k, m in got[BACKENDS[0]]), got


# -- 5. a reset that raises changes nothing ------------------------------------------------

INVALID_OPTIONS = [{"gust_level": "bogus"}, {"target_height_c": -1.0},
                   {"target_height_c": math.nan}, {"initial_state": (1.0, 0.0)},
                   {"bogus_option": 1}]


@pytest.mark.parametrize("options", INVALID_OPTIONS, ids=repr)
def test_a_failed_first_reset_leaves_the_env_refusing_to_step(options):
    for be in BACKENDS:
        with backend(be):
            venv, env = WIGHeightVectorEnv(3), WIGHeightEnv()
        for e, act in ((venv, np.zeros((3, 2))), (env, np.zeros(2, np.float32))):
            for seed in (None, 5):
                with pytest.raises(ValueError, match="options"):
                    e.reset(seed=seed, options=options)
                with pytest.raises(RuntimeError, match=r"reset\(\)"):
                    e.step(act)
        # ... and the masked reset still needs a full one first.
        with pytest.raises(RuntimeError, match="reset"):
            venv.reset(options={"reset_mask": np.ones(3, dtype=bool)})


def _twins(make: Callable[[], Any]) -> dict[str, tuple[Any, Any]]:
    out = {}
    for be in BACKENDS:
        with backend(be):
            out[be] = (make(), make())
    return out


@pytest.mark.parametrize("options", INVALID_OPTIONS[:3], ids=repr)
@pytest.mark.parametrize("kind", ["single", "vector"])
def test_a_failed_seeded_reset_does_not_reseed(kind, options):
    n = 3
    if kind == "single":
        make, acts = WIGHeightEnv, list(rng_actions((8, 2), seed=8))
    else:
        make, acts = (lambda: WIGHeightVectorEnv(n)), list(rng_actions((8, n, 2), seed=8))
    traces = {}
    for be, (env, twin) in _twins(make).items():
        for e in (env, twin):
            e.reset(seed=1)
            rollout(e, acts[:2])
        with pytest.raises(ValueError, match="options"):
            env.reset(seed=5, options=options)
        # A plain reset and the steps after it: as if the failed call had not happened
        # (a reseed to 5 would give other episodes and noise).
        got = [reset_digest(*env.reset()), *rollout(env, acts)]
        want = [reset_digest(*twin.reset()), *rollout(twin, acts)]
        assert got == want, be
        # Sanity: a reseed to 5 would have given another start.
        assert reset_digest(*env.reset(seed=5)) != got[0], be
        traces[be] = got
    assert all_equal(traces)


@pytest.mark.parametrize("kind", ["single", "vector"])
def test_a_failed_reset_of_a_running_env_lets_it_step_on_as_its_twin(kind):
    n = 3
    if kind == "single":
        make, acts = WIGHeightEnv, list(rng_actions((10, 2), seed=9))
    else:
        make, acts = (lambda: WIGHeightVectorEnv(n)), list(rng_actions((10, n, 2), seed=9))
    traces = {}
    for be, (env, twin) in _twins(make).items():
        for e in (env, twin):
            e.reset(seed=2)
            rollout(e, acts[:3])
        for seed in (None, 11):
            for options in INVALID_OPTIONS:
                with pytest.raises(ValueError):
                    env.reset(seed=seed, options=options)
        if kind == "vector":
            with pytest.raises(ValueError, match="reset_mask"):
                env.reset(seed=11, options={"reset_mask": np.zeros(n, dtype=bool)})
            with pytest.raises(ValueError, match="seed"):
                env.reset(seed=[1, 2])
        got, want = rollout(env, acts[3:]), rollout(twin, acts[3:])
        assert got == want, be
        traces[be] = got
    assert all_equal(traces)


BAD_VECTOR_SEEDS = [1.5, "x", b"abc", True, -1, [1, 2, -3], [1, 2, "a"], [1.5, 2, 3],
                    [1, 2, True], [1, 2], [1, 2, 3, 4], {1, 2, 3}, np.array([1.0, 2.0, 3.0])]
BAD_RESET_MASKS = [[[True], [False, True], True], [1, 0, 1], np.array([True, False]),
                   np.zeros(3, dtype=bool), "abc", [True, False, "x"]]


def test_vector_reset_seeds_and_masks_must_be_valid_and_a_bad_one_changes_nothing():
    n = 3
    acts = list(rng_actions((6, n, 2), seed=12))
    traces = {}
    for be, (env, twin) in _twins(lambda: WIGHeightVectorEnv(n)).items():
        for e in (env, twin):
            e.reset(seed=3)
            rollout(e, acts[:2])
        for seed in BAD_VECTOR_SEEDS:
            with pytest.raises(ValueError, match="seed"):
                env.reset(seed=seed)
        for mask in BAD_RESET_MASKS:
            with pytest.raises(ValueError, match="reset_mask"):
                env.reset(options={"reset_mask": mask})
        assert rollout(env, acts[2:]) == rollout(twin, acts[2:]), be
        # NumPy integers are integers: the same episodes as Python ints.
        for a, b in ((np.int64(4), 4), (np.array([4, 5, 6]), [4, 5, 6]),
                     ([np.int32(4), np.uint8(5), 6], (4, 5, 6))):
            assert reset_digest(*env.reset(seed=a)) == reset_digest(*twin.reset(seed=b)), be
        traces[be] = [reset_digest(*env.reset(seed=[7, 8, 9])), *rollout(env, acts)]
    assert all_equal(traces)


# -- 6. the use-after-free probe -----------------------------------------------------------

class Evil:
    """An item whose ``__float__`` empties the list that holds it."""

    def __init__(self, owner: list) -> None:
        self.owner = owner

    def __float__(self) -> float:
        self.owner.clear()
        return 0.5

    def __index__(self) -> int:  # also as an integer (e.g. substeps)
        self.owner.clear()
        return 1


def _evil_lists(values: list[float], nested: bool) -> Iterator[Any]:
    """``values`` with an Evil at each position in turn (inner lists when ``nested``)."""
    for pos in range(len(values)):
        lst: list[Any] = list(values)
        lst[pos] = Evil(lst)
        yield [lst] if nested else lst


def _evil_ok(fn: Callable[..., Any], *args: Any) -> str:
    """The contract: ValueError or a result; anything else is reported."""
    try:
        fn(*args)
    except ValueError:
        return "ValueError"
    except Exception as exc:
        return f"{type(exc).__name__}: {exc}"
    return "ok"


def test_an_action_list_emptied_by_float_is_rejected_by_the_single_and_vector_env():
    for be in BACKENDS:
        with backend(be):
            env, venv = WIGHeightEnv(), WIGHeightVectorEnv(3)
        env.reset(seed=0)
        venv.reset(seed=0)
        for lst in _evil_lists([0.1, 0.2], nested=False):
            assert _evil_ok(env.step, lst) in ("ValueError", "ok"), be
        rows = [[0.1, 0.2], [0.3, 0.4], [0.5, 0.6]]
        for r in range(3):
            for row in _evil_lists(rows[r], nested=False):
                acts = [list(x) for x in rows]
                acts[r] = row
                assert _evil_ok(venv.step, acts) in ("ValueError", "ok"), be
            acts = [list(x) for x in rows]
            acts[r] = Evil(acts)  # the outer list emptied
            assert _evil_ok(venv.step, acts) in ("ValueError", "ok"), be
        venv.step(np.zeros((3, 2)))  # still usable
        env.step(np.zeros(2, np.float32))


EVIL_MODEL_CASES = [
    pytest.param("step_scalar", 0, id="step_scalar-state"),
    pytest.param("step_scalar", 1, id="step_scalar-control"),
    pytest.param("step_scalar", 2, id="step_scalar-gust"),
    pytest.param("step_scalar_python", 0, id="step_scalar_python-state"),
    pytest.param("step_scalar_python", 1, id="step_scalar_python-control"),
    pytest.param("step_scalar_python", 2, id="step_scalar_python-gust"),
    pytest.param("step_batch", 0, id="step_batch-state"),
] + [pytest.param("step_batch", k, id=f"step_batch-{w}")
    for k, w in ((1, "control"), (2, "gust"))]


@pytest.mark.parametrize(("method", "which"), EVIL_MODEL_CASES)
def test_a_model_input_list_emptied_by_float_raises_value_error_or_works(method, which):
    base = [list(STATE), list(CONTROL), list(GUST)]
    bad = []
    for be in BACKENDS:
        with backend(be):
            step = getattr(MODEL, method)
            for nested in ((False, True) if method == "step_batch" else (False,)):
                for lst in _evil_lists(base[which], nested):
                    args = [([a] if method == "step_batch" else a) for a in base]
                    args[which] = lst
                    r = _evil_ok(step, args[0], args[1], DT, args[2])
                    if r not in ("ValueError", "ok"):
                        bad.append((be, nested, r))
            one = (lambda a: [a]) if method == "step_batch" else (lambda a: a)
            r = _evil_ok(step, one(STATE), one(CONTROL), DT, one(GUST), Evil([]))
            if r not in ("ValueError", "ok"):
                bad.append((be, "substeps", r))
    assert not bad


# -- 7. AddressSanitizer -------------------------------------------------------------------
#
# The compiled kernel is rebuilt with AddressSanitizer and driven, in a subprocess (libasan
# preloaded, since the Python binary is not instrumented), with valid arguments, buffers of
# the wrong size, kind or layout, the Evil list, out-of-range ids and states whose buffer
# indices are corrupt. The ASan module is put in sys.modules as wig_gym.physics._kernel
# before wig_gym is imported, so the Model and the envs in the probe also run on it.
#
# That the check can fail: test_the_asan_probe_catches_a_bounds_check_made_one_too_loose
# builds a temporary copy of _kernel.c whose noise-block bounds checks are `<=` instead of
# `<` and asserts that the probe then dies with an ASan heap-buffer-overflow (the probe
# puts the last env's noise_row exactly one block past its end). Verified by hand the same
# way, on temporary copies (never the repository's file): reading the state field x as
# Y[6 * LD + i] in rk4_kernel (one past Y) -> heap-buffer-overflow, READ of size 8 in
# py_rk4_rows; the tail-delay checks `< ROWS_HI` made `<= ROWS_HI` -> heap-buffer-overflow
# in py_initial_flare; the noise checks -> heap-buffer-overflow in py_step_flare; and the
# table probe (the test below) reports heap-buffer-overflow in py_rk4_rows / py_step_height.
# Measured here (gcc 12, 2 cores, the ~5600-line file): one -O1 ASan build 1.7-2.5 s, one
# probe run 1.4-2 s; all the ASan tests of this file together about 10 s.

ASAN_FLAGS = ["-fsanitize=address", "-fno-omit-frame-pointer", "-O1", "-ffp-contract=off",
              "-fno-builtin-sin", "-fno-builtin-cos", "-fno-builtin-sincos"]
ASAN_PREAMBLE = r"""
import importlib.util, math, sys
import numpy as np
spec = importlib.util.spec_from_file_location("wig_gym.physics._kernel", sys.argv[1])
K = importlib.util.module_from_spec(spec)
sys.modules[spec.name] = K
spec.loader.exec_module(K)
from wig_gym.physics import X113, dynamics, get_model
assert dynamics._kernel is K and dynamics.STEP_BACKEND == "c"

# Every kernel function records the arguments of its first call in each context (copies,
# taken before the call), so the probe reuses exactly the buffers the package passes,
# whatever their layout.
REAL = {n: getattr(K, n) for n in dir(K) if not n.startswith("_") and callable(getattr(K, n))}
RECORDED = {}
CONTEXT = ["setup"]

def _copies(args):
    return [a.copy() if isinstance(a, np.ndarray) else a for a in args]

def _recorder(name, fn):
    def wrapper(*args):
        key = (name, CONTEXT[0])
        if key not in RECORDED:
            RECORDED[key] = _copies(args)
        return fn(*args)
    wrapper.__name__ = name
    return wrapper

for _n, _f in REAL.items():
    setattr(K, _n, _recorder(_n, _f))
"""

ASAN_PROBE = ASAN_PREAMBLE + r"""
from wig_gym.envs import constants as C
from wig_gym.envs.single import ENV_CLASSES
from wig_gym.envs.vector import VECTOR_ENV_CLASSES
from wig_gym.physics import _kernel_py

REJECT = (ValueError, TypeError, BufferError)
N = 3
count = {"calls": 0, "rejected": 0}

class Evil:
    def __init__(self, owner):
        self.owner = owner
    def __float__(self):
        self.owner.clear()
        return 0.5

def evil_list(n):
    lst = [0.5] * max(n, 2)
    lst[0] = Evil(lst)
    return lst

def call(fn, args, must_reject=False, what=""):
    count["calls"] += 1
    try:
        r = fn(*args)
    except REJECT:
        count["rejected"] += 1
        return "rejected"
    # step1_*: an action it does not take as it is comes back as NEED_ACTION (the caller
    # converts it), a used-up noise block as NEED_NOISE: refusals, not reads.
    if (fn.__name__.startswith("step1_") and isinstance(r, tuple)
            and r[0] in (_kernel_py.NEED_ACTION, _kernel_py.NEED_NOISE)):
        count["rejected"] += 1
        return "rejected"
    assert not must_reject, f"{fn.__name__}: {what} was accepted"
    return r

def strided(a):
    big = np.zeros(2 * a.size, dtype=a.dtype)
    big[::2] = a.ravel()
    return big[::2]

def readonly(a):
    a = a.copy()
    a.setflags(write=False)
    return a

# -- drive the package on the ASan kernel: every kernel it calls gets recorded ---------------
m = get_model(X113)
CONTEXT[0] = "model"
Y0 = np.ascontiguousarray(np.array([[1.0, 0.0, 0.05, 0.0, 0.03, 0.0]] * N).T)
cols = [np.full(N, 0.5), np.full(N, 0.01), np.zeros(N), np.zeros(N), np.full(N, 0.001)]
out = m.step_rows(Y0, *cols, 0.05, 2)
assert out.tobytes() == m.step_rows_numpy(Y0, *cols, 0.05, 2).tobytes()
for env_id, cls in VECTOR_ENV_CLASSES.items():
    CONTEXT[0] = "vector " + env_id
    venv = cls(N)
    assert venv.engine.compiled
    dynamics.STEP_BACKEND = "python"
    twin = cls(N)  # the NumPy transition: the same bits
    dynamics.STEP_BACKEND = "c"
    for e in (venv, twin):
        e.reset(seed=0)
    for k in range(4):
        a = np.full((N, venv.single_action_space.shape[0]), 0.3 * k - 0.5, dtype=np.float32)
        assert venv.step(a)[0].tobytes() == twin.step(a)[0].tobytes(), env_id
    venv.reset(options={"reset_mask": np.arange(N) == 1})
    CONTEXT[0] = "single " + env_id
    env = ENV_CLASSES[env_id]()
    env.reset(seed=0)
    for k in range(3):
        env.step(np.full(env.action_space.shape, 0.2 * k - 0.2, dtype=np.float32))
for name in REAL:
    if name.startswith(("step_", "initial_", "info_")) or name == "rk4_rows":
        assert any(n == name for n, _ in RECORDED), f"{name} was not exercised"

# -- each recorded call, then with each argument made wrong ----------------------------------
# Argument roles by kernel: which is the ids, which buffers have free row counts (one item
# short may still be whole rows when N = 1), which are safe to fill with garbage (not K/P/TAB:
# a corrupt tab_n is the table test below).
ROLES = {"rk4_rows": (None, (), (2, 3, 4, 5, 6, 7)),
         "step1_": (None, (2, 3, 4), (1, 2, 3, 4, 6)),
         "step_": (8, (2, 3, 4), (1, 2, 3, 4, 6)),
         "initial_": (7, (2, 3, 4), (1, 2, 3, 4, 5)),
         "info_dict_": (None, (), (1,)),
         "info_": (None, (), (1,))}

def roles(name):
    for prefix, r in ROLES.items():
        if name.startswith(prefix):
            return r
    return None, (), ()

BAD_IDS = [np.array([-1]), np.array([0, 1 << 40]), np.array([0, -(1 << 62)]),
           np.array([0, 1], dtype=np.int32), np.array([0.0, 1.0]), np.array([True, False]),
           np.arange(4)[::2], [0, 1], evil_list(2), "01"]

for (name, ctx), args in sorted(RECORDED.items(), key=lambda kv: kv[0]):
    fn = REAL[name]
    ids_at, free_rows, fill = roles(name)
    ok = call(fn, _copies(args))
    if name.startswith(("rk4_rows", "step_", "initial_")):
        assert ok == (0, -1), (name, ctx, ok)
    else:
        assert ok != "rejected", (name, ctx)
    n = None
    for k, a in enumerate(args):
        if isinstance(a, np.ndarray):
            variants = [("one item long", np.append(a.ravel(), a.ravel()[:1]), False),
                        ("empty", np.zeros(0, a.dtype), False),
                        ("read-only", readonly(a), False),
                        ("as another dtype", a.astype({"d": np.float32, "f": np.float64}.get(
                            a.dtype.char, np.int32)), True),
                        ("an Evil list", evil_list(a.size), True)]
            if a.size and k != ids_at:
                variants.append(("one item short", a.ravel()[:-1].copy(), k not in free_rows))
            if a.size > 1:
                variants.append(("not contiguous", strided(a), True))
            if k != ids_at:
                variants.append(("None", None, True))
            if k in fill:
                variants += [(f"filled with {x}", np.full_like(a, x), False)
                             for x in (math.nan, math.inf, -1e300, 1e300, 2.0**63)]
            if k == ids_at:
                variants += [(f"ids {v!r}", v, True) for v in BAD_IDS]
        elif isinstance(a, int):
            n = a
            # (rk4_rows: substeps, which the call loops over; the info kernels: N)
            big = (a + 1,) if name == "rk4_rows" else (a + 1, a + 8, 1 << 40, -(1 << 62))
            variants = [(f"{v}", v, False) for v in (0, -1, *big)]
            variants += [("an Evil", Evil([]), True), ("a float", 0.5, True)]
        elif isinstance(a, float):
            variants = [(f"{v}", v, False) for v in (math.nan, math.inf, -1.0, 0.0, 1e300)]
        elif a is None and k == ids_at:
            variants = [(f"ids {v!r}", v, True) for v in BAD_IDS]
            variants += [("ids in range", np.array([0, 0]), False),
                         ("no ids", np.zeros(0, dtype=np.int64), False)]
        else:
            variants = []
        for label, v, must_reject in variants:
            if name.startswith("step1_") and k == 6 and label == "as another dtype":
                must_reject = False  # step1 takes float32 and float64 actions as they are
            bad = _copies(args)
            bad[k] = v
            call(fn, bad, must_reject, f"{ctx}: argument {k} {label}")

    # Corrupt buffer indices in the state: the OOB code, for the env that has them.
    if name.startswith("step_"):
        names = getattr(_kernel_py, name[5:].upper() + "_STATE")
        s_arg = args[1]
        n_env = args[7].size // len(C.OBS_NAMES)  # OBS: (N, NOBS) or (NOBS,)
        hist_rows = args[3].size // n_env
        cases = {"noise_row": (C.NOISE_BLOCK_STEPS, C.NOISE_BLOCK_STEPS + 1, -1.0, 1e6,
                               1e300, -1e300, 2.0**63, math.nan, math.inf, -math.inf),
                 "hist_pos": (2 * hist_rows - 1, hist_rows + 0.5, 0.5, 1e6, -1e6, 2.0**63,
                              -(2.0**63), math.nan, math.inf)}
        for field, values in cases.items():
            f = names.index(field)
            for env in sorted({0, n_env - 1}):
                for v in values:
                    s = s_arg.copy()
                    if s.ndim == 1:
                        s[f] = v
                    else:
                        s[f, env] = v
                    for ids in (None, np.array([env], dtype=np.int64)):
                        bad = _copies(args)
                        bad[1], bad[8] = s, ids
                        got = call(fn, bad)
                        assert got == (999, env), (name, ctx, field, v, env, got)

# -- the public API on the ASan kernel, with the Evil list ------------------------------------
CONTEXT[0] = "public"
env = ENV_CLASSES["WIGHeight-v0"]()
env.reset(seed=0)
for pos in range(2):
    lst = [0.1, 0.2]
    lst[pos] = Evil(lst)
    call(env.step, [lst], True, "an Evil action list")
venv = VECTOR_ENV_CLASSES["WIGHeight-v0"](N)
venv.reset(seed=0)
acts = [[0.1, 0.2] for _ in range(N)]
acts[N - 1][1] = Evil(acts[N - 1])
call(venv.step, [acts], True, "an Evil action list")
state, control, gust = [1.0, 0.0, 0.05, 0.0, 0.03, 0.0], [0.5, 0.0], [0.0, 0.0, 0.0]
for which in range(3):
    for pos in range((6, 2, 3)[which]):
        args = [list(state), list(control), list(gust)]
        args[which][pos] = Evil(args[which])
        call(m.step_scalar, [args[0], args[1], 0.05, args[2]], True, "an Evil list")
        args = [[list(state)], [list(control)], [list(gust)]]
        args[which][0][pos] = Evil(args[which][0])
        try:  # (only memory safety is probed here; the messages are tested in-process)
            m.step_batch(args[0], args[1], 0.05, args[2])
        except (ValueError, RuntimeError):
            pass
print(f"PROBE OK: {len(RECORDED)} recorded kernel calls, {count['calls']} probes, "
      f"{count['rejected']} rejected")
"""

# The lookup's interval index is clamped by the table length the constants / parameters
# name (K's / P's tab_n), not by the rows of the TAB buffer. argv[2] picks the case.
ASAN_TABLE_PROBE = ASAN_PREAMBLE + r"""
from wig_gym.envs.vector import WIGHeightVectorEnv
from wig_gym.physics import _kernel_py
m = get_model(X113)
N = 2
cols = [np.full(N, 0.5), np.zeros(N), np.zeros(N), np.zeros(N), np.zeros(N)]
# z = 0: h = 0, the lookup's last interval (tab_n - 1): one row past a TAB one row short.
Y = np.ascontiguousarray(np.array([[1.0, 0.0, 0.05, 0.0, 0.0, 0.0]] * N).T)
short = m.tables.flat[:-1].copy()
case = sys.argv[2]
if case == "rk4_rows-short-table":
    print(REAL["rk4_rows"](m._kvec, short, Y.copy(), *cols, 0.05, 1))
elif case == "rk4_rows-tab_n-0":
    kv = m._kvec.copy()
    kv[_kernel_py.RK4_CONSTANTS.index("tab_n")] = 0.0  # interval -1
    print(REAL["rk4_rows"](kv, m.tables.flat, Y.copy(), *cols, 0.05, 1))
else:
    assert case == "step_height-short-table"
    CONTEXT[0] = "vector"
    venv = WIGHeightVectorEnv(N)
    venv.reset(seed=0)
    venv.step(np.zeros((N, 2)))
    args = RECORDED[("step_height", "vector")]
    s = args[1].copy()
    s[_kernel_py.HEIGHT_STATE.index("z")] = 0.0
    print(REAL["step_height"](args[0], s, *args[2:5], short, *args[6:]))
"""


def _build_asan(src: Path, out_dir: Path) -> Path:
    suffix = sysconfig.get_config_var("EXT_SUFFIX") or ".so"
    out = out_dir / f"_kernel{suffix}"
    cmd = ["gcc", "-shared", "-fPIC", *ASAN_FLAGS, f"-I{sysconfig.get_paths()['include']}",
           str(src), "-o", str(out)]
    res = subprocess.run(cmd, capture_output=True, text=True, timeout=300, check=False)
    assert res.returncode == 0, res.stderr[-4000:]
    return out


def _run_asan(module: Path, probe: str, *argv: str) -> subprocess.CompletedProcess:
    libasan = subprocess.run(["gcc", "-print-file-name=libasan.so"], capture_output=True,
                             text=True, check=True).stdout.strip()
    env = {k: v for k, v in os.environ.items() if k != "WIG_GYM_PURE_PYTHON"}
    env.update(LD_PRELOAD=libasan, ASAN_OPTIONS="detect_leaks=0",
               PYTHONPATH=os.pathsep.join([str(ROOT), env.get("PYTHONPATH", "")]))
    return subprocess.run([sys.executable, "-c", probe, str(module), *argv], env=env, cwd=ROOT,
                          capture_output=True, text=True, timeout=300, check=False)


@pytest.fixture(scope="module")
def asan_kernel(tmp_path_factory) -> Path:
    if shutil.which("gcc") is None:
        pytest.skip("no gcc: the AddressSanitizer check needs it")
    libasan = subprocess.run(["gcc", "-print-file-name=libasan.so"], capture_output=True,
                             text=True, check=False).stdout.strip()
    if not os.path.isabs(libasan) or not os.path.exists(libasan):
        pytest.skip("gcc has no libasan.so")
    return _build_asan(ROOT / "wig_gym" / "physics" / "_kernel.c",
                       tmp_path_factory.mktemp("asan"))


def _asan_report(res: subprocess.CompletedProcess) -> str:
    return f"exit {res.returncode}\n--- stdout\n{res.stdout[-3000:]}\n--- stderr\n" \
           f"{res.stderr[-6000:]}"


def test_the_compiled_kernel_reads_and_writes_only_inside_its_buffers_under_asan(asan_kernel):
    res = _run_asan(asan_kernel, ASAN_PROBE)
    assert "AddressSanitizer" not in res.stderr, _asan_report(res)
    assert res.returncode == 0 and "PROBE OK" in res.stdout, _asan_report(res)


@pytest.mark.parametrize("case", ["rk4_rows-short-table", "rk4_rows-tab_n-0",
                                  "step_height-short-table"])
def test_a_table_shorter_than_its_tab_n_is_refused_not_read_past_under_asan(asan_kernel,
                                                                            case):
    res = _run_asan(asan_kernel, ASAN_TABLE_PROBE, case)
    assert "AddressSanitizer" not in res.stderr, _asan_report(res)
    assert res.returncode == 0, _asan_report(res)


def test_the_asan_probe_catches_a_bounds_check_made_one_too_loose(asan_kernel, tmp_path):
    src = (ROOT / "wig_gym" / "physics" / "_kernel.c").read_text()
    broken, count = re.subn(r"< \(double\)ROWS_NZ\)", "<= (double)ROWS_NZ)", src)
    assert count >= 3, ("the noise-block bounds checks (`< (double)ROWS_NZ)`) of _kernel.c were "
                        "not found: update this mutation to the generated code")
    (tmp_path / "_kernel.c").write_text(broken)
    module = _build_asan(tmp_path / "_kernel.c", tmp_path)
    res = _run_asan(module, ASAN_PROBE)
    assert res.returncode != 0, _asan_report(res)
    assert "ERROR: AddressSanitizer: heap-buffer-overflow" in res.stderr, _asan_report(res)


# -- beyond the list: corrupt state, and WIG_GYM_PURE_PYTHON in a fresh process -------------

def test_a_corrupt_buffer_index_raises_the_same_value_error_in_every_env_backend():
    got = {}
    for field, v in (("noise_row", 1e6), ("noise_row", -1.0), ("noise_row", math.nan),
                     ("hist_pos", 0.5), ("hist_pos", 1e6), ("hist_pos", math.inf)):
        for be in BACKENDS:
            with backend(be):
                env, venv = WIGHeightEnv(), WIGHeightVectorEnv(2)
            env.reset(seed=0)
            venv.reset(seed=0)
            env.engine.state.s[env.engine.state_layout.index[field]] = v
            venv.engine.state.s[venv.engine.state_layout.index[field], 1] = v
            got[(field, v, be, "single")] = outcome(
                lambda e=env: e.step(np.zeros(2, np.float32))[0])
            got[(field, v, be, "vector")] = outcome(
                lambda e=venv: e.step(np.zeros((2, 2)))[0])
    want_single = ("ValueError", "env 0: a buffer index of the state is outside its buffer "
                   "(corrupt state)")
    want_vector = ("ValueError", want_single[1].replace("env 0", "env 1"))
    assert got == {k: want_single if k[3] == "single" else want_vector for k in got}


DIGEST_SRC = textwrap.dedent("""
    import math
    import numpy as np
    from wig_gym.envs.single import WIGFlareEnv
    from wig_gym.envs.vector import WIGThrustAltitudeVectorEnv
    from wig_gym.physics import X113, get_model

    def digest():
        m = get_model(X113)
        r = np.random.default_rng(0)
        y = np.array([1.0, 0.0, 0.05, 0.0, 0.03, 0.0]) + r.normal(0, 0.01, (4, 6))
        u = np.stack([r.uniform(0.2, 0.9, 4), r.uniform(-0.05, 0.05, 4)], axis=1)
        g = r.normal(0, 0.01, (4, 3)).astype(np.float32)
        out = {"batch": m.step_batch(y, u, 0.05, g, 2).tobytes().hex(),
               "scalar": [x.hex() for x in m.step_scalar(y[0], u[0], 0.05, g[0], 2)]}
        y[2, 0] = -1.0
        try:
            m.step_batch(y, u, 0.05, g)
        except ValueError as exc:
            out["error"] = str(exc)
        env = WIGFlareEnv()
        o, info = env.reset(seed=4)
        trace = [o.tobytes().hex()]
        for k in range(6):
            o, rew, te, tr, info = env.step(np.array([0.3, -0.1 * k], dtype=np.float32))
            trace.append([o.tobytes().hex(), rew.hex(), te, tr])
        out["single"] = trace
        venv = WIGThrustAltitudeVectorEnv(3)
        o, info = venv.reset(seed=4)
        trace = [o.tobytes().hex()]
        for k in range(6):
            o, rew, te, tr, info = venv.step(np.full((3, 1), 0.2 * k - 0.5, dtype=np.float32))
            trace.append([o.tobytes().hex(), rew.tobytes().hex(), te.tolist(), tr.tolist()])
        out["vector"] = trace
        return out
""")


def test_a_pure_python_process_gives_the_same_bits():
    code = DIGEST_SRC + textwrap.dedent("""
        import json
        from wig_gym.physics import STEP_BACKEND
        from wig_gym.envs.single import WIGHeightEnv
        assert STEP_BACKEND == "python" and not WIGHeightEnv().engine.compiled
        print(json.dumps(digest()))
    """)
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         env={**os.environ, "WIG_GYM_PURE_PYTHON": "1"}, cwd=ROOT,
                         timeout=120, check=False)
    assert res.returncode == 0, res.stderr[-4000:]
    pure = json.loads(res.stdout.strip().splitlines()[-1])
    ns: dict[str, Any] = {}
    exec(DIGEST_SRC, ns)  # our own source, shared with the subprocess
    for be in BACKENDS:
        with backend(be):
            assert ns["digest"]() == pure, be
    assert pure["error"] == "state of row 2: state v (speed) must be > 0"

