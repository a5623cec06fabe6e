"""eval.py's report: the committed docs/results.md is what the committed raw files make;
the statistics and verdicts on a tiny synthetic raw file; the stress rows played batched
equal single envs; the CI check of the classical rows."""

import difflib
import gzip
import sys
from pathlib import Path

import numpy as np
import pytest

from agents import report
from agents.evaluation import (
    COLUMNS,
    EPISODES_FILE,
    GUST,
    GUST_START_RANGE_S,
    PERTURBATION,
    build_controller,
    default_level,
    gust_for_seed,
    make_meta,
    plan,
    raw_columns,
    read_raw,
    run_jobs,
    run_row,
    seeds_for_level,
    task_rows,
    write_raw,
)
from agents.metrics import wilson_interval

ROOT = Path(__file__).resolve().parent.parent
RAW = ROOT / "results" / "eval"
DOC = ROOT / "docs" / "results.md"


# ----------------------------------------------------------------- the committed report
def test_the_committed_report_is_what_the_committed_raw_files_make():
    if not (RAW / EPISODES_FILE).is_file():
        pytest.skip("results/eval/ is not committed yet (make it with `python eval.py --out "
                    "results/eval`, then `python -m agents.report results/eval --out "
                    "docs/results.md`)")
    committed = DOC.read_text()
    figures = f"]({report.FIGURES_DIR}/" in committed
    rebuilt = report.render(report.Report.load(RAW), figures=figures)
    if rebuilt != committed:
        diff = "\n".join(list(difflib.unified_diff(committed.splitlines(), rebuilt.splitlines(),
                                                   "docs/results.md", "rebuilt",
                                                   lineterm=""))[:40])
        pytest.fail("docs/results.md is not what `python -m agents.report results/eval "
                    f"--out docs/results.md{'' if figures else ' --no-figures'}` makes:\n"
                    + diff)


# ----------------------------------------------------------------- a synthetic raw file
def _episode(env_id, ctrl, row, i, success, terminated=False, t_end=60.0, ret=100.0,
             cause="none", kind="rung", band=0):
    out = dict.fromkeys(raw_columns())
    out.update({
        "env_id": env_id, "controller": ctrl, "controller_kind": "classical", "row": row,
        "kind": kind, "gust_level": row if kind == "rung" else "light",
        "default_rung": int(row == "light" or kind != "rung"), "vehicle": "nominal",
        "episode": i, "seed": 1_000_000 + i, "surface_contact": int(cause == "surface_contact"),
        "terminated": int(terminated), "success": int(success), "steps": int(t_end * 10),
        "rms_height_error_m": 0.05, "mean_sq_action_change": 0.001, "target_c": 1.0,
        "returns": float(ret), "cost": 0.0, "end_cause": 1 if cause == "surface_contact" else 0,
        "min_clearance_m": 0.4, "end_cause_name": cause, "t_end_s": t_end, "band": band,
        "band_c": ["0.60-1.00", "1.00-1.40", "1.40-1.80"][band]})
    return out


def _synthetic(n=100):
    """WIGHeight-v0, rows "light" (the default) and "severe": at light `a` succeeds in 95 %
    and `b` in 50 % (intervals apart); at severe 60 % and 55 % (overlapping)."""
    env = "WIGHeight-v0"
    eps = []
    for ctrl, rates in (("a", {"light": 95, "severe": 60}), ("b", {"light": 50, "severe": 55})):
        for row in ("light", "severe"):
            for i in range(n):
                ok = i < rates[row]
                early = not ok and i % 2 == 0
                eps.append(_episode(env, ctrl, row, i, ok, terminated=early,
                                    t_end=(5.0 if i % 4 == 0 else 30.0) if early else 60.0,
                                    ret=float(i) if ctrl == "a" else float(n - i),
                                    cause="surface_contact" if early else "none",
                                    band=i % 3))
    return eps


@pytest.fixture
def tiny_raw(tmp_path):
    meta = {"command": "synthetic", "episodes_per_row": 100, "revision": "abc1234",
            "wig_gym_version": "0", "wall_time_s": 1.0, "seeds": "1_000_000 + i",
            "default_rungs": {"WIGHeight-v0": "light"}}
    write_raw(_synthetic(), tmp_path / "raw", meta)
    return tmp_path / "raw"


def test_the_raw_file_round_trips_exactly(tiny_raw, tmp_path):
    rows, meta = read_raw(tiny_raw)
    assert meta["command"] == "synthetic" and len(rows) == 400
    assert list(rows[0]) == list(raw_columns())
    write_raw(rows, tmp_path / "again", meta)
    a = gzip.decompress((tiny_raw / EPISODES_FILE).read_bytes())
    assert a == gzip.decompress((tmp_path / "again" / EPISODES_FILE).read_bytes())
    # Same rows, same bytes (the gzip header carries no time).
    assert (tiny_raw / EPISODES_FILE).read_bytes() == \
        (tmp_path / "again" / EPISODES_FILE).read_bytes()
    # Floats are stored to ten significant digits, and read back to those digits.
    x = {**rows[0], "returns": 0.1 + 0.2, "rms_height_error_m": 1 / 3}
    write_raw([x], tmp_path / "float", meta)
    back = read_raw(tmp_path / "float")[0][0]
    assert back["returns"] == 0.3 and back["rms_height_error_m"] == 0.3333333333


def test_the_report_numbers_on_the_tiny_file(tiny_raw):
    rep = report.Report.load(tiny_raw)
    s = rep.stats["WIGHeight-v0", "a", "light"]
    assert s["episodes"] == 100 and s["success"] == 0.95
    assert (s["success_ci_low"], s["success_ci_high"]) == wilson_interval(95, 100)
    # Wilson 95/100: [0.8882, 0.9785] (the formula; scipy's binomtest(95, 100).proportion_ci(
    # method="wilson") gives the same, tests/test_metrics.py).
    assert round(s["success_ci_low"], 4) == 0.8882 and round(s["success_ci_high"], 4) == 0.9785
    assert report.rate_ci(s, "success") == "95.0% [88.8, 97.8]"
    # Early ends: the failures with an even index (96, 98); 96 (a multiple of 4) at 5 s.
    assert s["early_end_count"] == 2 and s["early_end_warmup_count"] == 1
    assert s["early_end_after_count"] == 1
    assert s["early_end_causes"] == {"surface_contact": 2}
    b = rep.stats["WIGHeight-v0", "b", "light"]
    assert b["early_end_count"] == 25 and b["early_end_warmup_count"] == 12
    # CVaR10: a's returns are 0..99, the worst 10 average 4.5; b's are 100..1: 5.5.
    assert s["cvar10"] == 4.5 and b["cvar10"] == 5.5
    assert s["return"] == pytest.approx(49.5)
    assert rep.default_rung("WIGHeight-v0") == "light"
    assert rep.rows("WIGHeight-v0") == ["light", "severe"]


def test_the_verdicts():
    a = {"success": 0.95, "success_ci_low": 0.888, "success_ci_high": 0.978}
    b = {"success": 0.5, "success_ci_low": 0.404, "success_ci_high": 0.596}
    c = {"success": 0.9, "success_ci_low": 0.826, "success_ci_high": 0.945}
    won = report.verdict([("b", b), ("a", a)])
    assert won.startswith("**`a`**") and "above every other's" in won and "next `b`" in won
    tie = report.verdict([("a", a), ("b", b), ("c", c)])
    assert tie.startswith("no winner") and "`a`" in tie and "`c`" in tie
    assert "`b`" not in tie  # b's interval does not reach a's
    assert report.verdict([("a", a)]).startswith("only `a`")
    # Touching intervals overlap: no winner.
    d = {"success": 0.8, "success_ci_low": 0.7, "success_ci_high": 0.888}
    assert report.verdict([("a", a), ("d", d)]).startswith("no winner")


def test_the_rendered_report(tiny_raw, tmp_path):
    rep = report.Report.load(tiny_raw)
    text = report.render(rep)
    assert "* light (default): **`a`**, 95.0% [88.8, 97.8]: its interval lies above" in text
    assert "* severe: no winner: the intervals of `a` 60.0% [50.2, 69.1], `b` 55.0% " \
           "[45.2, 64.4] overlap." in text
    assert "| `b` | light (default) | 100 | 50.0% [40.4, 59.6] | 25.0% [17.5, 34.3] |" in text
    assert "surface_contact 25" in text and "img/results/success_WIGHeight-v0.png" in text
    assert report.FIGURES_DIR not in report.render(rep, figures=False)
    # The same files make the same text, and build() writes it and small figures.
    paths = report.build(tiny_raw, tmp_path / "out" / "results.md")
    assert paths[0].read_text() == text
    assert [p.name for p in paths[1:]] == ["success_WIGHeight-v0.png"]
    assert paths[1].stat().st_size < 20_000
    # The site reads the summary tables (docs/_scripts/gen_media.py): they parse there.
    sys.path.insert(0, str(ROOT / "docs" / "_scripts"))
    try:
        import gen_media
    finally:
        sys.path.remove(str(ROOT / "docs" / "_scripts"))
    parsed = gen_media.parse_results(paths[0])
    assert [(r.controller, r.level) for r in parsed] == [
        ("a", "light"), ("a", "severe"), ("b", "light"), ("b", "severe")]
    assert parsed[0].metrics["success"] == 0.95 and parsed[0].metrics["return"] == 49.5
    assert set(parsed[0].metrics) >= {k for k, _, _ in COLUMNS} - {"return_ci"}


def test_report_command_line(tiny_raw, tmp_path, capsys):
    out = tmp_path / "r.md"
    assert report.main([str(tiny_raw), "--out", str(out), "--no-figures"]) == 0
    assert out.read_text() == report.render(report.Report.load(tiny_raw), figures=False)
    with pytest.raises(SystemExit):
        report.main([str(tmp_path / "nothing")])


# ----------------------------------------------------------------- rows and rollouts
def test_the_rows_of_a_task():
    from wig_gym.envs.conditions import RUNGS

    rows = task_rows("WIGHeight-v0")
    default = default_level("WIGHeight-v0")
    k = len(RUNGS)
    assert [r.label for r in rows[:k]] == list(RUNGS)
    assert [r.default for r in rows[:k]] == [lv == default for lv in RUNGS]
    rows = rows[:4] + rows[k:]  # the stress rows follow the rungs
    assert [r.label for r in rows[4:]] == ["mu +10%", "mu -10%", "iy_over_c +10%",
                                           "iy_over_c -10%", "cm_alpha_scale +10%",
                                           "cm_alpha_scale -10%", "gust"]
    from wig_gym.physics import X113

    assert rows[4].params.mu == pytest.approx(X113.mu * (1 + PERTURBATION))
    assert rows[9].params.cm_alpha_scale == pytest.approx(X113.cm_alpha_scale * 0.9)
    assert all(r.gust_level == default and r.seed() == seeds_for_level(default, 1)[0]
               for r in rows[4:])
    assert [r.label for r in task_rows("WIGHeight-v0", ["none"])] == ["none"]


def test_gust_draws_are_per_episode_and_reproducible():
    gusts = [gust_for_seed(1_000_000 + i) for i in range(200)]
    assert gusts[3] == gust_for_seed(1_000_003)
    starts = [g["start_s"] for g in gusts]
    assert GUST_START_RANGE_S[0] <= min(starts) and max(starts) <= GUST_START_RANGE_S[1]
    assert len(set(starts)) == 200
    signs = [np.sign(g["amplitude_mps"]) for g in gusts]
    assert 70 < signs.count(1.0) < 130 and signs.count(-1.0) > 70
    assert all(abs(g["amplitude_mps"]) == GUST["amplitude_mps"] for g in gusts)


def test_stress_rows_played_batched_equal_single_envs():
    import gymnasium as gym

    from agents.rollout import run_episode

    env = gym.make("WIGHeight-v0")
    rows = {r.label: r for r in task_rows("WIGHeight-v0")}
    level = default_level("WIGHeight-v0")
    nominal = run_row(rows[level], "pid", build_controller("pid", env), 3)
    for label in ("gust", "iy_over_c -10%"):
        spec = rows[label]
        got = run_row(spec, "pid", build_controller("pid", env), 3)
        single = gym.make("WIGHeight-v0", params=spec.params)
        for r in got:
            opts = {"gust_level": level}
            if spec.gust:
                opts["gust"] = gust_for_seed(r["seed"])
                assert (r["gust_start_s"], r["gust_amplitude_mps"]) == \
                    (opts["gust"]["start_s"], opts["gust"]["amplitude_mps"])
            tr = run_episode(single, build_controller("pid", env), r["seed"], options=opts)
            assert r["returns"] == sum(tr.rewards.tolist(), 0.0)  # the same summation order
            assert r["steps"] == len(tr.t) and bool(r["success"]) == tr.success
        assert [r["returns"] for r in got] != [r["returns"] for r in nominal]


def test_check_reproduces_the_classical_rows_and_catches_a_change(tmp_path):
    env = "WIGThrustAltitude-v0"
    jobs = plan([env], ["pid_throttle", "open_loop"], ["none"], stress=False)
    jobs += [j for j in plan([env], ["pid_throttle"], stress=True) if j.spec.label == "gust"]
    rows = run_jobs(jobs, 3)
    write_raw(rows, tmp_path, make_meta([env], 3, jobs, 0.0, "test"))
    assert report.check(tmp_path) == []
    assert report.main(["check", str(tmp_path), "--no-progress"]) == 0
    assert rows[1]["controller"] == "open_loop" and rows[1]["episode"] == 1
    rows[1]["returns"] = rows[1]["returns"] * (1 + 1e-9)  # the file keeps ten digits
    write_raw(rows, tmp_path, make_meta([env], 3, jobs, 0.0, "test"))
    problems = report.check(tmp_path)
    assert len(problems) == 1 and "open_loop none" in problems[0]
    assert "episode 1 returns" in problems[0]
    assert report.main(["check", str(tmp_path), "--no-progress"]) == 1
