"""``train.py sweep --address``: a sweep against an existing Ray cluster.

A Ray head node is started with ``ray start --head`` (its own process session, its own
short temp dir, loopback only), a one-trial sweep is run against it through
``train.py sweep --address 127.0.0.1:<port>`` in a subprocess (exactly what a user runs),
and the Ray worker that runs the trial is killed (``SIGKILL``) once the trial has written
its first checkpoint. Tune must retry the trial (``max_failures``) and the retry must
resume from the run folder's checkpoint, not start again from step 0.

Processes are found through ``/proc`` (Linux). The head node is stopped by process id
(its ``ray start --block`` process, then anything left in its process session), not with
``ray stop --force``, which would kill every Ray process on the machine, other users'
included.
"""

import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest
import yaml

from agents.sweep import load_sweep_config, run_config_for, trial_complete

ROOT = Path(__file__).resolve().parent.parent
TIMESTEPS = 8192  # 16 PPO rollouts of 2 envs x 256 steps; a checkpoint after each
#: Ray replaces 127.0.0.1 by the host's outward address unless it runs in its one-machine
#: mode (the default on Windows and macOS); this keeps the head node, the trial workers
#: and the driver on the loopback interface.
RAY_ENV = {"RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER": "0", "RAY_USAGE_STATS_ENABLED": "0"}


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _stat(pid: int) -> list[str]:
    """The fields of ``/proc/<pid>/stat`` after the command name (``[0]`` is the state,
    ``[1]`` the parent, ``[3]`` the session id); empty if the process is gone."""
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except (OSError, IndexError):
        return []


def _cmdline(pid: int) -> str:
    try:
        return Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").decode(
            errors="replace").strip()
    except OSError:
        return ""


def _session_pids(sid: int) -> list[int]:
    """Live processes in session ``sid`` (everything ``ray start`` and its raylet spawn)."""
    out = []
    for name in os.listdir("/proc"):
        if name.isdigit() and int(name) != sid:
            st = _stat(int(name))
            if len(st) > 3 and int(st[3]) == sid and st[0] != "Z":
                out.append(int(name))
    return out


def _trial_workers(sid: int, trial_name: str) -> list[int]:
    """The Ray workers of session ``sid`` running Tune's function trainable for
    ``trial_name``: process title ``ray::ImplicitFunc...``, working directory Tune's
    per-trial folder (``.../working_dirs/<trial_name>``)."""
    out = []
    for pid in _session_pids(sid):
        if not _cmdline(pid).startswith("ray::ImplicitFunc"):
            continue
        try:
            cwd = Path(os.readlink(f"/proc/{pid}/cwd"))
        except OSError:
            continue
        if cwd.name == trial_name:
            out.append(pid)
    return out


def _kill(pids: list[int]) -> None:
    for pid in pids:
        try:
            os.kill(pid, signal.SIGKILL)
        except ProcessLookupError:
            pass


@pytest.fixture
def ray_head(tmp_path):
    """``127.0.0.1:<port>`` of a fresh one-node Ray cluster with 2 CPUs; always stopped."""
    ray_cli = shutil.which("ray")
    if ray_cli is None:
        pytest.skip("the `ray` CLI is not installed (pip install -e '.[sweep]')")
    # Ray's socket paths (<temp>/session_<date>_<pid>/sockets/plasma_store) must fit in
    # 107 bytes, too long under pytest's tmp_path; a short folder directly in /tmp.
    temp_dir = tempfile.mkdtemp(prefix="ray", dir="/tmp")
    port = _free_port()
    log_path = tmp_path / "ray_start.log"
    cmd = [ray_cli, "start", "--head", "--block", "--node-ip-address=127.0.0.1",
           f"--port={port}", "--num-cpus=2", "--include-dashboard=false",
           "--disable-usage-stats", f"--temp-dir={temp_dir}",
           "--object-store-memory=100000000",
           # Fixed defaults (10001, 8265, 52365) could clash with another Ray on the host.
           f"--ray-client-server-port={_free_port()}", f"--dashboard-port={_free_port()}",
           f"--dashboard-agent-listen-port={_free_port()}"]
    with open(log_path, "w") as log:
        head = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, cwd=tmp_path,
                                env={**os.environ, **RAY_ENV}, start_new_session=True)
    try:
        deadline = time.monotonic() + 90
        while "Ray runtime started" not in log_path.read_text():
            if head.poll() is not None or time.monotonic() > deadline:
                pytest.fail(f"ray start failed (rc {head.poll()}):\n{log_path.read_text()}")
            time.sleep(0.2)
        yield {"address": f"127.0.0.1:{port}", "sid": head.pid, "temp_dir": temp_dir}
    finally:
        # ray start --block stops its processes on SIGTERM; then SIGKILL whatever is
        # left in its session (by pid: nothing outside this head node is touched).
        if head.poll() is None:
            head.terminate()
            try:
                head.wait(timeout=20)
            except subprocess.TimeoutExpired:
                head.kill()
                head.wait(timeout=10)
        deadline = time.monotonic() + 10
        while (left := _session_pids(head.pid)) and time.monotonic() < deadline:
            _kill(left)
            time.sleep(0.2)
        shutil.rmtree(temp_dir, ignore_errors=True)
        assert not _session_pids(head.pid), "Ray processes of the test's head node survived"


def _write_cfg(tmp_path: Path) -> Path:
    cfg = {"name": "cluster", "tasks": ["WIGHeight-v0"], "algos": ["ppo"], "seeds": [0],
           "budget": {"timesteps": TIMESTEPS}, "n_envs": 2, "vec_env": "native",
           "checkpoint_freq": 512, "eval_freq": 100_000, "n_eval_episodes": 1,
           "num_cpus": 2, "cpus_per_trial": 1, "max_failures": 1}
    p = tmp_path / "cluster.yml"
    p.write_text(yaml.safe_dump(cfg))
    return p


def test_sweep_on_external_cluster_resumes_a_killed_trial(tmp_path, ray_head):
    cfg_path = _write_cfg(tmp_path)
    store = tmp_path / "store"
    (trial,) = load_sweep_config(cfg_path, store).trials()
    run_dir = run_config_for(trial).run_dir
    latest = run_dir / "checkpoints" / "latest.json"
    trial_name = f"{trial['task']}_{trial['algo']}_{trial['variant']}_seed{trial['seed']}"
    log_path = tmp_path / "sweep.log"
    with open(log_path, "w") as log:
        driver = subprocess.Popen(
            [sys.executable, "train.py", "sweep", "--config", str(cfg_path), "--storage",
             str(store), "--address", ray_head["address"], "--verbose", "1"],
            cwd=ROOT, stdout=log, stderr=subprocess.STDOUT, env={**os.environ, **RAY_ENV},
            start_new_session=True)
    try:
        # Wait for the first checkpoint on disk, then kill the trial's worker.
        deadline = time.monotonic() + 120
        while not latest.is_file():
            if driver.poll() is not None or time.monotonic() > deadline:
                pytest.fail(f"no checkpoint (driver rc {driver.poll()}):\n"
                            f"{log_path.read_text()}")
            time.sleep(0.05)
        steps_at_kill = json.loads(latest.read_text())["steps"]
        workers: list[int] = []
        while not workers and time.monotonic() < deadline:
            workers = _trial_workers(ray_head["sid"], trial_name)
            time.sleep(0.05)
        assert len(workers) == 1, f"trial workers {workers}:\n{log_path.read_text()}"
        assert not (run_dir / "final.json").exists(), "the trial finished before the kill"
        assert 0 < steps_at_kill < TIMESTEPS
        _kill(workers)
        rc = driver.wait(timeout=150)
    finally:
        if driver.poll() is None:
            os.killpg(driver.pid, signal.SIGKILL)
            driver.wait(timeout=10)
    out = log_path.read_text()
    assert rc == 0, out
    # Tune saw the failure (its error file) and the retry ran in another worker.
    (tune_trial,) = store.glob(f"tune/*/{trial_name}")
    assert (tune_trial / "error.txt").is_file(), out
    result = json.loads((tune_trial / "result.json").read_text().splitlines()[-1])
    assert result["pid"] != workers[0]
    # The retry resumed from a checkpoint at least as new as the one seen before the kill
    # (a later one may have been written in between), not from step 0 ...
    info = json.loads((run_dir / "train_info.json").read_text())
    resumed = info["resumed_from_steps"]
    assert resumed is not None and steps_at_kill <= resumed < TIMESTEPS, info
    assert result["resumed"] == 1 and result["resumed_from_steps"] == resumed
    assert info["steps_this_process"] == TIMESTEPS - resumed
    # ... and finished the whole budget: the trial is complete and counts no error.
    assert info["timesteps"] == info["num_timesteps"] == TIMESTEPS
    assert trial_complete(trial)
    assert json.loads((latest).read_text())["steps"] == TIMESTEPS
    summary = json.loads((store / "sweep_summary.json").read_text())
    assert summary["ran"] == 1 and summary["errors"] == 0
