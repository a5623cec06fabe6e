"""Page content generated from the code, expanded by ``hooks.py`` at build time.

A page asks for generated content with a marker on a line of its own::

    <!-- wig: env-page WIGHeight-v0 -->   the whole env page, Gymnasium's layout
    <!-- wig: glossary -->                the table of result columns
    <!-- wig: results-summary -->         per env, baselines and PPO at the default level

Everything here is read from the code (constants, class docstrings, signatures, the
argument checks in the tasks' ``__init__``) or from ``docs/results.md``; where the code
states one thing twice (the observation table of ``WIGEnv``'s docstring and the constants
of ``wig_gym.envs.constants``) the two are compared and the build fails on a mismatch.
An unknown marker fails the build too.
"""

from __future__ import annotations

import ast
import inspect
import math
import re
import textwrap
from typing import Any

import apimods
import gen_media

_MARKER = re.compile(r"^<!--\s*wig:\s*([\w-]+)\s*(.*?)\s*-->\s*$", re.MULTILINE)
_ROLE = re.compile(r":(?:py:)?(class|func|meth|attr|data|mod|obj|exc):`~?([^`]+)`")


class SiteGenError(ValueError):
    """Generated content does not match the code (or a marker is unknown)."""


# ----------------------------------------------------------------------------- helpers
def sections(doc: str | None) -> dict[str, str]:
    """``## Heading`` sections of a docstring (``""`` holds the text before the first)."""
    text = inspect.cleandoc(doc or "")
    out: dict[str, str] = {}
    key = ""
    buf: list[str] = []
    for line in text.splitlines():
        m = re.match(r"^##\s+(.+?)\s*$", line)
        if m:
            out[key] = "\n".join(buf).strip()
            key, buf = m.group(1).strip().lower(), []
        else:
            buf.append(line)
    out[key] = "\n".join(buf).strip()
    return out


def md(text: str, module: str = "wig_gym.envs.single") -> str:
    """Docstring text as Markdown for a page: roles become links into the API reference."""

    def role(m: re.Match[str]) -> str:
        target = m.group(2).strip()
        shown = target.split(".")[-1]
        if m.group(1) in ("func", "meth"):
            shown += "()"
        path = _resolve(target, module)
        return f"[`{shown}`][{path}]" if path else f"`{shown}`"

    return _ROLE.sub(role, text)


def _resolve(target: str, module: str) -> str | None:
    import importlib

    for cand in (target, f"{module}.{target}", f"wig_gym.envs.{target}"):
        parts = cand.split(".")
        for i in range(len(parts), 0, -1):
            try:
                obj = importlib.import_module(".".join(parts[:i]))
            except ImportError:
                continue
            try:
                for p in parts[i:]:
                    obj = getattr(obj, p)
            except AttributeError:
                break
            path = _canonical(obj, cand)
            if path and not any(p.startswith("_") for p in path.split(".")):
                return path
            break
    return None


def _canonical(obj: Any, fallback: str) -> str | None:
    if inspect.ismodule(obj):
        return obj.__name__
    mod, qual = getattr(obj, "__module__", None), getattr(obj, "__qualname__", None)
    if mod and qual and mod.startswith(("wig_gym", "agents")):
        return f"{mod}.{qual}"
    return fallback if fallback.startswith(("wig_gym", "agents")) else None


def table(header: list[str], rows: list[list[Any]]) -> str:
    """A Markdown table."""
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)


def _num(x: Any) -> str:
    if isinstance(x, tuple):
        return "(" + ", ".join(_num(v) for v in x) + ")"
    if isinstance(x, float):
        return f"{x:g}"
    return repr(x) if isinstance(x, str) else str(x)


def _attr_comments(cls: type) -> dict[str, str]:
    """``#:`` comments above class attributes (``NAME = ...``) in ``cls``'s source."""
    out: dict[str, str] = {}
    try:
        src = inspect.getsource(cls)
    except (OSError, TypeError):  # pragma: no cover
        return out
    pending: list[str] = []
    for line in src.splitlines():
        s = line.strip()
        if s.startswith("#:"):
            pending.append(s[2:].strip())
            continue
        m = re.match(r"^([A-Za-z_]\w*)\s*(?::[^=]+)?=", s)
        if m and pending:
            out[m.group(1)] = " ".join(pending)
        pending = []
    return out


def _checked_ranges(func: Any) -> dict[str, str]:
    """``name -> "[lo, hi]"`` from ``check_number``/``check_range_pair``/``check_int`` calls
    with literal bounds in ``func``'s source (the tasks' argument checks)."""
    out: dict[str, str] = {}
    try:
        tree = ast.parse(textwrap.dedent(inspect.getsource(func)))
    except (OSError, TypeError, SyntaxError):  # pragma: no cover
        return out
    for node in ast.walk(tree):
        if not (isinstance(node, ast.Call) and isinstance(node.func, ast.Name)
                and node.func.id.startswith("check_") and len(node.args) >= 4):
            continue
        name, lo, hi = node.args[0], node.args[2], node.args[3]
        try:
            name_v, lo_v, hi_v = (ast.literal_eval(a) for a in (name, lo, hi))
        except ValueError:
            continue
        if isinstance(name_v, str):
            what = "pair within" if node.func.id == "check_range_pair" else "in"
            out[name_v] = f"{what} [{_num(float(lo_v))}, {_num(float(hi_v))}]"
    return out


# ----------------------------------------------------------------------------- env pages
_ACTION_MAPPING = {
    "throttle": "`(a + 1)/2` of `params.thrust_max` (T/W {thrust_max:g} at full throttle)",
    "elevator": "`a * params.elevator_limit` (+-{elevator_deg:g} deg; + trailing edge down,"
                " nose-down moment)",
}


def _obs_rows(doc_table: str) -> list[list[str]]:
    """The observation table of ``WIGEnv``'s docstring, checked against the constants."""
    from wig_gym.envs import constants as C

    rows = []
    for line in doc_table.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) == 5 and cells[0].isdigit():
            rows.append(cells)
    if [r[1] for r in rows] != list(C.OBS_NAMES):
        raise SiteGenError(f"WIGEnv's observation table names {[r[1] for r in rows]} are not "
                           f"OBS_NAMES {C.OBS_NAMES}")
    for i, r in enumerate(rows):
        off, scale = float(r[3]), float(r[4])
        if (off, scale) != (C.OBS_OFFSET[i], C.OBS_SCALE[i]):
            raise SiteGenError(f"WIGEnv's observation table row {i} ({r[1]}): offset/scale "
                               f"{off:g}/{scale:g}, constants {C.OBS_OFFSET[i]:g}/"
                               f"{C.OBS_SCALE[i]:g}")
    return rows


def env_page(env_id: str) -> str:
    """The page of one env, in the layout of Gymnasium's env pages."""
    import gymnasium as gym

    import wig_gym  # noqa: F401
    from wig_gym.envs import ENV_CLASSES, WIGEnv
    from wig_gym.envs import constants as C

    cls = ENV_CLASSES[env_id]
    task = cls.task_class
    base = sections(WIGEnv.__doc__)
    own = sections(cls.__doc__)
    env = gym.make(env_id)
    params = env.unwrapped.params
    out: list[str] = []
    summary = own[""].splitlines()[0] if own[""] else env_id

    # Header table, as Gymnasium's pages open.
    out += [f"# {env_id}", "", f"*{md(summary)}*", "",
            table(["", ""], [
                ["Action Space", f"`{env.action_space}`"],
                ["Observation Space", f"`{env.observation_space}`"],
                ["import", f'`gymnasium.make("{env_id}")`'],
                ["vector", f'`gymnasium.make_vec("{env_id}", num_envs=N, '
                           f'vectorization_mode="vector_entry_point")`'],
                ["SB3", f'`wig_gym.sb3.WIGVecEnv("{env_id}", num_envs=N)`'],
                ["class", f"[`{cls.__name__}`][{cls.__module__}.{cls.__name__}] "
                          f"(task [`{task.__name__}`][{task.__module__}.{task.__name__}])"],
                ["default turbulence", f'`gust_level="{task.default_gust_level}"`'],
                ["episode", f"{C.EPISODE_STEPS} steps of {C.DT_S:g} s "
                            f"({C.EPISODE_STEPS * C.DT_S:g} s, 10 Hz control)"],
            ]), ""]
    out += [_animations(env_id), ""]

    out += ["## Description", "", md(own.get("description", "")), ""]

    # Actions: the rows from the space and the parameters, the words from WIGEnv.
    names = ("throttle", "elevator")[: task.action_dim]
    low, high = env.action_space.low, env.action_space.high
    fmt = {"thrust_max": params.thrust_max,
           "elevator_deg": math.degrees(params.elevator_limit)}
    out += ["## Action Space", "",
            table(["Num", "Action", "Min", "Max", "Mapping"],
                  [[i, n, f"{low[i]:g}", f"{high[i]:g}", _ACTION_MAPPING[n].format(**fmt)]
                   for i, n in enumerate(names)]), "",
            md(base.get("action space", "")), ""]

    # Observations: the constants, with the meaning column of WIGEnv's docstring table.
    obs_doc = base.get("observation space", "")
    rows = _obs_rows(obs_doc)
    prose = "\n".join(line for line in obs_doc.splitlines() if not line.startswith("|"))
    out += ["## Observation Space", "",
            table(["Num", "Name", "Value (unit)", "Unit", "Offset", "Scale"],
                  [[i, f"`{n}`", md(r[2]), C.OBS_UNITS[i], f"{C.OBS_OFFSET[i]:g}",
                    f"{C.OBS_SCALE[i]:g}"]
                   for i, (n, r) in enumerate(zip(C.OBS_NAMES, rows, strict=True))]), "",
            md(prose.strip()), "",
            f"Every component is clipped to `+-OBS_LIMIT = {C.OBS_LIMIT:g}`. A controller "
            "recovers physical values with `value = obs * OBS_SCALE + OBS_OFFSET` "
            "([`wig_gym.envs.constants`][wig_gym.envs.constants]).", ""]

    # Rewards: the docstring's formula and the task's named weights.
    consts = _attr_comments(task)
    weights = [[f"`{task.__name__}.{k}`", f"{getattr(task, k):g}", md(consts.get(k, ""))]
               for k in sorted(dir(task)) if k.isupper() and isinstance(getattr(task, k),
                                                                         (int, float))]
    out += ["## Rewards", "", md(own.get("rewards", "")), "",
            table(["constant", "value", "meaning"], weights), "",
            f"Every terminating step gives `TERMINAL_REWARD = {C.TERMINAL_REWARD:g}` instead.",
            ""]

    out += ["## Starting State", "", md(own.get("starting state", "")), ""]

    # Episode end: WIGEnv's common rules, the task's own, and the envelope constants.
    end_own = re.sub(r"^See :class:`WIGEnv`;\s*", "", own.get("episode end", ""))
    lo, hi = C.SPEED_RANGE_OVER_VREF
    out += ["## Episode End", "", "### Termination", "", md(base.get("episode end", "")), "",
            "The flight envelope of this task:", "",
            table(["limit", "value"], [
                ["height, `h/c` at most (`Task.h_max_c`)", f"{task.h_max_c:g}"],
                ["speed (`SPEED_RANGE_OVER_VREF`)", f"{lo:g}-{hi:g} `V_ref`"
                                                    f" ({lo * params.v_ref * params.v_n:.1f}-"
                                                    f"{hi * params.v_ref * params.v_n:.1f} m/s)"],
                ["`|flight path|` (`FLIGHT_PATH_LIMIT_RAD`)", f"{C.FLIGHT_PATH_LIMIT_RAD:g} rad"],
                ["`|pitch|` (`PITCH_LIMIT_RAD`)", f"{C.PITCH_LIMIT_RAD:g} rad"],
                ["`|pitch rate|` (`PITCH_RATE_LIMIT_RAD_S`)",
                 f"{C.PITCH_RATE_LIMIT_RAD_S:g} rad/s"],
                ["angle of attack, at least (`ALPHA_MIN_RAD`)", f"{C.ALPHA_MIN_RAD:g} rad"],
                ["stall (`params.alpha_stall`)", f"{params.alpha_stall:g} rad"],
            ]), "",
            "### Truncation", "",
            f"Only by the time limit: `episode_steps` (default {C.EPISODE_STEPS}, "
            f"{C.EPISODE_STEPS * C.DT_S:g} s). The envs truncate themselves (no `TimeLimit` "
            "wrapper), so single and vector envs share one limit; both flags can be true "
            "on the same step.", "",
            "### Success", "", md(end_own), ""]

    out += ["## Arguments", "", _arguments(cls, task), "", md(own.get("arguments", "")), "",
            "### Reset options", "", md(base.get("reset options", "")), ""]
    out += ["## Info", "", md(base.get("info", "")), ""]
    out += ["## Results", "", results_summary(env_id), ""]
    out += ["## Version History", "", md(base.get("version history", "")), ""]
    env.close()
    return "\n".join(out)


def _arguments(cls: type, task: type) -> str:
    from wig_gym.envs.tasks import EnvSetup

    common_doc = {}
    for line in sections(cls.__mro__[1].__doc__ if cls.__mro__[1].__name__ == "WIGEnv"
                         else "").get("arguments", "").split("\n* "):
        m = re.match(r"^\*?\s*``(\w+)``\s*-\s*(.*)$", line.strip(), re.S)
        if m:
            common_doc[m.group(1)] = " ".join(m.group(2).split())
    ranges = {**_checked_ranges(EnvSetup.__init__), **_checked_ranges(task.__init__)}
    rows = []
    sig = inspect.signature(cls)
    for name, p in sig.parameters.items():
        if p.kind in (p.VAR_KEYWORD, p.VAR_POSITIONAL):
            continue
        default = "" if p.default is inspect.Parameter.empty else p.default
        if name == "params":
            default = "X113"
        elif name == "gust_level" and default is None:
            default = f"None (task default \"{task.default_gust_level}\")"
        else:
            default = _num(default)
        where = "task" if name in inspect.signature(task.__init__).parameters else "common"
        rows.append([f"`{name}`", f"`{default}`", ranges.get(name, ""), where,
                     md(common_doc.get(name, ""))])
    return table(["argument", "default", "valid", "kind", "meaning"], rows)


def _animations(env_id: str) -> str:
    results = gen_media.parse_results()
    best = gen_media.best_baseline(env_id, results)
    level = gen_media.default_level(env_id)
    from agents.evaluation import seeds_for_level

    seed = seeds_for_level(level, 1)[0]
    w, h = gen_media.ANIM_SIZE
    cells = []
    for ctrl, what in ((best, "best baseline"), (gen_media.RL_POLICY, "shipped RL policy")):
        src = f"../generated/anim/{env_id}_{ctrl}.gif"
        cells.append(f'<figure markdown="span">\n'
                     f'  ![{env_id} flown by {ctrl}]({src}){{ width="{w}" height="{h}" }}\n'
                     f'  <figcaption>{what}: <code>{ctrl}</code></figcaption>\n</figure>')
    return ('<div class="grid" markdown>\n\n' + "\n\n".join(cells) + "\n\n</div>\n\n"
            f"*The first {gen_media.ANIM_SECONDS:g} s of test episode seed {seed} "
            f"(`gust_level=\"{level}\"`, the default), at {gen_media.ANIM_FPS} frames per "
            f"second, drawn by the env's `rgb_array` renderer during the site build "
            f"(`docs/_scripts/gen_media.py`). The best baseline is the classical controller "
            f"with the highest mean return at this gust level in the "
            f"[results](../results.md).*")


def results_summary(env_id: str) -> str:
    """The env's rows of ``docs/results.md`` at its default gust level."""
    from agents.evaluation import COLUMNS

    level = gen_media.default_level(env_id)
    rows = [r for r in gen_media.parse_results() if r.env_id == env_id and r.level == level]
    body = []
    for r in rows:
        m = r.metrics
        cells = []
        for key, _, fmt in COLUMNS:
            if key == "return_ci":
                cells.append(f"[{m['return_ci_low']:.1f}, {m['return_ci_high']:.1f}]")
            elif isinstance(m[key], float) and math.isnan(m[key]):
                cells.append("-")
            else:
                cells.append(fmt.format(m[key]))
        body.append([r.controller, *cells])
    return ("Every controller on the fixed test set at the default gust level "
            f"(`{level}`), from [the results](../results.md) (300 seeded episodes per row; "
            "the columns are defined in the [glossary](../glossary.md)):\n\n"
            + table(["controller", *(h for _, h, _ in COLUMNS)], body))


# ----------------------------------------------------------------------------- glossary
def metric_definitions() -> dict[str, str]:
    """``key -> definition`` from the bullets of ``agents.metrics``'s docstring."""
    import agents.metrics as metrics

    out: dict[str, str] = {}
    text = inspect.cleandoc(metrics.__doc__ or "")
    for item in re.split(r"\n(?=\* )", text):
        m = re.match(r"^\*\s+((?:``\w+``(?:\s*/\s*)?)+)\s+-\s+(.*)$", item.strip(), re.S)
        if m:
            for key in re.findall(r"``(\w+)``", m.group(1)):
                out[key] = " ".join(m.group(2).split())
    return out


def glossary() -> str:
    """The result columns of ``eval.py`` (``agents.evaluation.COLUMNS``), each defined."""
    from agents.evaluation import COLUMNS

    defs = metric_definitions()
    rows = []
    for key, header, fmt in COLUMNS:
        if key not in defs:
            raise SiteGenError(f"result column {header!r} ({key}) has no definition in "
                               "agents/metrics.py's docstring")
        shown = "[low, high]" if key == "return_ci" else fmt.replace("{:", "").replace("}", "")
        rows.append([f"**{header}**", f"`{key}`", md(defs[key], "agents.metrics"),
                     f"`{shown}`"])
    return table(["column", "key", "definition", "format"], rows)


# ----------------------------------------------------------------------------- API index
def api_index() -> str:
    """The API reference's landing page: every public module, with its first line."""
    lines = ["# API reference", "",
             "Generated from the docstrings by mkdocstrings, one page per public module. "
             "*Public* (the rule of `docs/_scripts/apimods.py`, which "
             "`tests/test_api_docs.py` enforces): a module none of whose dotted name parts "
             "starts with `_`; in it, the names of `__all__` where the module defines one, "
             "else the top-level names that do not start with `_`. Every public function "
             "and class has a docstring; the generated `wig_gym/physics/_kernel_py.py` is "
             "private.", "", "| module | summary |", "|---|---|"]
    for name, path in apimods.public_modules():
        try:
            doc = ast.get_docstring(ast.parse(path.read_text())) or ""
        except SyntaxError:  # pragma: no cover - a file mid-edit
            doc = ""
        first = doc.strip().split("\n\n")[0].replace("\n", " ").replace("|", "\\|")
        lines.append(f"| [`{name}`]({name}.md) | {md(first, name)} |")
    return "\n".join(lines) + "\n"


# ----------------------------------------------------------------------------- markers
def expand(markdown: str, src_uri: str) -> str:
    """Replace every marker of a page by its generated content."""

    def sub(m: re.Match[str]) -> str:
        name, arg = m.group(1), m.group(2)
        if name == "env-page":
            return env_page(arg)
        if name == "glossary":
            return glossary()
        if name == "results-summary":
            return "\n\n".join(f"### {e}\n\n{results_summary(e)}" for e in arg.split())
        raise SiteGenError(f"{src_uri}: unknown marker <!-- wig: {name} -->")

    return _MARKER.sub(sub, markdown)
