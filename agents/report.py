"""The evaluation report, built from the raw per-episode files of ``eval.py`` only.

    python -m agents.report RAW_DIR [--out FILE] [--no-figures]   # the Markdown report
    python -m agents.report check RAW_DIR [--envs ...]            # rerun the classical rows

``RAW_DIR`` holds ``episodes.csv.gz`` and ``meta.json`` (:func:`agents.evaluation.write_raw`;
the committed run is ``results/eval/``). The report (default ``RAW_DIR/results.md``;
``docs/results.md`` for the site) is a function of those two files: every number is
computed from the episodes (:func:`agents.metrics.row_stats`), every verdict sentence is
generated (:func:`verdict`), and ``tests/test_eval_report.py`` checks that the committed
``docs/results.md`` is what this module makes from the committed ``results/eval/``. The
figures (small PNGs, ``img/results/`` beside the report) are optional (``--no-figures``).

``check`` reruns the classical controllers' rows of a raw folder (not the RL policies',
whose floats depend on torch's kernels) with the same batched rollouts, and exits 1 unless
every per-episode cell equals the committed one exactly (the envs and controllers are
deterministic): the CI step that keeps the committed results honest.

Verdicts: per task and row, the controller with the highest success rate is named the
winner only where its Wilson 95 % interval lies entirely above every other controller's
(its lower bound above their upper bounds); otherwise the report names the controllers
whose intervals overlap the best one's ("no winner").
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

from .evaluation import (
    COLUMNS,
    EPISODES_FILE,
    LEVELS,
    META_FILE,
    Job,
    Result,
    format_rows,
    read_raw,
    run_jobs,
    summary_table,
    task_rows,
)
from .metrics import CVAR_ALPHA, WARMUP_S, row_stats

#: Where the figures go, relative to the report's folder (and how the report links them).
FIGURES_DIR = "img/results"

Key = tuple[str, str, str]  # (env_id, controller, row)


ROOT = Path(__file__).resolve().parents[1]


def _shown(path: Path) -> str:
    try:
        return path.resolve().relative_to(ROOT).as_posix()
    except ValueError:
        return path.as_posix()


# ----------------------------------------------------------------------- grouping
def group(episodes: Iterable[dict[str, Any]]) -> dict[Key, list[dict[str, Any]]]:
    """The episodes by (env_id, controller, row), in the file's order."""
    out: dict[Key, list[dict[str, Any]]] = {}
    for e in episodes:
        out.setdefault((e["env_id"], e["controller"], e["row"]), []).append(e)
    return out


def _ordered(values: Iterable[str]) -> list[str]:
    return list(dict.fromkeys(values))


class Report:
    """The statistics of a raw folder: ``stats[(env, controller, row)]`` from
    :func:`agents.metrics.row_stats`, and the order of tasks, controllers and rows."""

    def __init__(self, episodes: list[dict[str, Any]], meta: dict[str, Any]) -> None:
        if not episodes:
            raise ValueError("the raw file holds no episodes")
        self.meta = meta
        self.groups = group(episodes)
        self.stats = {k: row_stats(v) for k, v in self.groups.items()}
        self.env_ids = _ordered(k[0] for k in self.groups)
        self.first = {k: v[0] for k, v in self.groups.items()}
        #: The raw folder as the report names it (relative to the repository if inside).
        self.source = "results/eval"

    @classmethod
    def load(cls, raw_dir: Path) -> Report:
        """Read ``raw_dir`` (:func:`agents.evaluation.read_raw`)."""
        episodes, meta = read_raw(raw_dir)
        rep = cls(episodes, meta)
        rep.source = _shown(Path(raw_dir))
        return rep

    def controllers(self, env_id: str) -> list[str]:
        """The env's controllers, in the file's order."""
        return _ordered(k[1] for k in self.groups if k[0] == env_id)

    def rows(self, env_id: str, kinds: Sequence[str] | None = None) -> list[str]:
        """The env's row labels (rungs in ladder order first), of ``kinds`` if given."""
        labels = _ordered(k[2] for k in self.groups if k[0] == env_id
                          and (kinds is None or self.first[k]["kind"] in kinds))
        rung = [lv for lv in LEVELS if lv in labels]
        return rung + [lab for lab in labels if lab not in rung]

    def default_rung(self, env_id: str) -> str | None:
        """The env's default rung (from the rows marked ``default_rung``)."""
        for k, e in self.first.items():
            if k[0] == env_id and e["kind"] == "rung" and e["default_rung"]:
                return k[2]
        return (self.meta.get("default_rungs") or {}).get(env_id)

    def row_label(self, env_id: str, row: str) -> str:
        """``row``, with ``(default)`` for the default rung."""
        return f"{row} (default)" if row == self.default_rung(env_id) else row


# ----------------------------------------------------------------------- formatting
def pct(x: float) -> str:
    """A share as ``"12.3%"``."""
    return f"{100 * x:.1f}%"


def rate_ci(s: dict[str, Any], key: str) -> str:
    """``"12.3% [9.0, 16.6]"``: a rate with its Wilson 95 % interval in percent."""
    return f"{pct(s[key])} [{100 * s[key + '_ci_low']:.1f}, {100 * s[key + '_ci_high']:.1f}]"


def mean_ci_text(s: dict[str, Any]) -> str:
    """``"512.3 [510.1, 514.4]"``: the mean return with its t interval."""
    return f"{s['return']:.1f} [{s['return_ci_low']:.1f}, {s['return_ci_high']:.1f}]"


def causes_text(s: dict[str, Any]) -> str:
    """The early ends by cause, ``"surface_contact 12, too_high 3"``, or ``-``."""
    c = s["early_end_causes"]
    return ", ".join(f"{k} {v}" for k, v in c.items()) if c else "-"


def _table(header: Sequence[str], rows: Iterable[Sequence[str]]) -> list[str]:
    return ["| " + " | ".join(header) + " |", "|" + "---|" * len(header),
            *("| " + " | ".join(r) + " |" for r in rows)]


# ----------------------------------------------------------------------- verdicts
def verdict(entries: Sequence[tuple[str, dict[str, Any]]], key: str = "success") -> str:
    """The verdict sentence on one (task, row) by the rate ``key``: ``entries`` are
    ``(controller, stats)``. The best point estimate wins only where its Wilson interval
    lies entirely above every other's; otherwise the controllers whose intervals overlap
    the best's are named and there is no winner."""
    if not entries:
        raise ValueError("no controllers to compare")
    order = sorted(range(len(entries)), key=lambda i: (-entries[i][1][key], i))
    ranked = [entries[i] for i in order]
    best, bs = ranked[0]
    lo = bs[f"{key}_ci_low"]
    if len(ranked) == 1:
        return f"only `{best}` was evaluated: {rate_ci(bs, key)}."
    others = ranked[1:]
    if all(lo > s[f"{key}_ci_high"] for _, s in others):
        nxt, ns = others[0]
        return (f"**`{best}`**, {rate_ci(bs, key)}: its interval lies above every other's "
                f"(next `{nxt}`, {rate_ci(ns, key)}).")
    overlap = [(n, s) for n, s in ranked if s[f"{key}_ci_high"] >= lo]
    names = ", ".join(f"`{n}` {rate_ci(s, key)}" for n, s in overlap)
    return f"no winner: the intervals of {names} overlap."


# ----------------------------------------------------------------------- the report
def _stats_row(rep: Report, env_id: str, ctrl: str, row: str, label: str) -> list[str]:
    s = rep.stats[env_id, ctrl, row]
    return [f"`{ctrl}`", label, str(s["episodes"]), rate_ci(s, "success"),
            rate_ci(s, "early_end"), rate_ci(s, "surface_contact"), mean_ci_text(s),
            f"{s['cvar10']:.1f}", f"{s['cost']:.2f}", f"{s['rms_height_error_m']:.3f}"]


_STATS_HEADER = ["controller", "{what}", "n", "success [95% CI]", "early ends [95% CI]",
                 "contacts [95% CI]", "return [95% CI]", "CVaR10", "cost", "RMS h err (m)"]


def _header(what: str) -> list[str]:
    return [h.format(what=what) for h in _STATS_HEADER]


def _band_rows(rep: Report, env_id: str, row: str) -> list[list[str]]:
    out = []
    for ctrl in rep.controllers(env_id):
        eps = rep.groups.get((env_id, ctrl, row))
        if not eps:
            continue
        bands: dict[int, list[dict[str, Any]]] = {}
        for e in eps:
            bands.setdefault(int(e["band"]), []).append(e)
        for b in sorted(bands):
            s = row_stats(bands[b])
            out.append([f"`{ctrl}`", bands[b][0]["band_c"], str(s["episodes"]),
                        rate_ci(s, "success"), rate_ci(s, "early_end")])
    return out


def _section(rep: Report, env_id: str) -> list[str]:
    default = rep.default_rung(env_id)
    ctrls = rep.controllers(env_id)
    rungs = rep.rows(env_id, ("rung",))
    stress = rep.rows(env_id, ("vehicle", "gust"))
    out = [f"## {env_id}: results", ""]
    if default is not None:
        out += [f"Default rung: `{default}`.", ""]
    out += ["### Verdicts by success rate", ""]
    for row in rep.rows(env_id):
        entries = [(c, rep.stats[env_id, c, row]) for c in ctrls
                   if (env_id, c, row) in rep.stats]
        out.append(f"* {rep.row_label(env_id, row)}: {verdict(entries)}")
    out += ["", "### The conditions ladder", ""]
    out += _table(_header("rung"), [_stats_row(rep, env_id, c, r, rep.row_label(env_id, r))
                                    for r in rungs for c in ctrls
                                    if (env_id, c, r) in rep.stats])
    if stress:
        out += ["", f"### Perturbed vehicles and discrete gusts (at `{default}`)", ""]
        rows = ([default] if default in rungs else []) + stress
        out += _table(_header("row"), [_stats_row(rep, env_id, c, r, rep.row_label(env_id, r))
                                       for r in rows for c in ctrls
                                       if (env_id, c, r) in rep.stats])
    out += ["", f"### Early ends: by cause, and within the first {WARMUP_S:g} s or after", ""]
    body = []
    for r in rep.rows(env_id):
        for c in ctrls:
            s = rep.stats.get((env_id, c, r))
            if s is None:
                continue
            body.append([f"`{c}`", rep.row_label(env_id, r), str(s["early_end_count"]),
                         rate_ci(s, "early_end_warmup"), rate_ci(s, "early_end_after"),
                         causes_text(s)])
    out += _table(["controller", "row", "early ends", f"within {WARMUP_S:g} s [95% CI]",
                   f"after {WARMUP_S:g} s [95% CI]", "by cause"], body)
    if default is not None and default in rungs:
        out += ["", f"### By commanded height (at `{default}`)", ""]
        out += _table(["controller", "band (c)", "n", "success [95% CI]",
                       "early ends [95% CI]"], _band_rows(rep, env_id, default))
    return [*out, ""]


def _intro(rep: Report) -> list[str]:
    m = rep.meta
    n = m.get("episodes_per_row")
    gust = m.get("gust") or {}
    pert = m.get("perturbation") or {}
    lines = [
        "# Results",
        "",
        "<!-- Generated by `python -m agents.report` from the raw files "
        f"(`{EPISODES_FILE}`, `{META_FILE}`); do not edit. -->",
        "",
        f"Every controller and shipped policy on the fixed test set, {n} seeded episodes "
        "per row, flown in batches (`agents.batch_rollout.run_batch`), from the raw "
        f"per-episode files in `{rep.source}/` (made by `{m.get('command')}` at revision "
        f"{m.get('revision')}, wig-gym {m.get('wig_gym_version')}, "
        f"{m.get('wall_time_s', 0):.0f} s; [evaluation](evaluation.md)).",
        "",
        f"Seeds: {m.get('seeds')}. Rows: each rung of the conditions ladder "
        "([conditions](conditions.md)); at the task's default rung also the vehicle with "
        f"{', '.join(f'`{f}`' for f in pert.get('fields', []))} each "
        f"{100 * pert.get('relative', 0):g} % up and down (one at a time; the controllers "
        "designed on the nominal vehicle) and a discrete "
        f"{gust.get('kind')} {gust.get('component')} gust of "
        f"{gust.get('amplitude_mps')} m/s, half width {gust.get('half_width_m')} m, at an "
        f"unannounced time uniform in {gust.get('start_s_range')} s and of random sign.",
        "",
        "Statistics: rates with Wilson score 95 % intervals; the mean return with a "
        f"Student t 95 % interval; CVaR10 the mean return of the worst "
        f"{100 * CVAR_ALPHA:g} % of the episodes; cost the mean of the episode's summed "
        "`info[\"cost\"]`; early ends by cause (`wig_gym.envs.END_CAUSES`) and within the "
        f"first {WARMUP_S:g} s (the warm-up) or after. A controller is named best on a row "
        "only where its success interval lies entirely above every other's.",
        "",
    ]
    return lines


def _figure_lines(rep: Report) -> list[str]:
    out = []
    for env_id in rep.env_ids:
        out += [f"![Success rates on {env_id} per rung, with Wilson 95 % intervals]"
                f"({FIGURES_DIR}/success_{env_id}.png)", ""]
    return out


def _summary(rep: Report) -> list[str]:
    out = ["## Summary tables", "",
           "One row per controller and rung (the columns are defined in the "
           "[glossary](glossary.md); 95% CI: the mean return's).", ""]
    for env_id in rep.env_ids:
        results = [Result(env_id, c, r, rep.stats[env_id, c, r])
                   for c in rep.controllers(env_id) for r in rep.rows(env_id, ("rung",))
                   if (env_id, c, r) in rep.stats]
        out += [*summary_table(env_id, results), ""]
    return out


def render(rep: Report, figures: bool = True) -> str:
    """The report's Markdown. The per-task sections come first; the summary tables (the
    ``### <env_id>`` tables of :data:`agents.evaluation.COLUMNS` that the site reads) come
    last, so that no other table follows an env heading."""
    lines = _intro(rep)
    if figures:
        lines += _figure_lines(rep)
    for env_id in rep.env_ids:
        lines += _section(rep, env_id)
    lines += _summary(rep)
    return "\n".join(lines).rstrip("\n") + "\n"


def write_figures(rep: Report, out_dir: Path) -> list[Path]:
    """One small PNG per task (``success_<env_id>.png``): the success rate per rung and
    controller with its Wilson interval."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out_dir.mkdir(parents=True, exist_ok=True)
    paths = []
    for env_id in rep.env_ids:
        rungs = rep.rows(env_id, ("rung",))
        ctrls = rep.controllers(env_id)
        fig, ax = plt.subplots(figsize=(4.2, 2.4), constrained_layout=True)
        width = 0.8 / max(len(ctrls), 1)
        for j, c in enumerate(ctrls):
            xs, ys, lo, hi = [], [], [], []
            for i, r in enumerate(rungs):
                s = rep.stats.get((env_id, c, r))
                if s is None:
                    continue
                xs.append(i + (j - (len(ctrls) - 1) / 2) * width)
                ys.append(s["success"])
                lo.append(s["success"] - s["success_ci_low"])
                hi.append(s["success_ci_high"] - s["success"])
            ax.errorbar(xs, ys, yerr=[lo, hi], fmt="o", ms=3, capsize=2, lw=1, label=c)
        ax.set_xticks(range(len(rungs)), [rep.row_label(env_id, r) for r in rungs], fontsize=7)
        ax.set_ylim(-0.05, 1.05)
        ax.set_ylabel("success", fontsize=7)
        ax.tick_params(labelsize=7)
        ax.set_title(env_id, fontsize=8)
        ax.legend(fontsize=6, ncol=min(len(ctrls), 5), loc="lower left")
        p = out_dir / f"success_{env_id}.png"
        fig.savefig(p, dpi=72, metadata={"Software": None})
        plt.close(fig)
        paths.append(p)
    return paths


def build(raw_dir: Path, out: Path | None = None, figures: bool = True) -> list[Path]:
    """Write the report of ``raw_dir`` to ``out`` (default ``raw_dir/results.md``) and,
    with ``figures``, its PNGs to ``out``'s folder ``/img/results``; returns the paths."""
    rep = Report.load(raw_dir)
    out = Path(raw_dir) / "results.md" if out is None else Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(render(rep, figures))
    paths = [out]
    if figures:
        paths += write_figures(rep, out.parent / FIGURES_DIR)
    return paths


# ----------------------------------------------------------------------- CI check
def check(raw_dir: Path, env_ids: Sequence[str] | None = None, progress: bool = False,
          limit: int = 10) -> list[str]:
    """Rerun every classical controller's row of ``raw_dir`` (of ``env_ids`` if given)
    with the same seeds and batched rollouts; the differences (at most ``limit`` cell
    differences per row), empty when every per-episode cell equals the committed one."""
    import csv
    import gzip

    with gzip.open(Path(raw_dir) / EPISODES_FILE, "rt", newline="") as f:
        reader = csv.reader(f)
        header = next(reader)
        committed = list(reader)
    col = {c: i for i, c in enumerate(header)}
    rows: dict[Key, list[list[str]]] = {}
    for cells in committed:
        if cells[col["controller_kind"]] != "classical":
            continue
        env_id = cells[col["env_id"]]
        if env_ids is not None and env_id not in env_ids:
            continue
        rows.setdefault((env_id, cells[col["controller"]], cells[col["row"]]), []).append(cells)
    if not rows:
        return [f"{raw_dir}: no classical rows to check"]
    specs: dict[tuple[str, str], Any] = {}
    for env_id in _ordered(k[0] for k in rows):
        for s in task_rows(env_id, LEVELS, stress=True):
            specs[env_id, s.label] = s
    problems: list[str] = []
    jobs: list[Job] = []
    sizes = set()
    for (env_id, ctrl, row), got in rows.items():
        if (env_id, row) not in specs:
            problems.append(f"{env_id} {ctrl} {row!r}: no such row in agents.evaluation")
            continue
        jobs.append(Job(specs[env_id, row], ctrl, None))
        sizes.add(len(got))
    if len(sizes) > 1:
        problems.append(f"rows of different sizes {sorted(sizes)}")
        return problems
    n = sizes.pop()

    def compare(job: Job, new: list[dict[str, Any]]) -> None:
        key = (job.spec.env_id, job.controller, job.spec.label)
        old = rows[key]
        fresh = format_rows(new, header)
        missing = [c for c in header if all(c not in r for r in new)]
        if missing:
            problems.append(f"{' '.join(key)}: columns no longer made: {missing}")
            return
        diffs = []
        for i, (a, b) in enumerate(zip(old, fresh, strict=True)):
            for c, (x, y) in enumerate(zip(a, b, strict=True)):
                if x != y:
                    diffs.append(f"episode {i} {header[c]}: committed {x}, now {y}")
        if diffs:
            problems.append(f"{' '.join(key)}: {len(diffs)} cells differ; "
                            + "; ".join(diffs[:limit]))

    run_jobs(jobs, n, progress=progress, on_row=compare)
    return problems


# ----------------------------------------------------------------------- command line
def main(argv: list[str] | None = None) -> int:
    """``python -m agents.report RAW_DIR [--out FILE] [--no-figures]`` or
    ``python -m agents.report check RAW_DIR [--envs ...] [--no-progress]``."""
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv[:1] == ["check"]:
        p = argparse.ArgumentParser(prog="python -m agents.report check",
                                    description="rerun the classical rows of a raw folder "
                                                "and compare every cell")
        p.add_argument("raw_dir", type=Path)
        p.add_argument("--envs", nargs="+", default=None)
        p.add_argument("--no-progress", action="store_true")
        a = p.parse_args(argv[1:])
        if not (a.raw_dir / EPISODES_FILE).is_file():
            p.error(f"{a.raw_dir / EPISODES_FILE} does not exist")
        progress = not a.no_progress and _have_tqdm() and sys.stderr.isatty()
        problems = check(a.raw_dir, a.envs, progress=progress)
        for line in problems:
            print(f"MISMATCH {line}", file=sys.stderr)
        if problems:
            print(f"check: {len(problems)} rows differ from {a.raw_dir}", file=sys.stderr)
            return 1
        print(f"check: every classical row of {a.raw_dir} reproduces exactly")
        return 0
    p = argparse.ArgumentParser(prog="python -m agents.report", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("raw_dir", type=Path)
    p.add_argument("--out", type=Path, default=None,
                   help="the Markdown file (default RAW_DIR/results.md)")
    p.add_argument("--no-figures", action="store_true",
                   help=f"no PNGs (else written to {FIGURES_DIR}/ beside --out, and linked)")
    a = p.parse_args(argv)
    if not (a.raw_dir / EPISODES_FILE).is_file():
        p.error(f"{a.raw_dir / EPISODES_FILE} does not exist")
    paths = build(a.raw_dir, a.out, figures=not a.no_figures)
    print("wrote " + ", ".join(os.fspath(x) for x in paths))
    return 0


def _have_tqdm() -> bool:
    try:
        import tqdm  # noqa: F401
    except ImportError:
        return False
    return True


__all__ = ["COLUMNS", "FIGURES_DIR", "Report", "build", "causes_text", "check", "group",
           "main", "mean_ci_text", "pct", "rate_ci", "render", "verdict", "write_figures"]

if __name__ == "__main__":
    sys.exit(main())
