"""Record the transition fixture: per-step digests of every env id x gust level.

The fixture pins the envs' observable behaviour bit for bit (observation, reward,
terminated, truncated and the info entries present when it was recorded), for the single
env and the native vector env (N = 4, next-step autoreset), 3 seeds x 700 steps of
pre-drawn actions. ``tests/test_transition_fixture.py`` replays it in every step backend
and prints the first differing step.

It uses only the public Gymnasium API, so the same script records the fixture on any
revision. Re-record (``python tools/record_transition_fixture.py``) only in a commit of
its own that changes dynamics, tasks or defaults on purpose, and say why there.

Recorded at 95cab3c (wig-gym 0.1.0), before "One transition, written once"; re-recorded at
831dacd (wig-gym 0.2.0) for the free-air drag fix, which changes every episode slightly
(the wind and the sea, added at 4ec39cb, replayed the 95cab3c fixture unchanged in calm
air over a flat sea). Re-recorded for wig-gym 0.3.0 at 0a37351 (every reward changes,
info gains cost and end_cause; the dynamics do not) and at 6d69643 (the sea's generator
is seeded through a SeedSequence, so seas with turbulence off are independent between
episodes: every sea episode changes, calm ones do not).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import pathlib
import subprocess
import sys

import gymnasium as gym
import numpy as np

import wig_gym

IDS = ("WIGHeight-v0", "WIGFlare-v0", "WIGThrustAltitude-v0")
LEVELS = ("none", "light", "moderate", "severe")
SEEDS = (0, 1, 2)
STEPS = 700
N_VEC = 4
OUT = pathlib.Path(__file__).resolve().parents[1] / "tests" / "fixtures" / "transition.npz"
#: The conditions of each group of cases. ``mil``: MIL-F-8785C turbulence at the level, calm
#: air, a flat sea (what every level meant before wig-gym 0.2: these digests are those of
#: 831dacd); ``ladder``: the level's rung of the ladder of conditions (wind, sea, marine
#: turbulence), the envs' defaults since 0.2.0, seed 0 of each level but "none".
GROUPS: dict[str, dict] = {
    "mil": {"turbulence_model": "mil-f-8785c", "wind_speed_mps": 0.0,
            "significant_wave_height_m": 0.0},
    "ladder": {},
}
LADDER_LEVELS = ("light", "moderate", "severe")
LADDER_SEEDS = (0,)


def cases() -> list[tuple[str, str, str, int]]:
    """``(group, env id, level, seed)`` of every recorded case."""
    out = [("mil", e, lv, s) for e in IDS for lv in LEVELS for s in SEEDS]
    out += [("ladder", e, lv, s) for e in IDS for lv in LADDER_LEVELS for s in LADDER_SEEDS]
    return out


def case_name(kind: str, group: str, env_id: str, level: str, seed: int) -> str:
    """The fixture's key of a case (the ``mil`` group keeps its earlier names)."""
    base = f"{kind}/{env_id}/{level}/{seed}"
    return base if group == "mil" else f"{group}/{base}"


def digest(*parts: bytes) -> int:
    h = hashlib.blake2b(digest_size=4)
    for p in parts:
        h.update(p)
    return int.from_bytes(h.digest(), "little")


def info_bytes(info: dict, keys: list[str], row: int | None = None) -> bytes:
    out = []
    for k in keys:
        v = info[k] if row is None else np.asarray(info[k])[row]
        out.append(np.asarray(v, dtype=np.float64).tobytes())
    return b"".join(out)


def actions(env_id: str, seed: int, shape: tuple[int, ...], base: np.ndarray) -> np.ndarray:
    """Pre-drawn actions: seed 0 uniform in [-1.2, 1.2] (saturating, short episodes);
    seeds 1 and 2 a small random walk around the first reset's applied action (long
    episodes, truncation and the turbulence's later noise blocks)."""
    rng = np.random.default_rng(10_000 + 100 * IDS.index(env_id) + seed)
    if seed == 0:
        return rng.uniform(-1.2, 1.2, (STEPS, *shape)).astype(np.float32)
    walk = np.cumsum(rng.normal(0.0, 0.004, (STEPS, *shape)), axis=0)
    return (base + walk).astype(np.float32)


def record_single(env_id: str, level: str, seed: int, acts_for,
                  keys: list[str] | None = None, **kw) -> tuple[np.ndarray, list]:
    """Digest rows of one single-env run; ``keys`` the info entries to digest (default:
    all those present at the first reset), ``kw`` the env's condition keywords. Returns
    the rows and the keys present."""
    env = gym.make(env_id, gust_level=level, **kw)
    obs, info = env.reset(seed=seed)
    present = sorted(info)
    keys = present if keys is None else keys
    adim = env.action_space.shape[0]
    acts = acts_for(np.asarray(obs[8:8 + adim], dtype=np.float64))
    rows = [(digest(obs.tobytes()), 0, digest(info_bytes(info, keys)))]
    for t in range(STEPS):
        obs, r, term, trunc, info = env.step(acts[t])
        rows.append((digest(obs.tobytes()),
                     digest(np.float64(r).tobytes(), bytes([bool(term), bool(trunc)])),
                     digest(info_bytes(info, keys))))
        if term or trunc:
            obs, info = env.reset()
            rows.append((digest(obs.tobytes()), 0, digest(info_bytes(info, keys))))
    return np.array(rows, dtype=np.uint32), present


def record_vector(env_id: str, level: str, seed: int, acts_for,
                  keys: list[str] | None = None, **kw) -> tuple[np.ndarray, list]:
    """:func:`record_single` for the native vector env (N = 4, next-step autoreset)."""
    venv = gym.make_vec(env_id, num_envs=N_VEC, vectorization_mode="vector_entry_point",
                        gust_level=level, **kw)
    obs, info = venv.reset(seed=seed)
    present = sorted(k for k in info if not k.startswith("_"))
    keys = present if keys is None else keys
    adim = venv.single_action_space.shape[0]
    acts = acts_for(np.asarray(obs[:, 8:8 + adim], dtype=np.float64))
    rows = [(digest(obs.tobytes()), 0, digest(info_bytes(info, keys)))]
    for t in range(STEPS):
        obs, r, term, trunc, info = venv.step(acts[t])
        rows.append((digest(obs.tobytes()),
                     digest(np.asarray(r, np.float64).tobytes(),
                            np.asarray(term, bool).tobytes(), np.asarray(trunc, bool).tobytes()),
                     digest(info_bytes(info, keys))))
    return np.array(rows, dtype=np.uint32), present


#: Where each group's digests were recorded (kept when a re-recording leaves them equal).
REVISIONS = {"mil": "831dacd"}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=pathlib.Path, default=OUT)
    args = ap.parse_args()
    arrays: dict[str, np.ndarray] = {}
    keys: dict[str, list[str]] = {}
    for group, env_id, level, seed in cases():
        for kind, record in (("single", record_single), ("vector", record_vector)):
            name = case_name(kind, group, env_id, level, seed)
            arrays[name], keys[name] = record(
                env_id, level, seed,
                lambda base, e=env_id, s=seed: actions(e, s, base.shape, base),
                **GROUPS[group])
    rev = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True,
                         text=True, cwd=OUT.parent).stdout.strip()
    meta = {"revision": rev, "version": wig_gym.__version__, "steps": STEPS,
            "seeds": SEEDS, "levels": LEVELS, "ids": IDS, "n_vec": N_VEC, "keys": keys,
            "groups": GROUPS, "revisions": REVISIONS,
            "step_backend": wig_gym.physics.STEP_BACKEND}
    args.out.parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(args.out, meta=np.array(json.dumps(meta)), **arrays)
    print(f"wrote {args.out} ({args.out.stat().st_size / 1024:.0f} KiB) at {rev}",
          file=sys.stderr)


if __name__ == "__main__":
    main()
