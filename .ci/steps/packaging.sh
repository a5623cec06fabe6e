#!/usr/bin/env bash
# Packaging check (issue 15): what a new user's install does, each in a fresh virtual
# environment (python -m venv, without --system-site-packages):
#   1. the train extra, editable, as the README says, then `python train.py --timesteps 2000`;
#   2. the base install, editable, then `python eval.py --controllers pid --quick`, and a
#      missing extra is named (train.py in the base install);
#   3. every other extra resolves (`pip install --dry-run --report`);
#   4. a non-editable `pip install .` (base): hyperparams/ is there as package data, no
#      top-level `agents` package is installed, `wig-eval` runs and `wig-train` names the
#      extra it needs (step 1 runs `wig-train --help` with the train extra).
# Run from anywhere: bash .ci/steps/packaging.sh (uses $PYTHON, default python3).
set -euo pipefail
cd "$(dirname "$0")/../.."
ROOT=$PWD
PY=${PYTHON:-python3}
WORK=$(mktemp -d "${TMPDIR:-/tmp}/wig-packaging.XXXXXX")
trap 'rm -rf "$WORK"' EXIT
export MPLBACKEND=Agg PIP_NO_INPUT=1 PIP_DISABLE_PIP_VERSION_CHECK=1
unset PYTHONPATH

step() { printf '\n== packaging: %s (%ss)\n' "$1" "$SECONDS"; }
fail() { printf 'packaging: FAILED: %s\n' "$1" >&2; exit 1; }
fresh_venv() {  # a bare venv: no system site-packages
  "$PY" -m venv "$WORK/$1"
  "$WORK/$1/bin/python" -c 'import sys; assert sys.prefix != sys.base_prefix' \
    || fail "$1 is not a venv"
  if "$WORK/$1/bin/python" -c 'import numpy' 2>/dev/null; then
    fail "$1 sees packages it did not install"
  fi
}

step "1. train extra (editable) + train.py --timesteps 2000"
fresh_venv train
"$WORK/train/bin/pip" install -q torch==2.13.0 -e ".[train]"
"$WORK/train/bin/python" train.py --timesteps 2000 --out "$WORK/runs"
# The editable install maps wig_gym.agents onto agents/ too (what the console scripts use).
(cd "$WORK" && "$WORK/train/bin/python" -c "
import wig_gym.agents.training as t
assert (t.HYPERPARAMS_DIR / 'ppo.yml').is_file(), t.HYPERPARAMS_DIR" \
  && "$WORK/train/bin/wig-train" --help >/dev/null) || fail "editable wig_gym.agents / wig-train"

step "2. base install (editable) + eval.py --controllers pid --quick"
fresh_venv base
"$WORK/base/bin/pip" install -q -e .
"$WORK/base/bin/python" eval.py --controllers pid --quick --out "$WORK/eval-quick"
test -s "$WORK/eval-quick/results.md" || fail "eval.py --quick wrote no results"
if "$WORK/base/bin/python" train.py --timesteps 10 --out "$WORK/no-train" 2>"$WORK/err"; then
  fail "train.py ran without the train extra"
fi
grep -q "'train' extra" "$WORK/err" || { cat "$WORK/err" >&2; fail "no message naming the extra"; }

step "3. the other extras resolve"
for extra in render zoo sweep stats dev docs; do
  pins=()
  [ "$extra" = zoo ] && pins=(torch==2.13.0)  # rl_zoo3 pulls SB3 and torch
  "$WORK/base/bin/pip" install -q --dry-run --report "$WORK/$extra.json" "${pins[@]}" \
    -e ".[$extra]" || fail "extra $extra does not resolve"
  "$WORK/base/bin/python" - "$WORK/$extra.json" "$extra" <<'PYEOF'
import json, sys
report = json.load(open(sys.argv[1]))
names = sorted(i["metadata"]["name"].lower() for i in report["install"])
print(f"  [{sys.argv[2]}] resolves: {len(names)} packages to install")
PYEOF
done

step "4. non-editable install: package data, no top-level agents, console scripts"
fresh_venv wheel
"$WORK/wheel/bin/pip" install -q "$ROOT"
cd "$WORK"  # away from the clone: only what was installed is importable
"$WORK/wheel/bin/python" - <<'PYEOF'
import importlib.util
from pathlib import Path

import wig_gym
import wig_gym.agents
import wig_gym.agents.controllers

assert "site-packages" in wig_gym.__file__, wig_gym.__file__
# agents/training.py (which needs the train extra) reads hyperparams/ beside its package.
hp = Path(wig_gym.agents.__file__).resolve().parent.parent / "hyperparams"
assert {"ppo.yml", "sac.yml", "td3.yml"} <= {f.name for f in hp.glob("*.yml")}, hp
assert importlib.util.find_spec("agents") is None, "a top-level agents package is installed"
print("  installed:", wig_gym.__file__, "; hyperparams:", hp)
PYEOF
"$WORK/wheel/bin/wig-eval" --controllers pid --quick --envs WIGHeight-v0 --no-progress \
  --out "$WORK/wig-eval" >/dev/null
test -s "$WORK/wig-eval/results.md" || fail "wig-eval wrote no results"
# wig-train needs the train extra, which this install lacks: a message naming it.
if "$WORK/wheel/bin/wig-train" --help >/dev/null 2>"$WORK/err"; then
  fail "wig-train ran without the train extra"
fi
grep -q "'train' extra" "$WORK/err" || { cat "$WORK/err" >&2; fail "no message naming the extra"; }
cd "$ROOT"

step "packaging checks passed"
