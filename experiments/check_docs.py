"""Check (or fill) every number quoted in the docs against the current code's outputs.

Every number in ``docs/*.md`` and ``README.md`` that the code produces lives in a marked
span, invisible when the Markdown is rendered::

    the oracle gains <!-- num:decision.oracle_gain_pct -->59.9<!-- /num --> %
    K = <!-- num:env.wear_coefficient|.0e -->7e-5<!-- /num -->
    <!-- num:file:experiments/results/v1/worn_profile.json#points.0.load_nm|.0f -->110<!-- /num -->

and generated tables or paragraphs in a block (the markers on their own lines)::

    <!-- table:paper.report -->
    ...
    <!-- /table -->

A key names a value computed from the current code (the registry below, :data:`KEYS`,
``--list`` prints it): a committed result file (kind ``file``), a cheap computation from
the code's constants, closed forms or a single env reset (``code``), a few simulator runs
(``sim``, seconds), or the 27-condition study of ``bigend paper`` (``study``, about a
minute; computed once per run, or read from ``--table3 out/paper/table3.csv``, whose
folder's ``report.md`` is used too). Besides the registered keys,
``file:PATH#a.b.0.c`` reads any JSON file of the repository (dots walk objects, integers
index lists; ``file:PATH#a.b*100`` scales a number, e.g. a fraction to per cent). After
the key, ``|FMT`` is a Python format spec (``.3f``, ``,.0f``, ``.2e``);
exponents are written the short way (``7e-5``, ``1.0e7``). Without it, a number is
written with ``.3g`` and a string as it is.

Usage::

    python experiments/check_docs.py                    # check; runs the paper study
    python experiments/check_docs.py --table3 experiments/results/paper/table3.csv
    python experiments/check_docs.py --fill             # rewrite every marked value
    python experiments/check_docs.py --kinds file,code  # only the cheap sources
    python experiments/check_docs.py --list             # the keys and their kinds

Exit status 1 when a marked value differs from its source or a key is unknown (each one
listed with file, line, key, the doc's text and the code's value).

**Adding a number** (also for the documents other people own): write the marker around
it in the doc; if no key gives it yet, add a function to :data:`KEYS` with ``@key(name,
kind)`` (or use a ``file:`` key for a committed JSON), then run ``--fill`` once and read the
diff. Literature numbers are not marked: they are followed by their source instead.
The documents listed in :data:`UNMARKED_DOCS` quote code results that are not marked yet.
"""

from __future__ import annotations

import argparse
import functools
import json
import math
import os
import re
import subprocess
import sys
import tempfile
from dataclasses import dataclass

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

#: Documents whose code numbers are marked and checked.
DOCS = (
    "README.md",
    "docs/physics.md",
    "docs/reproduction.md",
    "docs/films.md",
    "docs/vibration.md",
    "docs/architecture.md",
    "docs/datasets.md",
    "docs/prognostics.md",
    "docs/evaluation.md",
    "docs/surrogate.md",
    "experiments/results/README.md",
)

#: Documents that quote code results but are not marked up yet (none now). They are
#: scanned too, so any marker added to them is checked.
UNMARKED_DOCS = ()

#: Kinds of source, cheapest first.
KINDS = ("file", "code", "sim", "study", "knock")

NUM_RE = re.compile(
    r"<!-- num:(?P<key>[^|\s]+?)(?:\|(?P<fmt>[^\s]*?))? -->(?P<val>.*?)<!-- /num -->", re.S
)
FENCE_RE = re.compile(r"(^```.*?^```[^\n]*$)", re.S | re.M)
TABLE_RE = re.compile(r"<!-- table:(?P<key>[^\s]+) -->\n(?P<val>.*?)<!-- /table -->", re.S)

DECISION = "experiments/results/v1/decision_problem.json"
WORN = "experiments/results/v1/worn_profile.json"
BENCH_V1 = "experiments/results/bench-v1-env-2core.json"
BENCH = "experiments/results/bench-2core-xeon.json"
TABLE3 = "experiments/results/paper/table3.csv"
KNOCK = "experiments/results/vibration/knock_tables.json"
_PRESETS = ("paper", "default")


@dataclass(frozen=True)
class Key:
    """One registered key: its kind (a :data:`KINDS` entry) and value function."""

    name: str
    kind: str
    fn: object
    doc: str


#: The registry: key name -> :class:`Key`.
KEYS: dict[str, Key] = {}


def _first_line(fn) -> str:
    return ((fn.__doc__ or "").strip().splitlines() or [""])[0]


def key(name, kind):
    """Register ``fn(ctx)`` as the value of key ``name`` (kind one of :data:`KINDS`)."""
    if kind not in KINDS:
        raise ValueError(f"kind={kind!r} not in {KINDS}")

    def deco(fn):
        KEYS[name] = Key(name, kind, fn, _first_line(fn))
        return fn

    return deco


def keys(names, kind):
    """Register one function for several keys: ``fn(ctx, name)``."""

    def deco(fn):
        for n in names:
            KEYS[n] = Key(n, kind, functools.partial(fn, name=n), _first_line(fn))
        return fn

    return deco


# --------------------------------------------------------------------------- formatting


def _short_exp(s: str) -> str:
    """``7e-05`` -> ``7e-5``, ``1.0e+07`` -> ``1.0e7``."""
    return re.sub(r"e([+-])0*(\d)", lambda m: "e" + m.group(1).replace("+", "") + m.group(2), s)


def render(value, fmt: str | None) -> str:
    """The text of a value: ``format(value, fmt)`` for numbers (``.3g`` by default)."""
    if isinstance(value, str):
        if fmt:
            raise ValueError(f"format {fmt!r} given for the string value {value!r}")
        return value
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, (int,)) and not fmt:
        return str(value)
    return _short_exp(format(value, fmt or ".3g"))


# --------------------------------------------------------------------------- context


class Context:
    """Lazily computed, cached inputs shared by the key functions."""

    def __init__(self, table3: str | None = None, knock: str | None = None):
        self.table3_path = table3
        self.knock_path = knock
        self._cache = {}

    def once(self, name, fn):
        if name not in self._cache:
            self._cache[name] = fn()
        return self._cache[name]

    def json(self, rel):
        def load():
            with open(os.path.join(ROOT, rel), encoding="utf-8") as f:
                return json.load(f)

        return self.once("json:" + rel, load)

    # the 27-condition study -------------------------------------------------------
    def _study_dir(self):
        if self.table3_path:
            return os.path.dirname(os.path.abspath(self.table3_path))
        out = tempfile.mkdtemp(prefix="bigend-paper-")
        print(f"running the 27-condition study into {out} (about a minute)", file=sys.stderr)
        subprocess.run(
            [sys.executable, "-m", "agents.cli", "paper", "--out", out, "--no-progress"],
            check=True,
            cwd=ROOT,
            stdout=subprocess.DEVNULL,
        )
        return out

    def study_dir(self):
        return self.once("study_dir", self._study_dir)

    def t3(self):
        import pandas as pd

        def load():
            path = self.table3_path or os.path.join(self.study_dir(), "table3.csv")
            t = pd.read_csv(path)
            t["eps_min"] = 1.0 - t.hmin_um / t.clearance_um  # largest eccentricity ratio
            return t

        return self.once("t3", load)

    def knock(self):
        """The knock calibration tables, ``{preset: knock_table(preset)}``: read from
        ``--knock`` or computed (both presets, a few minutes)."""

        def load():
            if self.knock_path:
                with open(self.knock_path, encoding="utf-8") as f:
                    return json.load(f)
            print("computing the knock tables (a few minutes)", file=sys.stderr)
            return knock_tables()

        return self.once("knock", load)

    def preset(self, name):
        g = self.t3()
        return g[g.preset == name].set_index("no")


def _walk(obj, path):
    for part in path.split("."):
        if isinstance(obj, list):
            obj = obj[int(part)]
        else:
            obj = obj[part]
    return obj


def resolve(name: str, ctx: Context):
    """The value of key ``name`` and its kind."""
    if name.startswith("file:"):
        rel, _, path = name[5:].partition("#")
        path, scale = re.fullmatch(r"(.*?)(?:\*([\d.e+-]+))?", path).groups()
        v = _walk(ctx.json(rel), path) if path else ctx.json(rel)
        return (v * float(scale) if scale else v), "file"
    m = re.fullmatch(r"t3\.(paper|default)\.(\d+)\.(\w+)(?:\*([\d.e+-]+))?", name)
    if m:
        v = ctx.preset(m.group(1)).loc[int(m.group(2)), m.group(3)]
        return (v * float(m.group(4)) if m.group(4) else v), "study"
    for pattern, fn, kind in PATTERNS:
        m = re.fullmatch(pattern, name)
        if m:
            if kind == "knock" or fn in _CTX_PATTERNS:
                return fn(m, ctx), kind
            return ctx.once(name, functools.partial(fn, m)), kind
    if name not in KEYS:
        raise KeyError(f"unknown key {name!r} (python experiments/check_docs.py --list)")
    k = KEYS[name]
    return k.fn(ctx), k.kind


def kind_of(name: str) -> str:
    if name.startswith("file:"):
        return "file"
    for pattern, _, kind in PATTERNS:
        if re.fullmatch(pattern, name):
            return kind
    if name.startswith("t3."):
        return KEYS[name].kind if name in KEYS else "study"
    return KEYS[name].kind if name in KEYS else "code"


# --------------------------------------------------------------------------- check / fill


@dataclass
class Mismatch:
    path: str
    line: int
    key: str
    doc: str
    code: str

    def __str__(self):
        return (
            f"{self.path}:{self.line}: {self.key}: doc says {self.doc!r}, code gives {self.code!r}"
        )


def process(path: str, ctx: Context, kinds=KINDS, fill=False, text=None):
    """Check (and with ``fill`` rewrite) the marked values of one file.

    Returns ``(mismatches, n_checked, new_text)``.
    """
    if text is None:
        with open(path, encoding="utf-8") as f:
            text = f.read()
    bad, n = [], 0

    base = 0  # offset of the part being substituted in ``text``

    def line_of(pos):
        return text.count("\n", 0, base + pos) + 1

    def sub_num(m):
        nonlocal n
        name, fmt, val = m.group("key"), m.group("fmt"), m.group("val")
        try:
            if kind_of(name) not in kinds:
                return m.group(0)
            value, _ = resolve(name, ctx)
            want = render(value, fmt)
        except Exception as exc:  # noqa: BLE001 - any failure of a key is reported
            bad.append(Mismatch(path, line_of(m.start()), name, val, f"ERROR {exc!r}"))
            return m.group(0)
        n += 1
        if val != want:
            bad.append(Mismatch(path, line_of(m.start()), name, val, want))
            if fill:
                fmt_part = f"|{fmt}" if fmt else ""
                return f"<!-- num:{name}{fmt_part} -->{want}<!-- /num -->"
        return m.group(0)

    def sub_table(m):
        nonlocal n
        name, val = m.group("key"), m.group("val")
        try:
            if kind_of(name) not in kinds:
                return m.group(0)
            value, _ = resolve(name, ctx)
        except Exception as exc:  # noqa: BLE001 - any failure of a key is reported
            bad.append(Mismatch(path, line_of(m.start()), name, "(block)", f"ERROR {exc!r}"))
            return m.group(0)
        n += 1
        want = value.rstrip("\n") + "\n"
        if val != want:
            pairs = zip(val.splitlines(), want.splitlines(), strict=False)
            first = next((a for a, b in pairs if a != b), "")
            bad.append(
                Mismatch(path, line_of(m.start()), name, first[:80] or "(block)", "(block differs)")
            )
            if fill:
                return f"<!-- table:{name} -->\n{want}<!-- /table -->"
        return m.group(0)

    # markers inside fenced code blocks are examples, not quoted numbers; both passes
    # read the original part and the replacements are applied at the end
    parts = FENCE_RE.split(text)
    out = []
    for i, part in enumerate(parts):
        if i % 2:
            out.append(part)
            base += len(part)
            continue
        edits = []
        tables = list(TABLE_RE.finditer(part))
        for m in tables:
            edits.append((m.start(), m.end(), sub_table(m)))
        for m in NUM_RE.finditer(part):
            if any(t.start() <= m.start() < t.end() for t in tables):
                continue
            edits.append((m.start(), m.end(), sub_num(m)))
        for a, b, rep in sorted(edits, reverse=True):
            part = part[:a] + rep + part[b:]
        out.append(part)
        base += len(parts[i])
    return bad, n, "".join(out)


def run(paths=None, kinds=KINDS, fill=False, table3=None, knock=None, verbose=True):
    """Check (or fill) ``paths`` (default: :data:`DOCS` and :data:`UNMARKED_DOCS` that
    exist); returns the list of :class:`Mismatch`."""
    ctx = Context(table3, knock)
    if paths is None:
        paths = [os.path.join(ROOT, p) for p in DOCS + UNMARKED_DOCS]
        paths = [p for p in paths if os.path.exists(p)]
    bad_all, total = [], 0
    for p in paths:
        bad, n, new = process(p, ctx, kinds=kinds, fill=fill)
        total += n
        bad_all += bad
        if fill and bad:
            from simulator.io import atomic_write_text

            atomic_write_text(p, new)
    if verbose:
        for b in bad_all:
            print(b)
        verb = "filled" if fill else "out of date"
        print(
            f"{'FAILED' if bad_all and not fill else 'ok'}: {total} marked value(s) checked, "
            f"{len(bad_all)} {verb}"
        )
    return bad_all


# =========================================================================== the keys
# Each function returns the value from the current code (numbers are formatted by the
# marker's format spec). Group by source.


def _env_physics():
    from envs.backend import EnvPhysics

    return EnvPhysics()


# ---- committed result files (kind "file")


@key("bench_v1.first_make_s", "file")
def _first_make(ctx):
    """First gym.make of v1 in the benchmark JSON [s]."""
    return ctx.json(BENCH_V1)["env"]["first_make_s"]


@key("bench_v1.nominal_life_h", "file")
def _bench_life(ctx):
    """The nominal unit's life at the mid set-point in the benchmark JSON [h]."""
    return ctx.json(BENCH_V1)["env"]["nominal_life_h"]


@key("decision.oracle_gain_pct", "file")
def _oracle_gain(ctx):
    """Energy gain of the per-unit oracle over the best population constant [%]."""
    return _decision_gain(ctx)


def _decision_gain(ctx):
    return 100.0 * ctx.json(DECISION)["value_of_information"]["by_energy"]["energy_gain"]


@keys(
    tuple(
        f"decision.{pol}.{q}_steps"
        for pol in ("random", "harsh", "gentle")
        for q in ("q25", "median", "q75")
    ),
    "file",
)
def _episode_steps(ctx, name):
    """Episode length quartiles at the defaults, 100 units (decision_problem.json) [steps]."""
    _, pol, q = name.split(".")
    return ctx.json(DECISION)["episode_lengths"][pol]["steps"][q.removesuffix("_steps")]


@keys(tuple(f"decision.{pol}.failure_pct" for pol in ("random", "harsh", "gentle")), "file")
def _episode_fail(ctx, name):
    """Share of the 100 episodes that end in a failure event [%]."""
    return 100.0 * ctx.json(DECISION)["episode_lengths"][name.split(".")[1]]["failure_rate"]


def _worn(ctx, film):
    """One film's block of the worn-profile results (``round_film`` / ``worn_film``)."""
    return ctx.json(WORN)[film]


#: Per-set-point worn-profile keys: prefix -> (film block, field of its ``points`` rows).
_WORN_FIELDS = {
    # round film: the default film model on the round bore (the calibration of K)
    "worn.life_uniform_h": ("round_film", "life_uniform_h"),
    "worn.max_depth_profile_um": ("round_film", "max_depth_profile_um"),
    # worn film: the FD film in the loop (profile life: hours simulated, a lower bound
    # when the limit was not reached)
    "worn.fd.life_uniform_h": ("worn_film", "life_uniform_h"),
    "worn.fd.life_profile_h": ("worn_film", "life_profile_h"),
    "worn.fd.depth_at_uniform_life_um": ("worn_film", "mean_depth_profile_at_uniform_life_um"),
    "worn.fd.max_depth_profile_um": ("worn_film", "max_depth_profile_um"),
}
#: The worn-profile set-points [rpm], in the order of the results' ``points``.
_WORN_SPEEDS = ("3000", "2625", "2250")


@keys(tuple(f"{k}.{sp}" for k in _WORN_FIELDS for sp in _WORN_SPEEDS), "file")
def _worn_point(ctx, name):
    """A worn-profile result at one set-point (:data:`_WORN_FIELDS`): lives [h], depths [um]."""
    prefix, sp = name.rsplit(".", 1)
    film, field = _WORN_FIELDS[prefix]
    return _worn(ctx, film)["points"][_WORN_SPEEDS.index(sp)][field]


@key("worn.depth_range_um", "file")
def _worn_depth_range(ctx):
    """Round film: range of the profile growth's deepest scar over the three points, to
    1 um [um]."""
    d = [p["max_depth_profile_um"] for p in _worn(ctx, "round_film")["points"]]
    return f"{min(d):.0f}-{max(d):.0f}"


@key("worn.fd.horizon_lives", "file")
def _worn_fd_horizon(ctx):
    """Worn-film run: the profile run stops at this many uniform lives [-]."""
    return _worn(ctx, "worn_film")["horizon_uniform_lives"]


@key("worn.fd.wall_min", "file")
def _worn_fd_wall(ctx):
    """Worn-film run: wall time of the three set-points, both growths [min]."""
    return _worn(ctx, "worn_film")["wall_s"] / 60.0


@key("worn.fd.grid", "file")
def _worn_fd_grid(ctx):
    """Worn-film run: FD grid, crank step and increments, as text."""
    f = _worn(ctx, "worn_film")["fd"]
    return (
        f"{f['n_theta']} x {f['n_z']} grid, {f['step_deg']:g} deg crank step, "
        f"{f['inc_uniform']:g} c0 / {f['inc_profile']:g} c0 increments"
    )


for _v in ("grid_96x24", "step_half", "increments_half"):
    for _q, _field in (
        ("uniform", "life_uniform_h_change_pct"),
        ("depth", "mean_depth_profile_at_uniform_life_um_change_pct"),
    ):

        @key(f"worn.fd.conv.{_v}.{_q}_pct", "file")
        def _worn_fd_conv(ctx, v=_v, f=_field):
            """Worn-film convergence check at 3000/110: change against the base settings
            (uniform life, or the profile's mean depth at the uniform life) [%]."""
            return abs(_worn(ctx, "worn_film")["convergence"][v][f])


# ---- the dataset benchmark (docs/datasets.md; kind "file")

BENCH_DS = "experiments/results/bench-datasets-2core.json"


def _ds_measurements(d):
    """The dataset benchmark's measurements in the doc's order: (label, record, wall_s)."""
    s, f, t = d["surrogate"], d["full"], d["thousand"]
    r1, r2 = s["runs"]
    n, nf = s["serial"]["units"], f["runs"][0]["units"]
    lim = f["env_kwargs"]["max_episode_steps"]
    return [
        (f"{n} surrogate units, serial, no Dask", s["serial"], s["serial"]["serial_s"]),
        (f"{r1['units']} surrogate, {r1['workers']} worker, cold", r1, r1["wall_s"]),
        (f"{r1['units']} surrogate, {r1['workers']} worker, warm", r1["warm_workers"], None),
        (f"{r2['units']} surrogate, {r2['workers']} workers, cold", r2, r2["wall_s"]),
        (f"{r2['units']} surrogate, {r2['workers']} workers, warm", r2["warm_workers"], None),
        (f"{t['units']} surrogate units, {t['workers']} workers, cold", t, t["wall_s"]),
        (
            f"{nf} full-fidelity units ({lim}-step limit), {f['runs'][0]['workers']} worker",
            f["runs"][0],
            None,
        ),
        (f"{nf} full-fidelity units, {f['runs'][1]['workers']} workers", f["runs"][1], None),
    ]


@key("bench_ds.table", "file")
def _ds_table(ctx):
    """The measurements table of docs/datasets.md (bench-datasets-2core.json)."""
    d = ctx.json(BENCH_DS)
    lines = [
        "| measurement | wall [s] | units/s | idle before | load (1 min) before -> after |",
        "|---|---|---|---|---|",
    ]
    for label, r, wall in _ds_measurements(d):
        wall = r["wall_s"] if wall is None else wall
        w = f"{wall:.2f}" if wall < 10 else f"{wall:.1f}"
        if r is d["thousand"]:
            w = f"**{w}** (target {r['limit_s']:.0f})"
        ups = r["units_per_s"]
        ups = f"{ups:.1f}" if ups >= 1 else f"{ups:.2f}"
        load = f"{r['loadavg_before'][0]:.2f} -> {r['loadavg_after'][0]:.2f}"
        lines.append(f"| {label} | {w} | {ups} | {r['idle_before']:.2f} | {load} |")
    return "\n".join(lines) + "\n"


@key("bench_ds.min_idle_pct", "file")
def _ds_min_idle(ctx):
    """Smallest CPU idle share just before a measurement, rounded down [%]."""
    d = ctx.json(BENCH_DS)
    return math.floor(100.0 * min(r["idle_before"] for _, r, _ in _ds_measurements(d)))


@key("bench_ds.wall_min", "file")
def _ds_wall(ctx):
    """Wall time of the whole dataset benchmark [min]."""
    return ctx.json(BENCH_DS)["benchmark_wall_s"] / 60.0


@key("bench_ds.dask_cost_s", "file")
def _ds_dask_cost(ctx):
    """One cold Dask worker's wall time minus the serial run's, same units [s]."""
    s = ctx.json(BENCH_DS)["surrogate"]
    return s["runs"][0]["wall_s"] - s["serial"]["serial_s"]


@key("bench_ds.full_limit_h", "file")
def _ds_full_limit(ctx):
    """Time limit of the full-fidelity units, steps times the step hours [h]."""
    steps = ctx.json(BENCH_DS)["full"]["env_kwargs"]["max_episode_steps"]
    return steps * _env_physics().hours_per_step


# ---- the dataset generator's settings (docs/datasets.md; kind "code")


@keys(("ds.max_units_per_task", "ds.tasks_per_worker"), "code")
def _ds_batch(ctx, name):
    """The automatic batch size (``generate._auto_batch``): its cap [units per task], and
    the tasks per worker it aims at (a unit count where the cap is just reached) [-]."""
    from agents.datasets.generate import _auto_batch

    cap = _auto_batch(10**9, 1, "surrogate")
    if name.endswith("max_units_per_task"):
        return cap
    n = next(n for n in range(1, 10**6) if _auto_batch(n, 1, "surrogate") == cap)
    return math.ceil((n - 1) / (cap - 1)) if cap > 1 else n


@keys(("ds.retries", "ds.workers"), "code")
def _ds_defaults(ctx, name):
    """Defaults of ``generate_dataset(retries=)`` and of ``bigend dataset --workers``."""
    import inspect

    if name.endswith("retries"):
        from agents.datasets.generate import generate_dataset

        return inspect.signature(generate_dataset).parameters["retries"].default
    from agents.datasets.cli import add_dataset_parser

    sub = argparse.ArgumentParser().add_subparsers()
    add_dataset_parser(sub)
    (p,) = sub.choices.values()
    return p.get_default("workers")


@keys(tuple(f"ds.split_pct.{k}" for k in ("train", "validation", "test")), "code")
def _ds_split(ctx, name):
    """Share of the units in a split (``agents.datasets.layout.SPLIT_FRACTIONS``) [%]."""
    from agents.datasets.layout import SPLIT_FRACTIONS

    return 100.0 * SPLIT_FRACTIONS[name.rsplit(".", 1)[1]]


# ---- prognostics results (docs/prognostics.md; kind "file")

PROG = "experiments/results/prognostics"
_PROG_LABELS = {
    "constant": "constant",
    "health_index": "health index",
    "mlp": "MLP",
    "sequence": "sequence (GRU)",
    "progpy": "ProgPy",
}


def _prog_row(ctx, method, test_data):
    rows = ctx.json(f"{PROG}/metrics.json")
    return next(r for r in rows if r["method"] == method and r["test_data"] == test_data)


@key("prog.table", "file")
def _prog_table(ctx):
    """Headline RMSE [h] with its 95 % CI per method and test data (metrics.json)."""
    rows = ctx.json(f"{PROG}/metrics.json")
    methods = list(dict.fromkeys(r["method"] for r in rows))
    lines = ["| method | surrogate | full fidelity |", "|---|---|---|"]
    const = ctx.json(f"{PROG}/tuning.json")["constant"]["value_h"]
    for m in methods:
        label = _PROG_LABELS.get(m, m)
        if m == "constant":
            label = f"constant ({const:.0f} h)"
        cells = []
        for td in ("surrogate", "full"):
            r = _prog_row(ctx, m, td)
            lo, hi = r["rmse_ci95"]
            cells.append(f"{r['rmse_h']:.0f} [{lo:.0f}, {hi:.0f}]")
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def _prog_value(m, ctx):
    """``prog.<method>.<surrogate|full>.<column>``: a cell of metrics.json."""
    method, td, metric = m.groups()
    return _prog_row(ctx, method, td)[metric]


@keys(("prog.uncapped_range.surrogate", "prog.uncapped_range.full"), "file")
def _prog_uncapped(ctx, name):
    """Range over the methods of the truncation-point RMSE against the uncapped true RUL,
    to 10 h, ``lo-hi`` [h]."""
    td = name.rsplit(".", 1)[1]
    v = [r["rmse_uncapped_h"] for r in ctx.json(f"{PROG}/metrics.json") if r["test_data"] == td]
    return f"{round(min(v), -1):,.0f}-{round(max(v), -1):,.0f}"


@key("prog.n_train_units", "file")
def _prog_train_units(ctx):
    """Surrogate training units of the prognostics run: the training split of the unit
    count whose test split (``draw_splits``, dataset seed 0) is exactly the set of test
    units in surrogate/per_unit.csv (the permutation depends on the count, so one fits)."""
    import pandas as pd

    from agents.datasets.layout import draw_splits

    test = sorted(set(pd.read_csv(os.path.join(ROOT, PROG, "surrogate", "per_unit.csv")).unit))
    for n in range(test[-1] + 1, 20 * len(test)):
        s = draw_splits(0, n)
        if s["test"] == test:
            return len(s["train"])
    raise ValueError("no unit count gives the test units of surrogate/per_unit.csv")


@key("prog.speed_range_rpm", "code")
def _prog_speeds(ctx):
    """Held speed range of the prognostics data (``prognostics_results.SPEED_RANGE_RPM``),
    ``lo-hi`` [rpm]."""
    lo, hi = _experiment_module("prognostics_results").SPEED_RANGE_RPM
    return f"{lo:.0f}-{hi:.0f}"


def _experiment_module(name):
    """A script of ``experiments/`` imported as a module (its constants and parser). What
    the script sets at import (thread-count variables, ``sys.path``) is undone, so the
    checker's process is left as it was."""
    import importlib.util

    mod = sys.modules.get(f"_exp_{name}")
    if mod is None:
        spec = importlib.util.spec_from_file_location(
            f"_exp_{name}", os.path.join(ROOT, "experiments", f"{name}.py")
        )
        mod = importlib.util.module_from_spec(spec)
        env, path = dict(os.environ), list(sys.path)
        try:
            spec.loader.exec_module(mod)
        finally:
            os.environ.clear()
            os.environ.update(env)
            sys.path[:] = path
        sys.modules[spec.name] = mod
    return mod


@keys(("prog.alpha", "prog.lambda"), "code")
def _prog_alpha(ctx, name):
    """Saxena's alpha and lambda of the scores (``evaluate.score_method`` defaults) [-]."""
    import inspect

    from agents.prognostics.evaluate import score_method

    par = inspect.signature(score_method).parameters
    return par["alpha" if name.endswith("alpha") else "lam"].default


# ---- RL evaluation results (docs/evaluation.md; kind "file")

RL = "experiments/results/rl"
_RL_NAMES = {
    "ppo": "PPO", "ppo_framestack": "frame-stacked PPO", "sac": "SAC", "a2c": "A2C",
    "ppo_residual": "residual PPO",
}


def _rl_summary(ctx):
    return ctx.json(f"{RL}/summary.json")


def _rl_best(ctx):
    """The agent (a policy with a comparison to the best constant) of highest IQM energy."""
    s = _rl_summary(ctx)
    agents = [p for p, v in s.items() if "improvement_vs_best_constant_kwh" in v]
    return max(agents, key=lambda p: s[p]["iqm_energy_kwh"])


@key("rl.kpi_table", "file")
def _rl_table(ctx):
    """The KPI table of docs/evaluation.md (summary.json)."""
    lines = [
        "| policy | IQM energy [kWh] (95 % CI) | failure rate | IQM gain vs best constant "
        "[kWh] (95 % CI) | P(improvement) |",
        "|---|---|---|---|---|",
    ]
    for p, v in _rl_summary(ctx).items():
        lo, hi = v["iqm_energy_ci95"]
        cells = [f"{v['iqm_energy_kwh']:,.0f} [{lo:,.0f}, {hi:,.0f}]", f"{v['failure_rate']:.2f}"]
        if p == "best_constant":
            cells += ["-", "-"]
        elif "improvement_vs_best_constant_kwh" in v:
            lo, hi = v["improvement_vs_best_constant_ci95"]
            g = v["improvement_vs_best_constant_kwh"]
            cells += [f"{g:+,.0f} [{lo:+,.0f}, {hi:+,.0f}]", f"{v['poi_vs_best_constant']:.2f}"]
        else:  # a baseline: the unit-paired comparison is in kpi.json
            r = next(r for r in ctx.json(f"{RL}/kpi.json") if r["policy"] == p)
            g, lo, hi = (
                r["improvement_vs_best_constant_kwh"],
                r["improvement_ci95_low"],
                r["improvement_ci95_high"],
            )
            cells += [f"{g:+,.0f} [{lo:+,.0f}, {hi:+,.0f}]", f"{r['poi_vs_best_constant']:.2f}"]
        lines.append(f"| {p} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def _rl_kpi(ctx, policy):
    return next(r for r in ctx.json(f"{RL}/kpi.json") if r["policy"] == policy)


@keys(("rl.best_agent", "rl.best_agent_name"), "file")
def _rl_best_key(ctx, name):
    """The best agent by IQM energy: its policy name, and as the doc writes it."""
    b = _rl_best(ctx)
    return b if name.endswith("agent") else _RL_NAMES.get(b, b)


@keys(
    tuple(
        f"rl.best.{q}"
        for q in (
            "loss_kwh",
            "gain_lo_kwh",
            "gain_hi_kwh",
            "failure_pct",
            "gap_closed_pct",
            "n_seeds",
        )
    ),
    "file",
)
def _rl_best_values(ctx, name):
    """The best agent against the best constant: IQM loss [kWh] (minus the gain), the
    gain's CI ends [kWh], failure rate [%], share of the best-constant-to-oracle IQM gap
    closed [%], training seeds."""
    s = _rl_summary(ctx)
    v = s[_rl_best(ctx)]
    q = name.split(".", 2)[2]
    if q == "gap_closed_pct":
        voi = s["oracle"]["iqm_energy_kwh"] - s["best_constant"]["iqm_energy_kwh"]
        return 100.0 * v["improvement_vs_best_constant_kwh"] / voi
    return {
        "loss_kwh": -v["improvement_vs_best_constant_kwh"],
        "gain_lo_kwh": v["improvement_vs_best_constant_ci95"][0],
        "gain_hi_kwh": v["improvement_vs_best_constant_ci95"][1],
        "failure_pct": 100.0 * v["failure_rate"],
        "n_seeds": v["n_seeds"],
    }[q]


@keys(
    tuple(
        f"rl.voi.{q}"
        for q in ("gain_kwh", "gain_lo_kwh", "gain_hi_kwh", "gain_pct", "mean_gain_pct")
    ),
    "file",
)
def _rl_voi(ctx, name):
    """Value of information, oracle minus best constant: IQM gain [kWh] and its CI (the
    unit-paired bootstrap of kpi.json), relative to the best constant's IQM and mean [%]."""
    s = _rl_summary(ctx)
    o, b = s["oracle"], s["best_constant"]
    r = _rl_kpi(ctx, "oracle")
    q = name.split(".", 2)[2]
    return {
        "gain_kwh": r["improvement_vs_best_constant_kwh"],
        "gain_lo_kwh": r["improvement_ci95_low"],
        "gain_hi_kwh": r["improvement_ci95_high"],
        "gain_pct": 100.0 * (o["iqm_energy_kwh"] / b["iqm_energy_kwh"] - 1),
        "mean_gain_pct": 100.0 * (o["mean_energy_kwh"] / b["mean_energy_kwh"] - 1),
    }[q]


RLC = "experiments/results/rl-commit"
RLG = "experiments/results/rl-commit-grid"
RLN = "experiments/results/rl-commit-grid-noise"
RLR = "experiments/results/rl-commit-grid-risk"
RLB = "experiments/results/rl-commit-binned"
#: key prefix -> (probe-then-commit results folder, its agent)
_COMMIT_RESULTS = {
    "rlc": (RLC, "ppo_commit"), "rlg": (RLG, "ppo_commit_grid"),
    "rln": (RLN, "ppo_commit_grid_noise"), "rlr": (RLR, "ppo_commit_grid_risk"),
    "rlb": (RLB, "ppo_commit_binned"),
}  # fmt: skip
#: the grid agents' prefixes (commit maps and full-fidelity flips)
_GRID_RESULTS = ("rlg", "rln", "rlr", "rlb")


@keys(
    tuple(f"{k}.gap_closed_pct.{pol}" for k, (_, a) in _COMMIT_RESULTS.items()
          for pol in (a, "ae_binned")),
    "file",
)  # fmt: skip
def _rlc_gap(ctx, name):
    """Share of the best-constant-to-oracle IQM gap that a policy of the probe-then-commit
    results closes [%] (``rlc``: ``experiments/results/rl-commit/summary.json``, ``rlg``:
    ``rl-commit-grid/``, ``rln``: ``rl-commit-grid-noise/``, ``rlr``:
    ``rl-commit-grid-risk/``, ``rlb``: ``rl-commit-binned/``)."""
    s = ctx.json(f"{_COMMIT_RESULTS[name.split('.', 1)[0]][0]}/summary.json")
    bc = s["best_constant"]["iqm_energy_kwh"]
    voi = s["oracle"]["iqm_energy_kwh"] - bc
    return 100.0 * (s[name.rsplit(".", 1)[1]]["iqm_energy_kwh"] - bc) / voi


def _commit_map_units(ctx, name, full=False):
    """``(units, seed keys)`` of the ``commit_map.json`` of the folder of key ``name``'s
    prefix: its held-out units (``full``: those of the full-fidelity probe) and the
    training seeds' keys of a unit's record."""
    u = ctx.json(f"{_COMMIT_RESULTS[name.split('.', 1)[0]][0]}/commit_map.json")
    u = u["full_fidelity"]["units"] if full else u["units"]
    return u, [k for k in u[0] if k.startswith("seed")]


@keys(tuple(f"{k}.commit_changes.{q}" for k in _GRID_RESULTS for q in ("min", "max")), "file")
def _rlg_changes(ctx, name):
    """Fewest / most held-out units (of the full-fidelity probe's) whose committed grid
    point differs between the surrogate and the full-fidelity probe, over the training
    seeds (``rlg``: ``experiments/results/rl-commit-grid/commit_map.json``, ``rln``:
    ``rl-commit-grid-noise/``, ``rlr``: ``rl-commit-grid-risk/``, ``rlb``:
    ``rl-commit-binned/``)."""
    u, seeds = _commit_map_units(ctx, name, full=True)
    n = [sum(r[k]["surrogate"] != r[k]["full"] for r in u) for k in seeds]
    return float(min(n) if name.endswith(".min") else max(n))


@keys(tuple(f"{k}.rule_agreement_pct" for k in _GRID_RESULTS), "file")
def _rlg_rule_agreement(ctx, name):
    """Share of a grid agent's held-out unit-runs on the surrogate (units x training
    seeds, ``<folder>/commit_map.json``) that it commits to the AE rule's set-point of
    the same unit [%]."""
    u, seeds = _commit_map_units(ctx, name)
    same = [r[k] == r["ae_binned"] for r in u for k in seeds]
    return 100.0 * sum(same) / len(same)


@keys(tuple(f"{k}.flips.{q}" for k in _GRID_RESULTS
             for q in ("to_fail", "to_fail_harder", "to_survive", "runs")), "file")  # fmt: skip
def _rlg_flips(ctx, name):
    """Of a grid agent's unit-runs in the full-fidelity check (seeds x units,
    ``<folder>/full/units.csv``; ``rlg``: ``ppo_commit_grid`` in ``rl-commit-grid/``,
    ``rln``: ``ppo_commit_grid_noise`` in ``rl-commit-grid-noise/``, ``rlr``:
    ``ppo_commit_grid_risk`` in ``rl-commit-grid-risk/``, ``rlb``: ``ppo_commit_binned``
    in ``rl-commit-binned/``): those that survive
    on the surrogate and fail at full fidelity, those of them whose full-fidelity probe
    committed the unit to a grid point of higher power (``commit_map.json``), those that
    fail on the surrogate and survive at full fidelity, and the unit-runs in all."""
    folder, policy = _COMMIT_RESULTS[name.split(".", 1)[0]]
    a, _ = _unit_runs(ctx, folder, policy)
    kind = name.rsplit(".", 1)[1]
    if kind == "runs":
        return float(len(a))
    if kind == "to_survive":
        return float((a["failed_surrogate"] & ~a["failed_full"]).sum())
    flips = a[~a["failed_surrogate"] & a["failed_full"]]
    if kind == "to_fail":
        return float(len(flips))
    return float((flips["power_full"] > flips["power_surrogate"]).sum())


def _unit_runs(ctx, folder, policy):
    """``experiments/rl_fidelity_loss.unit_runs`` of a grid folder (read once)."""
    sys.path.insert(0, os.path.join(ROOT, "experiments"))
    from rl_fidelity_loss import unit_runs

    return ctx.once(f"unit_runs:{folder}", lambda: unit_runs(os.path.join(ROOT, folder), policy))


_LOSS_KEYS = ("moved_runs", "moved_share_pct", "same_mean_kwh", "best_constant_mean_kwh",
              "same_fail_flips")  # fmt: skip


@keys(tuple(f"{k}.loss.{q}" for k in _GRID_RESULTS for q in _LOSS_KEYS), "file")
def _rlg_loss(ctx, name):
    """Where a grid agent's energy goes between the surrogate and the full simulator
    (``experiments/rl_fidelity_loss.py`` on ``<folder>/full/units.csv`` with
    ``commit_map.json``): the unit-runs the full-fidelity probe moved to another grid
    point, their share of the summed energy difference (full minus surrogate) [%], the
    mean difference of the others [kWh] and of the best constant on the same units
    [kWh], and the others that survive on the surrogate and fail at full fidelity."""
    folder, policy = _COMMIT_RESULTS[name.split(".", 1)[0]]
    runs = _unit_runs(ctx, folder, policy)  # puts experiments/ on the path
    from rl_fidelity_loss import fidelity_loss

    rec = ctx.once(f"loss:{folder}", lambda: fidelity_loss(None, policy, runs))
    return float(rec[name.rsplit(".", 1)[1]])


@key("rl.threshold_gain_kwh", "file")
def _rl_threshold(ctx):
    """IQM gain of the threshold baseline over the best constant [kWh]."""
    return _rl_kpi(ctx, "threshold")["improvement_vs_best_constant_kwh"]


@key("rl.eval_seeds", "file")
def _rl_eval_seeds(ctx):
    """Reset seeds of the learning curves' validation units, ``first-last``: from
    ``agents.train.EVAL_SEED_START``, as many as the curves' ``n_units``."""
    from agents.train import EVAL_SEED_START

    n = _rl_curve(ctx, _rl_best(ctx))[1]
    return f"{EVAL_SEED_START:,}-{EVAL_SEED_START + int(n) - 1:,}"


@key("rl.retention_agent_name", "file")
def _rl_ret_name(ctx):
    """The agent of the full-fidelity check (retention.json), as the doc writes it."""
    p = ctx.json(f"{RL}/full/retention.json")["policy"]
    return _RL_NAMES.get(p, p)


@keys(("rl.n_held_out", "rl.n_tuning_units"), "file")
def _rl_units(ctx, name):
    """Held-out evaluation units and baseline-tuning units (protocol.json seed ranges)."""
    p = ctx.json(f"{RL}/protocol.json")
    lo, hi = p["held_out_seeds" if "held_out" in name else "baseline_tuning_seeds"]
    return hi - lo + 1


@key("rl.retention_hours", "file")
def _rl_ret_hours(ctx):
    """Horizon of the full-fidelity check: steps times the step hours [h]."""
    return ctx.json(f"{RL}/full/retention.json")["max_episode_steps"] * (
        _env_physics().hours_per_step
    )


@keys(("rl.wall_min", "rl.train_min"), "file")
def _rl_wall(ctx, name):
    """Wall time of the results command, and of its training part (timings.json) [min]."""
    t = ctx.json(f"{RL}/timings.json")
    return (t["wall_s"] if name == "rl.wall_min" else t["train_wall_s"]) / 60.0


def _rl_curve(ctx, algo):
    """Mean over the training seeds of the validation energy per timestep
    (learning_curves/<algo>_seed*.csv): ``{timesteps: kWh}``."""

    def load():
        import glob

        import pandas as pd

        files = sorted(glob.glob(os.path.join(ROOT, RL, "learning_curves", f"{algo}_seed*.csv")))
        if not files:
            raise FileNotFoundError(f"no learning curves of {algo!r} in {RL}/learning_curves")
        d = pd.concat([pd.read_csv(f) for f in files])
        return d.groupby("timesteps")["energy_kwh_mean"].mean().to_dict(), d["n_units"].max()

    return ctx.once("curve:" + algo, load)


def _rl_curve_value(m, ctx):
    """``rl.curve.<algo>.<first|last|min|max|argmax_k|first_k|last_k|last_steps|n_units>``:
    the mean learning curve's first, last, smallest, largest value (to 1000 kWh) [kWh],
    where it peaks, starts and ends [thousand steps], its last point (the steps trained)
    and the validation units per point."""
    algo, q = m.groups()
    c, n_units = _rl_curve(ctx, algo)
    t = sorted(c)
    if q == "n_units":
        return int(n_units)
    if q == "last_steps":
        return int(t[-1])
    if q.endswith("_k"):
        at = {"first_k": t[0], "last_k": t[-1], "argmax_k": max(t, key=c.get)}[q]
        return at / 1000.0
    v = {"first": c[t[0]], "last": c[t[-1]], "min": min(c.values()), "max": max(c.values())}
    return round(v[q], -3)


@keys(
    tuple(f"rl.budget_k.{a}" for a in ("ppo", "ppo_framestack", "sac", "ppo_residual")),
    "code",
)
def _rl_budget(ctx, name):
    """Default training budget per run of ``experiments/rl_results.py`` [thousand steps]."""
    algo = name.rsplit(".", 1)[1]
    rl = _experiment_module("rl_results")
    return rl._timesteps(rl.DEFAULT_TIMESTEPS)[algo] / 1000.0


@keys(
    tuple(
        f"rl.default.{d}"
        for d in ("seeds", "units", "train_units", "full_units", "workers", "full_max_steps")
    ),
    "code",
)
def _rl_default(ctx, name):
    """A default of ``experiments/rl_results.py`` (its ``build_parser``)."""
    return _experiment_module("rl_results").build_parser().get_default(name.rsplit(".", 1)[1])


@key("rl.default.full_max_hours", "code")
def _rl_default_hours(ctx):
    """The default full-fidelity horizon of ``rl_results.py`` in hours [h]."""
    steps = _experiment_module("rl_results").build_parser().get_default("full_max_steps")
    return steps * _env_physics().hours_per_step


@key("rl.recurrent_cost", "code")
def _rl_cost(ctx):
    """Cost of a RecurrentPPO training step relative to PPO (``rl_results.STEP_COST``) [-]."""
    c = _experiment_module("rl_results").STEP_COST
    return c["recurrentppo"] / c["ppo"]


@key("hp.ppo_framestack.frame_stack", "code")
def _frame_stack(ctx):
    """``frame_stack`` of the v1 block of ``agents/hyperparams/ppo_framestack.yml``."""
    import yaml

    with open(os.path.join(ROOT, "agents", "hyperparams", "ppo_framestack.yml")) as f:
        return yaml.safe_load(f)["bigend/BearingWear-v1"]["frame_stack"]


@keys(
    ("hp.ppo_commit.n_timesteps", "hp.ppo_commit.n_envs", "hp.ppo_commit_grid.n_timesteps",
     "hp.ppo_commit_grid.n_envs", "hp.ppo_commit_grid.ent_coef",
     "hp.ppo_commit_grid_noise.n_timesteps", "hp.ppo_commit_grid_risk.n_timesteps",
     "hp.ppo_commit_binned.n_timesteps"),
    "code",
)  # fmt: skip
def _commit_hp(ctx, name):
    """Decisions per run, units per batch (and entropy coefficient) of the v1 block of
    ``agents/hyperparams/ppo_commit.yml`` / ``ppo_commit_grid.yml``."""
    import yaml

    _, variant, field = name.split(".")
    with open(os.path.join(ROOT, "agents", "hyperparams", f"{variant}.yml")) as f:
        return float(yaml.safe_load(f)["bigend/BearingWear-v1"][field])


@keys(("hp.ppo_commit_grid_risk.failure_price_kwh", "hp.ppo_commit_grid_risk.failure_cost_kwh"),
      "code")  # fmt: skip
def _commit_price(ctx, name):
    """``ppo_commit_grid_risk``'s training-time price of a failure (its
    ``ProbeThenCommit`` wrapper's ``failure_price_kwh``) and the whole cost of a failure in
    its training, with the env's own ``failure_penalty_kwh`` [kWh]."""
    from agents.train import load_hyperparams
    from envs.backend import EnvPhysics

    w = load_hyperparams("ppo_commit_grid_risk")["env_wrapper"][0]
    price = float(w["agents.policies.ProbeThenCommit"]["failure_price_kwh"])
    if name.endswith("price_kwh"):
        return price
    return price + EnvPhysics().failure_penalty_kwh


@key("eval.thresholds", "code")
def _eval_thresholds(ctx):
    """The threshold baseline's tuning grid (``baselines.DEFAULT_THRESHOLDS``) [-]."""
    from agents.evaluation.baselines import DEFAULT_THRESHOLDS

    return ", ".join(f"{t:g}" for t in DEFAULT_THRESHOLDS)


@key("env.mid_speed_rpm", "code")
def _mid_speed(ctx):
    """Mid speed of the action's range [rpm]."""
    return sum(_env_physics().speed_range_rpm) / 2


@key("env.mid_load_nm", "code")
def _mid_load(ctx):
    """Mid load of the action's range [N m]."""
    return sum(_env_physics().load_range_nm) / 2


# ---- the decision problem (docs/evaluation.md; kind "file")


@keys(("decision.wall_min", "decision.best.failure_pct"), "file")
def _decision_misc(ctx, name):
    """Wall time of decision_problem.py [min]; failure share of the best population constant
    by energy [%]."""
    d = ctx.json(DECISION)
    if name == "decision.wall_min":
        return d["wall_s"] / 60.0
    return 100.0 * d["value_of_information"]["by_energy"]["best_constant"]["failure_rate"]


# ---- the surrogate (docs/surrogate.md)

SURR_FID = "experiments/results/surrogate/fidelity.json"
SURR_TR = "experiments/results/surrogate/transfer.json"


def _axis_text(v, scale, fmt):
    """``n, lo-hi`` of an axis, with ``(geometric)`` for a geometric one [scaled units]."""
    import numpy as np

    a = np.asarray(v, dtype=float)
    lo, hi = fmt.format(a[0] * scale), fmt.format(a[-1] * scale)
    geo = a.size > 2 and np.allclose(np.diff(np.log(a)), np.log(a[1] / a[0]), rtol=1e-6)
    return f"{a.size}, {lo}-{hi}" + (" (geometric)" if geo else "")


@key("surrogate.grid_table", "code")
def _grid_table(ctx):
    """The table of the response-table grids (``envs.surrogate.GRIDS``)."""
    from envs.surrogate import GRIDS

    g = GRIDS["default"]

    def listed(ax):  # uneven axes: every node
        return f"{len(ax)}: " + ", ".join(f"{v:g}" for v in ax)

    row = [
        listed(g.speed_rpm),
        listed(g.load_nm),
        _axis_text(g.clearance, 1e6, "{:.0f}"),
        _axis_text(g.viscosity, 1, "{:g}"),
        _axis_text(g.roughness, 1e6, "{:.2f}"),
        str(g.n_nodes),
    ]
    c = GRIDS["coarse"]
    coarse = [str(len(x)) for x in (c.speed_rpm, c.load_nm, c.clearance, c.viscosity, c.roughness)]
    return (
        "| grid | speed [rpm] | load [N m] | clearance [um] | viscosity [Pa s] | "
        "roughness [um] | nodes |\n"
        "|---|---|---|---|---|---|---|\n"
        f"| `default` | {' | '.join(row)} |\n"
        f"| `coarse` (tests) | {' | '.join(coarse)} | {c.n_nodes} |\n"
    )


@key("surrogate.default_key", "code")
def _default_key(ctx):
    """Key of the default table for the current code (``ResponseTable.cache_key``)."""
    from envs.backend import EnvPhysics
    from envs.surrogate import GRIDS, ResponseTable

    return ResponseTable.cache_key(GRIDS["default"], EnvPhysics())


@keys(("surrogate.bank.default", "surrogate.bank.coarse"), "code")
def _bank(ctx, name):
    """Feature bank per node, ``structures x windows`` (the nominal one plus
    ``n_structures``)."""
    from envs.surrogate import GRIDS

    g = GRIDS[name.rsplit(".", 1)[1]]
    return f"{1 + g.n_structures} x {g.n_windows}"


@keys(("surrogate.hmin_n_states", "surrogate.hmin_n_over"), "file")
def _hmin_states(ctx, name):
    """Off-node default-grid states of fidelity.json's h_min checks, all together, and how
    many of them are over 3 % off."""
    d = ctx.json(SURR_FID)
    recs = [d["default_off_nodes"]["hmin_rel_err"], *d["default_hmin_off_nodes"].values()]
    return sum(r["n" if name.endswith("states") else "n_over_3pct"] for r in recs)


@keys(
    (
        "surrogate.transfer.vs_constant_pct",
        "surrogate.transfer.ci_lo_pct",
        "surrogate.transfer.ci_hi_pct",
        "surrogate.transfer.bound_pct",
        "surrogate.transfer.wall_min",
    ),
    "file",
)
def _transfer(ctx, name):
    """transfer.json: how much the full-fidelity regressor beats the constant [%], the RMSE
    ratio's CI as a loss [%], the bound as a loss [%], the wall time [min]."""
    t = ctx.json(SURR_TR)
    q = name.rsplit(".", 1)[1]
    return {
        "vs_constant_pct": 100.0
        * (1 - t["rmse_um"]["full_trained"] / t["rmse_um"]["constant_full_train_mean"]),
        "ci_lo_pct": 100.0 * (t["ratio_ci95"][0] - 1),
        "ci_hi_pct": 100.0 * (t["ratio_ci95"][1] - 1),
        "bound_pct": 100.0 * (t["max_ratio"] - 1),
        "wall_min": t["wall_s"] / 60.0,
    }[q]


@key("surrogate.transfer.setpoints", "file")
def _transfer_sp(ctx):
    """Held set-points of the transfer runs, ``a/b, c/d or e/f`` [rpm/N m]."""
    sp = [f"{s:.0f}/{l:.0f}" for s, l in ctx.json(SURR_TR)["held_setpoints"]]
    return ", ".join(sp[:-1]) + " or " + sp[-1] if len(sp) > 1 else sp[0]


@key("surrogate.fidelity.wall_min", "file")
def _fid_wall(ctx):
    """Wall time of surrogate_fidelity.py [min]."""
    return ctx.json(SURR_FID)["wall_s"] / 60.0


# ---- the code's constants and cheap computations (kind "code")

_ENV_FIELDS = {
    "env.hours_per_step": "hours_per_step",
    "env.failure_penalty_kwh": "failure_penalty_kwh",
    "env.clearance_limit_ratio": "clearance_limit_ratio",
    "env.film_collapse_ratio": "film_collapse_ratio",
    "env.wear_coefficient": "wear_coefficient",
    "env.wear_acceleration": "wear_acceleration",
    "env.oil_drain_h": "oil_drain_h",
    "env.contamination_rate_per_kh": "contamination_rate_per_kh",
    "env.contamination_jump_mean": "contamination_jump_mean",
    "env.contamination_tau_h": "contamination_tau_h",
    "env.n_cycles": "n_cycles",
    "env.fs_hz": "fs",
}


@keys(tuple(_ENV_FIELDS), "code")
def _env_field(ctx, name):
    """A field of ``envs.backend.EnvPhysics()`` (the v1 defaults)."""
    return getattr(_env_physics(), _ENV_FIELDS[name])


@keys(("env.speed_min_rpm", "env.speed_max_rpm", "env.load_min_nm", "env.load_max_nm"), "code")
def _env_range(ctx, name):
    """Ends of the action's set-point ranges (``EnvPhysics``)."""
    p = _env_physics()
    r = p.speed_range_rpm if "speed" in name else p.load_range_nm
    return r[0] if "min" in name else r[1]


@key("env.mid_power_kw", "code")
def _mid_power(ctx):
    """Brake power at the mid set-point of the action ranges [kW]."""
    p = _env_physics()
    n = sum(p.speed_range_rpm) / 2
    t = sum(p.load_range_nm) / 2
    return t * n * math.pi / 30.0 / 1e3


@key("env.penalty_hours_mid", "code")
def _penalty_hours(ctx):
    """The failure penalty in hours of delivered energy at the mid set-point [h]."""
    return _env_physics().failure_penalty_kwh / _mid_power(ctx)


@key("env.oil_ageing_pct", "code")
def _oil_ageing(ctx):
    """Rise of the wear coefficient over one drain interval [%]."""
    return 100.0 * _env_physics().oil_ageing


@key("env.life_mean_factor", "code")
def _life_mean_factor(ctx):
    """Time mean over a drain interval T of the expected wear factor
    ``E[m] = a(t) (1 + X_inf (1 - exp(-t/tau)))``, ``a = 1 + ageing t/T``,
    ``X_inf = lambda J tau`` (oil change at t = 0 removes the contamination) [-]."""
    from scipy.integrate import quad

    p = _env_physics()
    T, tau = p.oil_drain_h, p.contamination_tau_h
    x_inf = p.contamination_rate_per_kh / 1000.0 * p.contamination_jump_mean * tau
    f = lambda t: (1 + p.oil_ageing * t / T) * (1 + x_inf * (1 - math.exp(-t / tau)))  # noqa: E731
    return quad(f, 0.0, T)[0] / T


def _unit_range(field, scale):
    from envs.backend import UNIT_RANGES

    return tuple(v * scale for v in UNIT_RANGES[field])


@keys(
    (
        "unit.clearance_um",
        "unit.viscosity_mpas",
        "unit.roughness_um",
        "unit.wear_multiplier",
    ),
    "code",
)
def _unit_draw(ctx, name):
    """Range of the per-unit draw at reset (``envs.backend.UNIT_RANGES``), ``lo-hi``."""
    field, scale, fmt = {
        "unit.clearance_um": ("clearance", 1e6, "{:.0f}-{:.0f}"),
        "unit.viscosity_mpas": ("viscosity", 1e3, "{:.0f}-{:.0f}"),
        "unit.roughness_um": ("roughness", 1e6, "{:.2f}-{:.2f}"),
        "unit.wear_multiplier": ("wear_multiplier", 1.0, "{:g}, {:g}"),
    }[name]
    return fmt.format(*_unit_range(field, scale))


@keys(
    (
        "shell.bimetal.lining_hv",
        "shell.trimetal.overlay_hv",
        "shell.trimetal.lining_hv",
        "shell.bimetal.lining_um",
        "shell.trimetal.overlay_um",
        "shell.trimetal.lining_um",
    ),
    "code",
)
def _shell(ctx, name):
    """Layer hardness [HV] or thickness [um] of a shell (``envs.degradation.SHELLS``)."""
    from envs.degradation import SHELLS

    _, shell, what = name.split(".")
    layer, unit = what.rsplit("_", 1)
    lay = next(x for x in SHELLS[shell] if x.name == layer)
    return lay.hardness_hv if unit == "hv" else lay.thickness * 1e6


@key("env.nominal_life_h", "code")
def _nominal_life(ctx):
    """``info["rul_h"]`` at reset of the benchmark's nominal unit, default table [h]."""
    return _nominal(ctx)["rul_h"]


@key("env.nominal_life_failure", "code")
def _nominal_failure(ctx):
    """``info["failure_mode_next"]`` of the nominal unit at reset."""
    return (
        _nominal(ctx)["failure_mode_next"]
        .replace("_wear_through", " wear-through")
        .replace("_", " ")
    )


def _nominal(ctx):
    def go():
        import gymnasium as gym

        import envs  # noqa: F401
        from envs.bench import NOMINAL_UNIT

        env = gym.make(envs.ENV_ID, surrogate_grid="default")
        _, info = env.reset(seed=0, options=NOMINAL_UNIT)
        return info

    return ctx.once("nominal", go)


@keys(("code.max_episode_steps", "code.max_episode_hours"), "code")
def _max_steps(ctx, name):
    """``max_episode_steps`` of the v1 registration, and times the step hours [h]."""
    import gymnasium as gym

    import envs

    n = gym.spec(envs.ENV_ID).max_episode_steps
    return n if name.endswith("steps") else n * _env_physics().hours_per_step


@key("code.default_table_mb", "code")
def _table_mb(ctx):
    """Size of the shipped default surrogate table [MB]."""
    return os.path.getsize(os.path.join(ROOT, "envs", "data", "surrogate-default.npz")) / 1e6


def _preset(name="paper"):
    from simulator.params import get_preset

    return get_preset(name)


def _u_bound(rpm):
    """Held-speed kinematic bound of the sliding speed ``R_b w (1 + R/b)`` [m/s]."""
    p = _preset()
    w = rpm * math.pi / 30.0
    return p.bearing.radius * w * (1 + p.engine.crank_radius / p.engine.rod_length)


@keys(("code.u_bound_3000", "code.u_bound_2000"), "code")
def _u_bound_key(ctx, name):
    """Closed form ``R_b w (1 + R/b)`` at the set speed [m/s]."""
    return _u_bound(float(name.rsplit("_", 1)[1]))


@key("code.u_bound_315rads", "code")
def _u_bound_315(ctx):
    """``R_b w (1 + R/b)`` at Table II's 315 rad/s [m/s]."""
    return _u_bound(315.0 * 30.0 / math.pi)


@key("code.paper_u_above_bound_pct", "code")
def _paper_u_above(ctx):
    """How far the paper's U_max at 3000 rpm lies above the held-speed bound [%]."""
    from simulator.study.conditions import PAPER_U_MAX

    return 100.0 * (PAPER_U_MAX[3000] / _u_bound(3000.0) - 1)


@keys(("t3.paper.u2000_vs_paper_pct", "t3.paper.u3000_vs_paper_pct"), "study")
def _u_vs_paper(ctx, name):
    """|ours / paper - 1| of U_max at 80 N m / 200 um (paper preset) [%]."""
    from simulator.study.conditions import PAPER_U_MAX

    rpm = int(name.split(".")[2][1:5])
    ours = _row_at(ctx, "paper", rpm, 80, 200)["U_max_m_s"]
    return 100.0 * abs(ours / PAPER_U_MAX[rpm] - 1)


@key("t3.paper.u3000_vs_bound_pct", "study")
def _u_vs_bound(ctx):
    """U_max at 3000 rpm / 80 N m / 200 um (paper preset) over the held-speed bound [%]."""
    return 100.0 * (_row_at(ctx, "paper", 3000, 80, 200)["U_max_m_s"] / _u_bound(3000.0) - 1)


@key("code.h_paper_gpa", "code")
def _h_paper(ctx):
    """The paper's 186 HV in pascals, ``HV x 9.80665 MPa`` [GPa]."""
    return _preset().surface.hardness_pa / 1e9


@key("code.k_over_h", "code")
def _k_over_h(ctx):
    """Paper preset ``K / H`` [m^2/N]."""
    s = _preset().surface
    return s.wear_coefficient / s.hardness_pa


@key("code.k_over_h_mm3_nm", "code")
def _k_over_h_mm3(ctx):
    """Paper preset ``K / H`` in mm^3/(N m) [-]."""
    return _k_over_h(ctx) * 1e9


@key("code.eq28_1kn_10ms", "code")
def _eq28_example(ctx):
    """``(K/H) F U`` for 1 kN sliding at 10 m/s [mm^3/s]."""
    return _k_over_h(ctx) * 1e3 * 10.0 * 1e9


@key("code.eq28_literal_1kn_10ms", "code")
def _eq28_literal(ctx):
    """The printed constants taken literally, ``7e-3 x F x U / 186`` [mm^3/s]."""
    s = _preset().surface
    return s.wear_coefficient * 1e3 * 10.0 / s.hardness_hv


@key("code.finite_ld_range", "code")
def _finite_ld(ctx):
    """L/D range of the finite-film table, ``lo-hi``."""
    from simulator.bearing import film_finite_table as ft

    return f"{ft._FT_LAM[0]:.1f}-{ft._FT_LAM[-1]:.1f}"


@keys(
    (
        "ft.size_kb",
        "ft.u_max",
        "ft.n_u",
        "ft.du",
        "ft.n_old",
        "ft.n_delta",
        "ft.d_step_mid_deg",
        "ft.d_step_end_deg",
        "ft.n_ld",
        "ft.eps_ref",
        "ft.last_eps_m1",
        "ft.last_eps_m2",
        "ft.last_eps_m4",
        "ft.m_max",
    ),
    "code",
)
def _ft(ctx, name):
    """The finite-film table's grid (``simulator.bearing.film_finite_table``): file size
    [kB], u = -ln(1 - eps) nodes, delta nodes and their steps [deg], L/D nodes, the theta
    refinement ``_finite_grid_factor`` (its reference eps, the last node eps per factor)."""
    import numpy as np

    from simulator.bearing import film_finite_table as ft

    what = name.split(".", 1)[1]
    eps = 1.0 - np.exp(-ft._FT_U)
    fac = np.array([ft._finite_grid_factor(e) for e in eps])
    if what.startswith("last_eps_m"):
        return float(eps[fac == int(what[len("last_eps_m") :])].max())
    d = np.degrees(np.diff(ft._FT_D))
    return {
        "size_kb": os.path.getsize(os.path.join(ROOT, "simulator", "bearing", "finite_table.npz"))
        / 1e3,
        "u_max": float(ft._FT_U[-1]),
        "n_u": int(ft._FT_U.size),
        "du": ft._FT_DU,
        "n_old": int(np.sum(ft._FT_U <= 3.9 + 1e-9)),
        "n_delta": int(ft._FT_D.size),
        "d_step_mid_deg": float(d.min()),
        "d_step_end_deg": float(d.max()),
        "n_ld": int(ft._FT_LAM.size),
        "eps_ref": 1.0 - math.exp(-3.9),
        "m_max": int(fac.max()),
    }[what]


@key("code.finite_eps_max", "code")
def _finite_eps(ctx):
    """Last eccentricity node of the finite-film table [-]."""
    from simulator.bearing.film_finite_table import FINITE_EPS_MAX

    return FINITE_EPS_MAX


@key("code.study_output_deg", "code")
def _study_deg(ctx):
    """Output step of the study's conditions, 720 / points per cycle [deg]."""
    from simulator.vibration.monitoring import VIBRATION_POINTS_PER_CYCLE

    return 720.0 / VIBRATION_POINTS_PER_CYCLE


@key("code.study_knock_seeds", "code")
def _study_seeds(ctx):
    """Default vibration seeds of the knock column (``simulate_condition``)."""
    import inspect

    from simulator.study.conditions import simulate_condition

    return inspect.signature(simulate_condition).parameters["knock_seeds"].default


# ---- engine constants and closed forms


@keys(
    (
        "eng.l_over_d",
        "eng.b1_from_big_end_m",
        "eng.displacement_cm3",
        "eng.piston_area_m2",
        "eng.swept_cyl_cm3",
        "eng.yp0_m",
        "eng.m_uu_kg",
        "eng.m_vv_kg",
        "eng.vd_cm3",
    ),
    "code",
)
def _engine(ctx, name):
    """Derived engine and bearing geometry of the paper preset (``EngineParams``,
    ``BearingParams``; mass matrix ``rod_mass_matrix`` at TDC, u = 0)."""
    from simulator.engine.kinematics import rod_mass_matrix

    p = _preset()
    e, b = p.engine, p.bearing
    what = name.split(".", 1)[1]
    if what in ("m_uu_kg", "m_vv_kg"):
        m = rod_mass_matrix(
            0.0, e.rod_length, e.rod_com / e.rod_length, e.piston_mass, e.rod_mass, e.rod_inertia
        )
        return m[0] if what == "m_uu_kg" else m[2]
    return {
        "l_over_d": b.length / (2 * b.radius),
        "b1_from_big_end_m": e.rod_length - e.rod_com,
        "displacement_cm3": e.displacement * 1e6,
        "vd_cm3": e.displacement * 1e6,
        "piston_area_m2": e.piston_area,
        "swept_cyl_cm3": e.displacement_cyl * 1e6,
        "yp0_m": e.crank_radius + e.rod_length,
    }[what]


def _pressure(preset, rpm, load):
    from simulator.engine.combustion import calibrate_pressure
    from simulator.params import OperatingPoint

    p = _preset(preset)
    return calibrate_pressure(OperatingPoint(rpm, load), p.engine, p.combustion, p.friction), p


def _comb(m):
    """``comb.<preset>.<rpm>.<load>.<peak_bar|peak_deg|fuel_mg|pivc_bar|imep_bar>``: the
    calibrated cylinder pressure (``calibrate_pressure``) of a preset's gamma."""
    pres, p = _pressure(m.group(1), float(m.group(2)), float(m.group(3)))
    return {
        "peak_bar": pres.peak / 1e5,
        "peak_deg": pres.peak_deg,
        "fuel_mg": pres.fuel_mass * 1e6,
        "pivc_bar": pres.p_intake / 1e5,
        "imep_bar": pres.imep(p.engine) / 1e5,
    }[m.group(4)]


def _fric(m):
    """``fric.<rpm>.<torque_nm|fmep_bar>``: eq 7 at a speed, and its FMEP ``4 pi T / V_d``."""
    from simulator.engine.combustion import friction_torque

    p = _preset()
    t = float(friction_torque(float(m.group(1)) * math.pi / 30, p.friction, p.engine))
    return t if m.group(2) == "torque_nm" else t * 4 * math.pi / p.engine.displacement / 1e5


@key("code.pivc_range_bar", "code")
def _pivc_range(ctx):
    """p_ivc over the 27 conditions' speeds and loads, paper preset, ``lo-hi`` [bar]."""
    v = [
        _pressure("paper", s, l)[0].p_intake / 1e5
        for s in (1500, 2000, 3000)
        for l in (50, 80, 110)
    ]
    return f"{min(v):.2f}-{max(v):.2f}"


@key("code.pivc_range_3000_bar", "code")
def _pivc_range_3000(ctx):
    """p_ivc at 3000 rpm, 50-110 N m, paper preset, ``lo-hi`` [bar]."""
    v = [_pressure("paper", 3000, l)[0].p_intake / 1e5 for l in (50, 80, 110)]
    return f"{min(v):.2f}-{max(v):.2f}"


@key("code.dyno_hz", "code")
def _dyno_hz(ctx):
    """Natural frequency of the speed loop, ``sqrt(k_i / I_c) / 2 pi`` [Hz]."""
    p = _preset()
    return math.sqrt(p.control.ki / p.engine.crank_inertia) / (2 * math.pi)


@keys(("code.theta0.1500", "code.theta0.2000", "code.theta0.3000"), "code")
def _theta0(ctx, name):
    """Initial crank speed whose rigid-engine cycle mean is the set-point, paper preset,
    80 N m (``simulate``'s ``_initial_speed``) [rad/s]."""
    import numpy as np

    from simulator.dynamics.param_vector import parameter_vector
    from simulator.engine.rigid import _initial_speed, rigid_grid
    from simulator.params import OperatingPoint

    rpm = float(name.rsplit(".", 1)[1])
    op = OperatingPoint(rpm, 80.0)
    pres, p = _pressure("paper", rpm, 80.0)
    table = np.ascontiguousarray(pres.p)
    P = parameter_vector(p, op)
    g = rigid_grid(0.0, 4.0 * math.pi / 360, 360, P, table)
    return _initial_speed(P, table, op.omega, 360, g)


@key("code.dead_centre_speed_ratio", "code")
def _dc_ratio(ctx):
    """Relative over summed surface speed at the dead centres, ``(1 + R/b)/(1 - R/b)``."""
    e = _preset().engine
    r = e.crank_radius / e.rod_length
    return (1 + r) / (1 - r)


@keys(("code.output_deg", "code.output_points"), "code")
def _out_deg(ctx, name):
    """Output grid of the reported cycle (``SolverParams.points_per_cycle``)."""
    n = _preset().solver.points_per_cycle
    return 720.0 / n if name.endswith("deg") else n


@key("code.env_rtol", "code")
def _env_rtol(ctx):
    """Relative tolerance of the env's full fidelity (``unit_params_to_sim``)."""
    import inspect

    from envs.backend import unit_params_to_sim

    return inspect.signature(unit_params_to_sim).parameters["rtol"].default


@keys(("code.env_lead_deg", "code.env_cycles_per_step"), "code")
def _env_lead(ctx, name):
    """Warm-start lead of the env's full fidelity [deg] and cycles per step (lead + 720)."""
    from envs.backend import WARM_LEAD_DEG

    return WARM_LEAD_DEG if name.endswith("deg") else (WARM_LEAD_DEG + 720.0) / 720.0


# ---- contact, Greenwood-Tripp, wear constants


@keys(
    (
        "gt.k_gt",
        "gt.e_star_gpa",
        "gt.pscale_mpa",
        "gt.table_n",
        "gt.lambda_max",
        "gt.f6_over_f0",
        "gt.fit_worst_pct",
        "gt.fit_ratio_2.5",
        "gt.fit_ratio_3",
        "gt.fit_ratio_3.5",
        "gt.sigma_um",
    ),
    "code",
)
def _gt(ctx, name):
    """Greenwood-Tripp constants of the default preset's surface and the exact F_5/2
    against the common fit (``simulator.bearing.contact``)."""
    import numpy as np

    from simulator import layout
    from simulator.bearing.contact import GT_LAMBDA_MAX, gt_f52, gt_f52_fit

    s = _preset("default").surface
    what = name.split(".", 1)[1]
    if what.startswith("fit_ratio_"):
        lam = float(what.rsplit("_", 1)[1])
        return float(gt_f52_fit(lam) / gt_f52(lam))
    if what == "fit_worst_pct":
        lam = np.linspace(0.0, 2.0, 2001)
        return float(np.max(np.abs(gt_f52_fit(lam) / gt_f52(lam) - 1))) * 100
    return {
        "k_gt": s.gt_constant,
        "e_star_gpa": s.e_star / 1e9,
        "pscale_mpa": s.gt_constant * s.e_star / 1e6,
        "table_n": layout.GT_TABLE_N,
        "lambda_max": GT_LAMBDA_MAX,
        "f6_over_f0": float(gt_f52(GT_LAMBDA_MAX) / gt_f52(0.0)),
        "sigma_um": s.roughness * 1e6,
    }[what]


@key("gt.fit_worst_at", "code")
def _gt_worst_at(ctx):
    """Where the fit's relative error on 0 <= lambda <= 2 is largest [-]."""
    import numpy as np

    from simulator.bearing.contact import gt_f52, gt_f52_fit

    lam = np.linspace(0.0, 2.0, 2001)
    return float(lam[np.argmax(np.abs(gt_f52_fit(lam) / gt_f52(lam) - 1))])


def _param(m):
    """``param.<preset>.<section>.<field>[*scale]``: a field of ``get_preset(preset)``."""
    p = getattr(_preset(m.group(1)), m.group(2))
    v = getattr(p, m.group(3))
    return v * float(m.group(4)) if m.group(4) else v


# ---- film models (cheap closed forms and table look-ups)


def _steady_force(model, eps, l_over_d=None):
    """|F| of a film model under pure rotation of the journal (omega_j = 1, omega_b = 0)
    at the paper bearing (or at ``l_over_d``)."""
    from simulator.bearing.films import MODEL_IDS, film_force

    b = _preset().bearing
    L = b.length if l_over_d is None else l_over_d * 2 * b.radius
    f = film_force(
        MODEL_IDS[model],
        eps * b.clearance,
        0.0,
        0.0,
        0.0,
        1.0,
        0.0,
        b.radius,
        L,
        b.clearance,
        b.viscosity,
    )
    return math.hypot(f[0], f[1])


def _film_ratio(m):
    """``film.ratio.<short|long>.<eps>``: steady load of a closed form over ``finite`` at
    the paper bearing (L/D 0.42), pure rotation [-]."""
    eps = float(m.group(2))
    return _steady_force(m.group(1), eps) / _steady_force("finite", eps)


def _paper_nd(eps, E, G):
    """``paper_long_force`` and ``long`` in units mu w R^3 L / c^2 at the paper bearing,
    e along +x, eps_dot = E w / 2, gamma_dot = G w / 2 (w = omega_j, omega_b = 0)."""
    import numpy as np

    from simulator.bearing.film_closed_form import paper_long_force
    from simulator.bearing.films import MODEL_IDS, film_force

    b = _preset().bearing
    R, L, C, MU = b.radius, b.length, b.clearance, b.viscosity
    w = 100.0
    ex = eps * C
    dex = 0.5 * E * w * C
    dey = ex * 0.5 * G * w
    sc = MU * w * R**3 * L / C**2
    fp = np.array(paper_long_force(ex, 0.0, dex, dey, w, 0.0, R, L, C, MU, False)) / sc
    fl = np.array(film_force(MODEL_IDS["long"], ex, 0.0, dex, dey, w, 0.0, R, L, C, MU)) / sc
    return fp, fl


@key("film.paper_approach_pct", "code")
def _paper_approach(ctx):
    """|paper eqs 19-20 - long| / |long| over the 24 approaching states eps (0.3, 0.5,
    0.7, 0.9) x E (0.1, 0.5, 1) x G (0, 0.3), ``lo-hi`` [%]."""
    import numpy as np

    r = []
    for eps in (0.3, 0.5, 0.7, 0.9):
        for E in (0.1, 0.5, 1.0):
            for G in (0.0, 0.3):
                fp, fl = _paper_nd(eps, E, G)
                r.append(100 * np.linalg.norm(fp - fl) / np.linalg.norm(fl))
    return f"{min(r):.1f}-{max(r):.1f}"


@keys(("film.paper_sep_radial", "film.paper_sep_long_abs"), "code")
def _paper_sep(ctx, name):
    """Separating journal, eps 0.8, E -0.5, G 0.3: the printed eq 21's radial force
    (outward) and |F| of ``long`` (the positive pressure) [mu w R^3 L / c^2]."""
    import numpy as np

    fp, fl = _paper_nd(0.8, -0.5, 0.3)
    return float(fp[0]) if name.endswith("radial") else float(np.linalg.norm(fl))


def _attr(m):
    """``attr:<module>.<name>[.<attr>...]``: a module attribute of the project; a
    dataclass on the way is instantiated with its defaults (``MaskerParams.snr_db``)."""
    import dataclasses
    import importlib

    parts = m.group(1).split(".")
    for i in range(len(parts) - 1, 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:i]))
        except ModuleNotFoundError:
            continue
        for p in parts[i:]:
            if isinstance(obj, type) and dataclasses.is_dataclass(obj):
                obj = obj()
            if isinstance(obj, dict):
                obj = obj[p]
            else:
                obj = obj[int(p)] if p.isdigit() and not hasattr(obj, p) else getattr(obj, p)
        return obj
    raise KeyError(f"no module in {m.group(1)!r}")


def _attr_scaled(m):
    """``attr:<dotted>*<scale>``: as ``attr:`` times a number (unit change)."""
    v = _attr(m)
    return v * float(m.group(2)) if m.group(2) else v


@key("code.max_intake_bar", "code")
def _max_intake(ctx):
    """Largest intake pressure ``calibrate_pressure`` accepts [bar]."""
    from simulator.engine.combustion import MAX_INTAKE_PRESSURE

    return MAX_INTAKE_PRESSURE / 1e5


@keys(("vib.n_modes", "vib.zeta_range_pct", "vib.freq_range_khz"), "code")
def _vib_structure(ctx, name):
    """The nominal synthesised structure (``Structure.nominal()``): modes, damping range
    [%], natural-frequency range [kHz]."""
    from simulator.vibration.structure import Structure

    st = Structure.nominal()
    if name.endswith("n_modes"):
        return st.n_modes
    if name.endswith("zeta_range_pct"):
        return f"{100 * st.zeta.min():g}-{100 * st.zeta.max():g}"
    return f"{st.freq_hz.min() / 1e3:.2f}-{st.freq_hz.max() / 1e3:.1f}"


@keys(
    ("vib.zeta_min_pct", "vib.zeta_max_pct") + tuple(f"vib.cyl_gain.{i}" for i in range(4)), "code"
)
def _vib_nominal(ctx, name):
    """The nominal structure's damping ends [%] and cylinder gains (``Structure.nominal``)."""
    from simulator.vibration.structure import Structure

    st = Structure.nominal()
    if name.startswith("vib.cyl_gain."):
        return float(st.cylinder_gain[int(name.rsplit(".", 1)[1])])
    return 100 * float(st.zeta.min() if "min" in name else st.zeta.max())


@keys(("vib.modal_mode_khz", "vib.modal_band_khz"), "code")
def _vib_modal(ctx, name):
    """``select_band(..., method="modal")`` of the nominal structure: the mode of largest
    bearing-path residue [kHz] and its band ``lo-hi`` [kHz] (no simulation)."""
    import numpy as np

    from simulator.vibration.monitoring import select_band
    from simulator.vibration.structure import Structure

    st = Structure.nominal()
    sel = select_band(st, np.random.default_rng(0), method="modal")
    if name.endswith("band_khz"):
        return f"{sel.band_hz[0] / 1e3:.2f}-{sel.band_hz[1] / 1e3:.2f}"
    r = np.abs(st.residues[:2]).sum(axis=0)
    return float(st.freq_hz[int(np.argmax(r))]) / 1e3


@keys(("vib.n_knock_seeds", "vib.knock_seed_range", "vib.nominal_band_khz"), "code")
def _vib_knock(ctx, name):
    """Seeds of ``knock_indicator`` (``KNOCK_SEEDS``) and ``NOMINAL_BAND_HZ`` [kHz]."""
    from simulator.vibration.monitoring import KNOCK_SEEDS, NOMINAL_BAND_HZ

    if name.endswith("n_knock_seeds"):
        return len(KNOCK_SEEDS)
    if name.endswith("seed_range"):
        return f"{min(KNOCK_SEEDS)}-{max(KNOCK_SEEDS)}"
    return f"{NOMINAL_BAND_HZ[0] / 1e3:.1f}-{NOMINAL_BAND_HZ[1] / 1e3:.1f}"


@keys(
    ("code.reynolds_steps_per_cycle", "code.reynolds_cap_gap", "code.solve_reynolds_grid"), "code"
)
def _reynolds_defaults(ctx, name):
    """The FD film in the loop: RK4 steps per 720 deg, ``1 - REYNOLDS_EPS_CAP``; and the
    default grid of ``solve_reynolds``."""
    import inspect

    from simulator.bearing import reynolds_film as rf
    from simulator.bearing.reynolds import solve_reynolds

    if name.endswith("steps_per_cycle"):
        return round(720.0 / rf.REYNOLDS_STEP_DEG)
    if name.endswith("cap_gap"):
        return 1.0 - rf.REYNOLDS_EPS_CAP
    par = inspect.signature(solve_reynolds).parameters
    return f"{par['n_theta'].default} x {par['n_z'].default}"


@keys(
    (
        "code.structure_variation",
        "code.select_band_records",
        "code.select_band_cycles",
        "code.bearing_gain_db",
    ),
    "code",
)
def _vib_defaults(ctx, name):
    """Defaults of ``Structure.sample`` (variation) and ``select_band`` (records, cycles);
    the bearing gain in dB, ``20 log10(gain)``."""
    import inspect

    from simulator.vibration.monitoring import select_band
    from simulator.vibration.structure import MaskerParams, Structure

    if name.endswith("bearing_gain_db"):
        return 20 * math.log10(MaskerParams().bearing_gain)
    if name.endswith("variation"):
        return inspect.signature(Structure.sample).parameters["variation"].default
    par = inspect.signature(select_band).parameters
    return par["n_records" if name.endswith("records") else "n_cycles"].default


@key("vib.n_features", "code")
def _n_features(ctx):
    """Length of the named feature vector (``FEATURE_NAMES``)."""
    from simulator.vibration.features import FEATURE_NAMES

    return len(FEATURE_NAMES)


# ---- benchmark JSON (kind "file")


@keys(
    (
        "bench.hmin_rel_coupled_vs_reference",
        "bench.hmin_coupled_um",
        "bench.hmin_mobility_um",
        "bench.mobility_ms",
        "bench.coupled_ms",
    ),
    "file",
)
def _bench(ctx, name):
    """The simulator section of the benchmark JSON (3000 rpm / 110 N m / 400 um, default)."""
    d = ctx.json(BENCH)
    return {
        "hmin_rel_coupled_vs_reference": d["simulator"]["hmin_rel_diff_coupled_vs_reference"],
        "hmin_coupled_um": d["hmin_um"]["coupled"],
        "hmin_mobility_um": d["hmin_um"]["mobility"],
        "mobility_ms": d["cycle_ms"]["mobility"],
        "coupled_ms": d["cycle_ms"]["coupled"],
    }[name.split(".", 1)[1]]


# ---- simulator runs (kind "sim", seconds each)


def _sim(ctx, preset, dynamics="coupled", rpm=3000.0, load=110.0, clearance_um=400.0, **ch):
    def go():
        from simulator.dynamics.cycle import simulate
        from simulator.params import OperatingPoint, get_preset

        p = get_preset(
            preset, bearing__clearance=clearance_um * 1e-6, options__dynamics=dynamics, **ch
        )
        return simulate(OperatingPoint(rpm, load), p)

    tag = f"sim:{preset}:{dynamics}:{rpm}:{load}:{clearance_um}:{sorted(ch.items())}"
    return ctx.once(tag, go)


@keys(tuple(f"sim.{d}.{p}.hmin_um" for d in ("mobility", "coupled") for p in _PRESETS), "sim")
def _sim_hmin(ctx, name):
    """h_min at 3000 rpm / 110 N m / 400 um, mobility or coupled dynamics [um]."""
    _, dyn, preset, _ = name.split(".")
    return _sim(ctx, preset, dyn).hmin_um


@keys(tuple(f"sim.mobility.{p}.diff_pct" for p in _PRESETS), "sim")
def _sim_diff(ctx, name):
    """Mobility h_min over coupled h_min - 1 at 3000 rpm / 110 N m / 400 um [%]."""
    preset = name.split(".")[2]
    return 100 * (_sim(ctx, preset, "mobility").hmin_um / _sim(ctx, preset).hmin_um - 1)


@keys(
    ("sim.paper_worst.steps", "sim.paper_worst.steps_thousand", "sim.paper_worst.min_step_rad",
     "sim.paper_worst.min_step_s"), "sim",
)  # fmt: skip
def _sim_steps(ctx, name):
    """Coupled integrator statistics over the three cycles, paper preset, 3000 rpm /
    110 N m / 400 um: accepted steps (and in thousands), smallest step [rad] and [s] at
    the set speed. Step-size bookkeeping: the counts differ between CPUs in the fourth
    digit (docs/physics.md quotes them to the digits that repeat)."""
    r = _sim(ctx, "paper")
    what = name.rsplit(".", 1)[1]
    if what == "steps":
        return r.stats["steps"]
    if what == "steps_thousand":
        return r.stats["steps"] / 1000.0
    h = r.stats["min_step_rad"]
    return h if what == "min_step_rad" else h / r.op.omega


@keys(("sim.hot_oil.hmin_um", "sim.hot_oil.mixed_mm3_s"), "sim")
def _sim_hot(ctx, name):
    """Default preset at 8 mPa s, 3000 rpm / 110 N m / 100 um: h_min [um] and the mixed
    wear rate [mm^3/s] (``cycle_wear``)."""
    from simulator.bearing.wear import cycle_wear

    r = _sim(ctx, "default", clearance_um=100.0, bearing__viscosity=0.008)
    if name.endswith("hmin_um"):
        return r.hmin_um
    return cycle_wear(r).mean_rate_mixed_mm3_s


# ---- the 27-condition study (kind "study"; ``t3.<preset>.<row>.<column>`` reads a cell)


def _rows(ctx, preset=None):
    rows = ctx.once("rows", lambda: ctx.t3().to_dict("records"))
    return [r for r in rows if preset is None or r["preset"] == preset]


def _row_at(ctx, preset, s, l, c):
    return next(
        r
        for r in _rows(ctx, preset)
        if (r["speed_rpm"], r["load_nm"], r["clearance_um"]) == (s, l, c)
    )


def _nums(rows):
    return ", ".join(str(int(r["no"])) for r in rows)


_LAW = {"eq28": "wear_rate_paper_mm3_s", "mixed": "wear_rate_mixed_mm3_s"}


@keys(tuple(f"t3.{p}.match_{law}" for p in _PRESETS for law in _LAW), "study")
def _match(ctx, name):
    """Rows of 27 whose zero/non-zero wear pattern matches Table III (``pattern_match``)."""
    from simulator.study.conditions import pattern_match

    _, preset, what = name.split(".")
    return pattern_match(_rows(ctx, preset), _LAW[what.removeprefix("match_")])[0]


@keys(tuple(f"t3.{p}.mismatch_rows_{law}" for p in _PRESETS for law in _LAW), "study")
def _mismatch_rows(ctx, name):
    """Row numbers whose pattern differs from Table III."""
    from simulator.study.conditions import pattern_match

    _, preset, what = name.split(".")
    return _nums(pattern_match(_rows(ctx, preset), _LAW[what.removeprefix("mismatch_rows_")])[1])


@keys(tuple(f"t3.{p}.mismatch_hmin_eq28" for p in _PRESETS), "study")
def _mismatch_hmin(ctx, name):
    """Range of h_min over the eq 28 mismatches, ``lo-hi`` at 0.1 um [um]."""
    from simulator.study.conditions import pattern_match

    h = [r["hmin_um"] for r in pattern_match(_rows(ctx, name.split(".")[1]))[1]]
    return f"{min(h):.1f}-{max(h):.1f}"


@keys(tuple(f"t3.{p}.normal_zero" for p in _PRESETS), "study")
def _normal_zero(ctx, name):
    """Normal-clearance rows with zero eq 28 wear, ``n/9``."""
    rows = [r for r in _rows(ctx, name.split(".")[1]) if r["clearance_um"] == 100]
    return f"{sum(r['wear_rate_paper_mm3_s'] == 0 for r in rows)}/{len(rows)}"


@keys(tuple(f"t3.{p}.wear_rows_{law}" for p in _PRESETS for law in _LAW), "study")
def _wear_rows(ctx, name):
    """Rows with non-zero wear under a law."""
    _, preset, what = name.split(".")
    col = _LAW[what.removeprefix("wear_rows_")]
    return _nums([r for r in _rows(ctx, preset) if r[col] > 0])


@keys(tuple(f"t3.{p}.n_wear_{law}" for p in _PRESETS for law in _LAW), "study")
def _n_wear(ctx, name):
    """Number of rows with non-zero wear under a law."""
    _, preset, what = name.split(".")
    return sum(r[_LAW[what.removeprefix("n_wear_")]] > 0 for r in _rows(ctx, preset))


@keys(tuple(f"t3.{p}.rate_range_{law}" for p in _PRESETS for law in _LAW), "study")
def _rate_range(ctx, name):
    """Range of the non-zero cycle-mean wear rates, ``lo-hi`` at 3 figures [mm^3/s]."""
    _, preset, what = name.split(".")
    col = _LAW[what.removeprefix("rate_range_")]
    w = [r[col] for r in _rows(ctx, preset) if r[col] > 0]
    return f"{render(min(w), '.3g')}-{render(max(w), '.3g')}"


@keys(tuple(f"t3.{p}.rate_max_{law}" for p in _PRESETS for law in _LAW), "study")
def _rate_max(ctx, name):
    """Largest cycle-mean wear rate [mm^3/s]."""
    _, preset, what = name.split(".")
    return max(r[_LAW[what.removeprefix("rate_max_")]] for r in _rows(ctx, preset))


@keys(tuple(f"t3.{p}.rate_max_cond_{law}" for p in _PRESETS for law in _LAW), "study")
def _rate_max_cond(ctx, name):
    """Condition of the largest wear rate, ``speed rpm / load N m / clearance um``."""
    _, preset, what = name.split(".")
    col = _LAW[what.removeprefix("rate_max_cond_")]
    r = max(_rows(ctx, preset), key=lambda r: r[col])
    return f"{r['speed_rpm']} rpm / {r['load_nm']} N m / {r['clearance_um']} um"


def _ratios(ctx, preset, law):
    col = _LAW[law]
    return [
        r[col] / r["paper_wear_rate_mm3_s"]
        for r in _rows(ctx, preset)
        if r[col] > 0 and r["paper_wear_rate_mm3_s"] > 0
    ]


@keys(
    tuple(
        f"t3.{p}.ratio_{stat}_{law}"
        for p in _PRESETS
        for law in _LAW
        for stat in ("median", "min", "max", "n")
    ),
    "study",
)
def _ratio(ctx, name):
    """Ours / Table III over the rows where both wear: median, min, max, count [-]."""
    import numpy as np

    _, preset, what = name.split(".")
    stat, law = what.removeprefix("ratio_").split("_")
    r = _ratios(ctx, preset, law)
    return {"median": float(np.median(r)), "min": min(r), "max": max(r), "n": len(r)}[stat]


@keys(
    tuple(
        f"t3.{p}.{law}.{t}"
        for p in _PRESETS
        for law in _LAW
        for t in ("rise_c", "rise_s", "dlog_load", "dlog_speed")
    ),
    "study",
)
def _trend(ctx, name):
    """Trends of the report (``simulator.study.report._trends``): (speed, load) pairs of 9
    where wear rises with clearance, loads of 3 where it rises with speed at 4x, mean
    |log10| change 50->110 N m and 2000->3000 rpm at 4x."""
    from simulator.study.report import _trends

    _, preset, law, t = name.split(".")
    lab = {"eq28": "eq 28", "mixed": "mixed"}[law]
    line = next(x for x in _trends(_rows(ctx, preset)) if x.startswith(lab + ":"))
    m = re.search(
        r"clearance in (\d+) of 9 .* for (\d+) of 3 .* N m (\d+\.\d+) against .* rpm (\d+\.\d+)",
        line,
    )
    v = dict(zip(("rise_c", "rise_s", "dlog_load", "dlog_speed"), m.groups(), strict=True))[t]
    return int(v) if t.startswith("rise") else float(v)


@keys(
    tuple(
        f"t3.{p}.{q}" for p in _PRESETS for q in ("n_low", "low_rows", "hmin_min", "hmin_min_row")
    ),
    "study",
)
def _low(ctx, name):
    """Rows with h_min < 1 um: count, numbers, the smallest h_min [um] and its row."""
    _, preset, q = name.split(".")
    rows = _rows(ctx, preset)
    low = [r for r in rows if r["hmin_um"] < 1.0]
    r = min(rows, key=lambda r: r["hmin_um"])
    return {
        "n_low": len(low),
        "low_rows": _nums(low),
        "hmin_min": r["hmin_um"],
        "hmin_min_row": int(r["no"]),
    }[q]


@keys(("t3.crank_1500_4x", "t3.crank_fast_4x"), "study")
def _crank(ctx, name):
    """Range of the minimum-film crank angle at 4x clearance over both presets: at
    1500 rpm and 80-110 N m (``crank_1500_4x``), or at 2000-3000 rpm where it lies in
    the exhaust stroke 180-360 deg (``crank_fast_4x``) [deg]."""
    rows = [r for r in _rows(ctx) if r["clearance_um"] == 400]
    if name.endswith("1500_4x"):
        a = [r["hmin_crank_deg"] for r in rows if r["speed_rpm"] == 1500 and r["load_nm"] >= 80]
    else:
        a = [
            r["hmin_crank_deg"]
            for r in rows
            if r["speed_rpm"] >= 2000 and 180 <= r["hmin_crank_deg"] <= 360
        ]
    return f"{min(a):.0f}-{max(a):.0f}"


@key("t3.n_fast_4x_firing", "study")
def _n_fast_firing(ctx):
    """4x rows at 2000-3000 rpm whose minimum film is not in 180-360 deg."""
    return sum(
        1
        for r in _rows(ctx)
        if r["clearance_um"] == 400
        and r["speed_rpm"] >= 2000
        and not 180 <= r["hmin_crank_deg"] <= 360
    )


@keys(tuple(f"t3.{p}.normal_min_hsigma" for p in _PRESETS), "study")
def _normal_hsigma(ctx, name):
    """Smallest h_min / sigma over the normal-clearance (100 um) rows [-]."""
    preset = name.split(".")[1]
    sigma = _preset(preset).surface.roughness * 1e6
    return min(r["hmin_um"] for r in _rows(ctx, preset) if r["clearance_um"] == 100) / sigma


@keys(tuple(f"t3.{p}.hmin_range_3000_4x" for p in _PRESETS), "study")
def _hmin_3000(ctx, name):
    """h_min over the three 3000 rpm / 400 um rows, ``lo-hi`` at 0.01 um [um]."""
    h = [
        r["hmin_um"]
        for r in _rows(ctx, name.split(".")[1])
        if r["speed_rpm"] == 3000 and r["clearance_um"] == 400
    ]
    return f"{min(h):.2f}-{max(h):.2f}"


@key("t3.hmin_min", "study")
def _hmin_all(ctx):
    """Smallest h_min over both presets' 27 rows [um]."""
    return min(r["hmin_um"] for r in _rows(ctx))


@keys(tuple(f"t3.{p}.min_hsigma" for p in _PRESETS), "study")
def _min_hsigma(ctx, name):
    """Smallest h_min / sigma over the 27 rows (the preset's composite roughness) [-]."""
    from simulator.params import get_preset

    sigma = get_preset(name.split(".")[1]).surface.roughness * 1e6
    return min(r["hmin_um"] for r in _rows(ctx, name.split(".")[1])) / sigma


@key("t3.speed_hold_pct", "study")
def _speed_hold(ctx):
    """Largest deviation of the cycle-mean speed from the set-point over all rows [%]."""
    return max(abs(r["mean_speed_rpm"] / r["speed_rpm"] - 1) for r in _rows(ctx)) * 100


@key("t3.torque_hold_pct", "study")
def _torque_hold(ctx):
    """Largest deviation of the cycle-mean brake torque from the set-point [%]."""
    return max(abs(r["mean_brake_torque_Nm"] / r["load_nm"] - 1) for r in _rows(ctx)) * 100


@key("t3.n_runs", "study")
def _n_runs(ctx):
    """Number of simulated conditions in the study (both presets)."""
    return len(_rows(ctx))


@key("paper.report", "study")
def _report(ctx):
    """The study's report.md, without its title and wall time, headings one level down."""
    with open(os.path.join(ctx.study_dir(), "report.md"), encoding="utf-8") as f:
        text = f.read()
    lines = text.splitlines()[1:]
    while lines and not lines[0].strip():
        lines.pop(0)
    out = "\n".join(lines)
    out = re.sub(r"Generated by `bigend paper` in [\d.]+ s\.", "Generated by `bigend paper`.", out)
    out = re.sub(r"^## ", "### ", out, flags=re.M)
    return out + "\n"


# ---- the knock calibration tables (kind "knock": ``knock_table`` of both presets)

_SPEEDS, _LOADS, _CLEARANCES = (1500, 2000, 3000), (50, 80, 110), (100, 200, 400)


def knock_tables() -> dict:
    """``{preset: knock_table(preset)}`` for the default and paper presets (8 seeds, the
    nominal unit and band, 0.125 deg grid; about a minute per preset)."""
    from simulator.vibration.monitoring import knock_table

    return {p: knock_table(p) for p in ("default", "paper")}


def _knock_cell(ctx, preset, rpm, load, c):
    """The knock row of (preset, speed, load, clearance or None for the rigid floor)."""
    rows = ctx.knock()[preset]
    return next(
        r
        for r in rows
        if (r["speed_rpm"], r["load_nm"]) == (float(rpm), float(load))
        and r["clearance_um"] == (None if c is None else float(c))
    )


def _excess(ctx, preset, rpm, load, c):
    """Excess of the knock indicator over the rigid-joint floor in floor sigmas [-]."""
    f = _knock_cell(ctx, preset, rpm, load, None)
    return (_knock_cell(ctx, preset, rpm, load, c)["mean"] - f["mean"]) / f["std"]


def _knock_value(m, ctx):
    """``knock.<preset>.<rpm>.<load>.<floor|100|200|400>.<mean|std|excess>``."""
    preset, rpm, load, c, what = m.groups()
    c = None if c == "floor" else int(c)
    if what == "excess":
        return _excess(ctx, preset, rpm, load, c)
    return _knock_cell(ctx, preset, rpm, load, c)[what]


@keys(("knock.table.default", "knock.table.paper"), "knock")
def _knock_table_md(ctx, name):
    """The calibration matrix as printed in docs/vibration.md."""
    preset = name.rsplit(".", 1)[1]
    lines = [
        "| speed, load | floor (rigid joint) | 100 um (normal) | 200 um (2x) | 400 um (4x) |",
        "|---|---|---|---|---|",
    ]
    for n in _SPEEDS:
        for q in _LOADS:
            f = _knock_cell(ctx, preset, n, q, None)
            cells = [f"{f['mean']:.2f} ± {f['std']:.2f}"]
            for c in _CLEARANCES:
                m = _knock_cell(ctx, preset, n, q, c)["mean"]
                cells.append(f"{m:.2f} ({_excess(ctx, preset, n, q, c):+.1f})")
            lines.append(f"| {n} rpm, {q} N m | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


@keys(tuple(f"knock.{p}.excess_range_{c}" for p in _PRESETS for c in ("100", "200")), "knock")
def _knock_range(ctx, name):
    """Range of the excess over the floor at a clearance, all speeds and loads [sigma]."""
    _, preset, what = name.split(".")
    c = int(what.rsplit("_", 1)[1])
    e = [_excess(ctx, preset, n, q, c) for n in _SPEEDS for q in _LOADS]
    return f"{min(e):+.1f} .. {max(e):+.1f}"


@keys(tuple(f"knock.{p}.excess_range_400_3000" for p in _PRESETS), "knock")
def _knock_range_4x(ctx, name):
    """Range of the 4x excess at 3000 rpm over the three loads [sigma]."""
    e = [_excess(ctx, name.split(".")[1], 3000, q, 400) for q in _LOADS]
    return f"{min(e):+.1f} .. {max(e):+.1f}"


@keys(tuple(f"knock.{p}.mean_range_400_3000" for p in _PRESETS), "knock")
def _knock_mean_4x(ctx, name):
    """Range of the 4x knock indicator at 3000 rpm over the three loads [-]."""
    v = [_knock_cell(ctx, name.split(".")[1], 3000, q, 400)["mean"] for q in _LOADS]
    return f"{min(v):.1f}-{max(v):.1f}"


@keys(("knock.default.step_2000_80_a", "knock.default.step_2000_80_b"), "knock")
def _knock_steps(ctx, name):
    """Mean steps 100 -> 200 um (a) and 200 -> 400 um (b) at 2000 rpm / 80 N m [-]."""
    a, b = ("100", "200") if name.endswith("_a") else ("200", "400")
    return (
        _knock_cell(ctx, "default", 2000, 80, int(b))["mean"]
        - _knock_cell(ctx, "default", 2000, 80, int(a))["mean"]
    )


@key("knock.default.order_2000_80_records", "knock")
def _knock_order(ctx):
    """Seeds (paired records) at 2000 rpm / 80 N m with 400 um > 200 um > 100 um."""
    r = [_knock_cell(ctx, "default", 2000, 80, c)["ratios"] for c in _CLEARANCES]
    return sum(1 for x, y, z in zip(*r, strict=True) if z > y > x)


@keys(("knock.default.ln_load_3000_4x", "knock.default.ln_speed_80_4x"), "knock")
def _knock_ln(ctx, name):
    """|ln| change of the 4x knock indicator: 50 -> 110 N m at 3000 rpm, and 2000 ->
    3000 rpm at 80 N m [-]."""
    k = lambda n, q: _knock_cell(ctx, "default", n, q, 400)["mean"]  # noqa: E731
    if "load" in name:
        return abs(math.log(k(3000, 110) / k(3000, 50)))
    return abs(math.log(k(3000, 80) / k(2000, 80)))


#: Parametrised keys: (regular expression, ``fn(match)``, kind).
PATTERNS = [
    (
        r"comb\.(paper|default)\.(\d+)\.(\d+)\.(peak_bar|peak_deg|fuel_mg|pivc_bar|imep_bar)",
        _comb,
        "code",
    ),
    (r"fric\.(\d+)\.(torque_nm|fmep_bar)", _fric, "code"),
    (r"param\.(paper|default)\.(\w+)\.(\w+)(?:\*([\d.e+-]+))?", _param, "code"),
    (r"film\.ratio\.(short|long)\.([\d.]+)", _film_ratio, "code"),
    (r"attr:([\w.]+?)(?:\*([\d.e+-]+))?", _attr_scaled, "code"),
    (r"prog\.(\w+?)\.(surrogate|full)\.(\w+)", _prog_value, "file"),
    (
        r"rl\.curve\.(\w+?)\.(first|last|min|max|argmax_k|first_k|last_k|last_steps|n_units)",
        _rl_curve_value,
        "file",
    ),
    (
        r"knock\.(paper|default)\.(\d+)\.(\d+)\.(floor|100|200|400)\.(mean|std|excess)",
        _knock_value,
        "knock",
    ),
]


#: Pattern functions that read the context: ``fn(match, ctx)``, evaluated per marker (their
#: inputs are cached in the context).
_CTX_PATTERNS = (_prog_value, _rl_curve_value)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--table3", help="table3.csv of a `bigend paper` run of the current code")
    ap.add_argument(
        "--knock", help="knock tables JSON (written by --write-knock) instead of computing them"
    )
    ap.add_argument("--write-knock", help="compute the knock tables, write them here, exit")
    ap.add_argument("--fill", action="store_true", help="rewrite every marked value in place")
    ap.add_argument("--kinds", default=",".join(KINDS), help=f"sources to check ({KINDS})")
    ap.add_argument("--list", action="store_true", help="list the registered keys")
    ap.add_argument("paths", nargs="*", help="files (default: every doc)")
    a = ap.parse_args(argv)
    kinds = tuple(k.strip() for k in a.kinds.split(",") if k.strip())
    bad_k = [k for k in kinds if k not in KINDS]
    if bad_k:
        ap.error(f"--kinds: {bad_k} not in {KINDS}")
    if a.list:
        for k in sorted(KEYS.values(), key=lambda k: (KINDS.index(k.kind), k.name)):
            print(f"{k.kind:6s} {k.name}  {k.doc}")
        print("file   file:<path>#<dotted.path>  any committed JSON file")
        print("study  t3.<paper|default>.<row>.<column of table3.csv>[*scale]  one cell")
        for pattern, fn, kind in PATTERNS:
            print(f"{kind:6s} {pattern}  {_first_line(fn)}")
        return 0
    sys.path.insert(0, ROOT)
    if a.write_knock:
        from simulator.io import write_json

        write_json(a.write_knock, knock_tables())
        print(f"wrote {a.write_knock}")
        return 0
    bad = run(a.paths or None, kinds=kinds, fill=a.fill, table3=a.table3, knock=a.knock)
    # --fill rewrites what it can; a key that gives no value (an error) fails either way
    failed = [b for b in bad if str(b.code).startswith("ERROR")]
    return 1 if failed or (bad and not a.fill) else 0


if __name__ == "__main__":
    raise SystemExit(main())
