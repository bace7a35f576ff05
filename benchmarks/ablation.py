"""Ablation of SAIL's own parts (issue "SAIL's own parts must earn their place").

    python -m benchmarks.ablation --dry-run                     # the cells and a cost estimate
    python -m benchmarks.ablation --workers 2                   # run (resumable)
    python -m benchmarks.ablation --envs LunarLander --seeds 10 --variants full,loop-only
    python -m benchmarks.ablation --envs continuous --workers 2
    python -m benchmarks.ablation --variants soft-filter,real-d --diagnostics
    python -m benchmarks.ablation --report                      # -> results/ablation.md, PNGs
    python -m benchmarks.ablation --profile smoke --out /tmp/abl.jsonl   # the plumbing, ~1 min

Variants (:data:`VARIANTS`; ``--variants`` picks by name, default: every ``default`` one):
full SAIL; SAIL without the discriminator filter, without the adversarial loss, without the
generator loss into pi; the loop only (all three off: IUPE without a goal filter); IUPE with
its hand-written goals; BCO. Redesign variants (``soft-filter``, ``real-d``, ``mgail-k5``,
``adv-coef-10``, ``strong-d``, ``paper``) are in the same table but run only when named.

Grid (``paper`` profile): every variant with 25 teacher trajectories, full SAIL, loop-only
and the redesigns also with 1; every variant at the paper profile's budget (30k env steps,
60k on LunarLander; BCO ``|A| x 5000`` random steps as :mod:`benchmarks.run`; 100k on the
continuous envs, the ``continuous`` profile's budget) and full SAIL and loop-only also at the
converged budget (100k, 200k on LunarLander and on the continuous envs); 10 seeds. The four
discrete envs by default; ``--envs continuous`` (or ``all``, or a comma-separated list) for
Pendulum-v1, MountainCarContinuous-v0, LunarLanderContinuous and InvertedPendulum, with the
continuous profile's ``CONTINUOUS_LFO`` arguments. 520 cells on the discrete envs.

Records go to ``benchmarks/results/ablation.jsonl`` (``--out``) through
:func:`benchmarks.harness.run_cells`: finished cells are skipped, so the grid resumes. Their
variant label is ``ablation-<name>`` (``ablation-<name>+diag`` with ``--diagnostics``), so
their keys never equal those of the other grids (``default``, ``no-filter``, ``loop-only``
there). Records without a code commit (``code.commit``: made before the harness recorded it,
or outside a git checkout) do not reproduce on current code and are never reused: before a
run they are moved from ``--out`` to ``<out>.stale.jsonl`` and the cells run again.

``--diagnostics`` passes ``diagnostics=True`` to the SAIL cells (per-iteration statistics in
each record's ``train_history``) under their own label ``+diag``: a diagnosed run is a cell of
its own, so it never takes the place of (or is taken for) a plain one, and the report shows
it as its own row (compared with ``full+diag``).

``--report`` renders ``ablation.md`` (``--md``) and ``ablation_intervals_<budget>_<n>.png``
next to it with :mod:`benchmarks.stats` (rliable): per (env, trajectories, budget, variant)
mean, std, IQM and 95 % stratified-bootstrap CIs of P over seeds, the probability that full
SAIL beats each other variant, the same aggregated over envs, and the per-iteration
diagnostics where records have them.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import shlex
import statistics
import sys
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

from benchmarks import stats
from benchmarks.executors import add_executor_args, executor_from_args
from benchmarks.harness import RESULTS_DIR, Cell, load_records, run_cells
from benchmarks.run import (
    _SMOKE_LFO,
    CONTINUOUS_ENVS,
    CONTINUOUS_LFO,
    ENVS,
    N_ACTIONS,
    PROFILES,
)
from sail_sb3.common.compat import canonical_env_name
from sail_sb3.teachers import auto_teacher_kind

#: Every ablation record's variant label starts with this, so no key equals another grid's.
PREFIX = "ablation-"
#: Label suffix of cells run with ``--diagnostics``.
DIAG = "+diag"
DEFAULT_OUT = RESULTS_DIR / "ablation.jsonl"
#: Seeds every cell should have; the report marks cells with fewer.
TARGET_SEEDS = 10

_NO_FILTER = ("discriminator_filter", False)
_NO_ADV = ("adversarial_loss", False)
_NO_GEN = ("generator_loss", False)


@dataclasses.dataclass(frozen=True)
class Variant:
    """One row of the ablation table.

    Attributes:
        name: the ``--variants`` name (its records' label is ``ablation-<name>``).
        algo: ``sail``, ``iupe`` or ``bco``.
        label: how the report names it.
        kwargs: constructor arguments on top of the profile's.
        one_demo: also run with 1 teacher trajectory (besides the profile's 25).
        converged: also run at the converged budget.
        default: in the default set (``False``: only when named with ``--variants``).
        redesign: a redesign of SAIL (needs switches SAIL may not have yet: until then its
            cells fail with a ``TypeError`` and are listed in ``<out>.failures.jsonl``).
    """

    name: str
    algo: str
    label: str
    kwargs: tuple[tuple[str, Any], ...] = ()
    one_demo: bool = False
    converged: bool = False
    default: bool = True
    redesign: bool = False


#: The ablation table: SAIL's three parts off one at a time, all off, and the two baselines
#: it is built from, then the redesigns (not run by default).
VARIANTS: tuple[Variant, ...] = (
    Variant("full", "sail", "full SAIL", (), one_demo=True, converged=True),
    Variant("no-filter", "sail", "no D filter", (_NO_FILTER,)),
    Variant("no-adversarial", "sail", "no adversarial loss", (_NO_ADV,)),
    Variant("no-generator", "sail", "no G loss into pi", (_NO_GEN,)),
    Variant(
        "loop-only",
        "sail",
        "loop only (IUPE without goal filter)",
        (_NO_ADV, _NO_FILTER, _NO_GEN),
        one_demo=True,
        converged=True,
    ),
    Variant("iupe", "iupe", "IUPE (hand-written goals)"),
    Variant("bco", "bco", "BCO"),
    Variant(
        "soft-filter",
        "sail",
        "soft D filter (weights)",
        (("filter_weighting", "soft"),),
        one_demo=True,
        default=False,
        redesign=True,
    ),
    Variant(
        "real-d",
        "sail",
        "D on real student states",
        (("discriminator_input", "real"),),
        one_demo=True,
        default=False,
        redesign=True,
    ),
    Variant(
        "mgail-k5",
        "sail",
        "G imagination, horizon 5",
        (("imagination_horizon", 5),),
        one_demo=True,
        default=False,
        redesign=True,
    ),
    Variant(
        "adv-coef-10",
        "sail",
        "adversarial_coef 10 (100x)",
        (("adversarial_coef", 10.0),),
        one_demo=True,
        default=False,
        redesign=True,
    ),
    Variant(
        "strong-d",
        "sail",
        "stronger D (50 x 32 windows per iteration)",
        (("disc_batch_size", 32), ("disc_gradient_steps", 50)),
        one_demo=True,
        default=False,
        redesign=True,
    ),
    Variant(
        "paper",
        "sail",
        "the paper's SAIL (preset)",
        (("preset", "paper"),),
        one_demo=True,
        default=False,
        redesign=True,
    ),
)
VARIANTS_BY_NAME: dict[str, Variant] = {v.name: v for v in VARIANTS}
#: The variant every other one is compared with (probability of improvement).
REFERENCE = "full"


@dataclasses.dataclass(frozen=True)
class AblationProfile:
    """Defaults of the ablation grid; command-line options override some.

    Attributes:
        envs: default envs.
        seeds: seeds per cell (0..n-1).
        demos: teacher trajectories of every variant.
        one_demo: the smaller count of the variants with ``one_demo``.
        budget: env steps per env of the SAIL/IUPE cells ("paper" budget).
        converged_budget: env steps per env of the ``converged`` variants' second budget.
        bco_random_per_action: BCO's budget, ``|A| x`` this many random steps.
        kwargs: constructor arguments per algorithm.
        env_kwargs: constructor arguments per env kind ("continuous") and algorithm.
        eval_episodes: held-out evaluation episodes per record.
        curve_freq, curve_episodes: learning-curve evaluations (not for BCO).
    """

    envs: tuple[str, ...]
    seeds: int
    demos: int
    one_demo: int
    budget: Mapping[str, int]
    converged_budget: Mapping[str, int]
    bco_random_per_action: int
    kwargs: Mapping[str, Mapping[str, Any]]
    env_kwargs: Mapping[str, Mapping[str, Mapping[str, Any]]]
    eval_episodes: int
    curve_freq: int
    curve_episodes: int

    def budgets(self, variant: Variant, env: str) -> dict[str, int]:
        """``{"paper": steps[, "converged": steps]}`` of ``variant`` on ``env``."""
        name = canonical_env_name(env)
        if variant.algo == "bco":
            return {"paper": N_ACTIONS[name] * self.bco_random_per_action}
        out = {"paper": self.budget[name]}
        if variant.converged:
            out["converged"] = self.converged_budget[name]
        return out

    def budget_label(self, algo: str, env: str, timesteps: int) -> str:
        """Which budget of this profile ``timesteps`` is (``"<n> steps"`` if neither)."""
        name = canonical_env_name(env)
        paper = self.budgets(Variant("x", algo, "x"), name)["paper"]
        if timesteps == paper:
            return "paper"
        if algo != "bco" and timesteps == self.converged_budget.get(name):
            return "converged"
        return f"{timesteps} steps"


_CONTINUOUS = {a: dict(CONTINUOUS_LFO) for a in ("sail", "iupe", "bco")}

PROFILES_ABLATION: dict[str, AblationProfile] = {
    "paper": AblationProfile(
        envs=ENVS,
        seeds=TARGET_SEEDS,
        demos=25,
        one_demo=1,
        budget={
            **PROFILES["paper"].lfo_budget,
            **PROFILES["continuous"].lfo_budget,  # 100k: the continuous profile's
        },
        converged_budget={
            "CartPole-v1": 100_000,
            "MountainCar-v0": 100_000,
            "Acrobot-v1": 100_000,
            "LunarLander": 200_000,
            **{env: 200_000 for env in CONTINUOUS_ENVS},
        },
        bco_random_per_action=PROFILES["paper"].bco_random_per_action,
        kwargs={},
        env_kwargs={"continuous": _CONTINUOUS},
        eval_episodes=100,
        curve_freq=10_000,
        curve_episodes=10,
    ),
    # run.py's smoke budgets: the plumbing end to end in about a minute, not quality
    "smoke": AblationProfile(
        envs=("CartPole-v1",),
        seeds=2,
        demos=5,
        one_demo=1,
        budget={env: 2000 for env in (*ENVS, *CONTINUOUS_ENVS)},
        converged_budget={env: 3000 for env in (*ENVS, *CONTINUOUS_ENVS)},
        bco_random_per_action=500,
        kwargs={
            "sail": {**_SMOKE_LFO, "disc_gradient_steps": 2},
            "iupe": dict(_SMOKE_LFO),
            "bco": {"policy_gradient_steps": 20, "idm_gradient_steps": 20},
        },
        env_kwargs={"continuous": _CONTINUOUS},
        eval_episodes=10,
        curve_freq=1000,
        curve_episodes=3,
    ),
}

#: ``--envs`` shortcuts.
ENV_GROUPS: dict[str, tuple[str, ...]] = {
    "discrete": ENVS,
    "continuous": CONTINUOUS_ENVS,
    "all": (*ENVS, *CONTINUOUS_ENVS),
}

#: Core-seconds per env step of a cell (training, curve and final evaluation) when no record
#: of the same algorithm, env and budget exists: about the largest median of
#: ``cell_wall_s / timesteps`` over the committed records (2-core Intel Xeon, shared; SAIL
#: 1.3-5.1 ms, IUPE 0.9-2.3 ms, BCO 0.5-3.6 ms on the vector envs), so an estimate errs long.
SECONDS_PER_STEP: dict[str, float] = {"sail": 4.0e-3, "iupe": 2.5e-3, "bco": 2.5e-3}


def _csv(text: str) -> list[str]:
    return [t.strip() for t in text.split(",") if t.strip()]


def parse_envs(text: str | None, profile: AblationProfile) -> list[str]:
    """``--envs``: comma-separated ids and the shortcuts of :data:`ENV_GROUPS`."""
    if not text:
        return list(profile.envs)
    out: list[str] = []
    for item in _csv(text):
        for env in ENV_GROUPS.get(item, (item,)):
            if env not in out:
                out.append(env)
    return out


def parse_variants(text: str | None) -> list[Variant]:
    """``--variants``: comma-separated names (default: the ``default`` variants)."""
    if not text:
        return [v for v in VARIANTS if v.default]
    unknown = [n for n in _csv(text) if n not in VARIANTS_BY_NAME]
    if unknown:
        raise ValueError(f"unknown variant(s) {unknown}; known: {list(VARIANTS_BY_NAME)}")
    return [VARIANTS_BY_NAME[n] for n in dict.fromkeys(_csv(text))]


def record_label(name: str, diagnostics: bool = False) -> str:
    """The variant label of a cell of ``name`` (in its key)."""
    return f"{PREFIX}{name}{DIAG if diagnostics else ''}"


def parse_label(label: str) -> tuple[str, bool] | None:
    """``(variant name, diagnostics)`` of a record's variant label; ``None`` if not ours."""
    if not label.startswith(PREFIX):
        return None
    name = label[len(PREFIX) :]
    diag = name.endswith(DIAG)
    return (name[: -len(DIAG)] if diag else name), diag


def cell_kwargs(
    profile: AblationProfile, variant: Variant, env: str, diagnostics: bool
) -> dict[str, Any]:
    """Constructor arguments of ``variant`` on ``env``: the profile's, the env kind's, the
    variant's, ``diagnostics=True`` for SAIL with ``--diagnostics``."""
    kind = "continuous" if canonical_env_name(env) in CONTINUOUS_ENVS else "discrete"
    kwargs = {
        **profile.kwargs.get(variant.algo, {}),
        **profile.env_kwargs.get(kind, {}).get(variant.algo, {}),
        **dict(variant.kwargs),
    }
    if diagnostics and variant.algo == "sail":
        kwargs["diagnostics"] = True
    return kwargs


def build_cells(
    profile: AblationProfile,
    variants: Sequence[Variant],
    envs: Sequence[str],
    *,
    seeds: int,
    teacher: str = "auto",
    diagnostics: bool = False,
    eval_episodes: int | None = None,
) -> list[Cell]:
    """The grid, paper budget first, then seed by seed (an interrupted run has every cell at
    its first seeds rather than a few cells at all of them)."""
    kinds = {env: auto_teacher_kind(env) if teacher == "auto" else teacher for env in envs}
    cells: list[tuple[tuple[int, int], Cell]] = []
    for env in envs:
        for v in variants:
            kwargs = cell_kwargs(profile, v, env, diagnostics)
            demo_counts = [profile.demos] + ([profile.one_demo] if v.one_demo else [])
            for b, (_, steps) in enumerate(profile.budgets(v, env).items()):
                for n in demo_counts:
                    kw = {**kwargs, "n_random_steps": steps} if v.algo == "bco" else kwargs
                    for seed in range(seeds):
                        cell = Cell(
                            algo=v.algo,
                            env=env,
                            seed=seed,
                            n_demos=n,
                            timesteps=steps,
                            teacher=kinds[env],
                            variant=record_label(v.name, diagnostics and v.algo == "sail"),
                            kwargs=tuple(sorted(kw.items())),
                            eval_episodes=eval_episodes or profile.eval_episodes,
                            curve_freq=0 if v.algo == "bco" else profile.curve_freq,
                            curve_episodes=profile.curve_episodes,
                        )
                        cells.append(((b, seed), cell))
    return [c for _, c in sorted(cells, key=lambda t: t[0])]  # stable within (budget, seed)


def reusable(record: Mapping[str, Any]) -> bool:
    """Whether a record may stand for its cell: it carries the commit of the code that made
    it (older records do not reproduce on current code)."""
    code = record.get("code")
    return isinstance(code, Mapping) and bool(code.get("commit"))


def stale_path(out: Path) -> Path:
    """Where :func:`retire_stale` moves the records of ``out`` that may not be reused."""
    return out.with_name(f"{out.stem}.stale.jsonl")


def retire_stale(out: Path) -> int:
    """Move the records of ``out`` without a code commit to :func:`stale_path`; returns how
    many. ``out`` is rewritten whole (temporary file, then rename) before any cell runs."""
    records = load_records(out)
    stale = [r for r in records if not reusable(r)]
    if not stale:
        return 0
    with stale_path(out).open("a") as f:
        f.writelines(json.dumps(r) + "\n" for r in stale)
    tmp = out.with_name(f".{out.name}.tmp")
    tmp.write_text("".join(json.dumps(r) + "\n" for r in records if reusable(r)))
    os.replace(tmp, out)
    return len(stale)


# --------------------------------------------------------------------------- cost estimate


def wall_times(paths: Iterable[Path]) -> dict[tuple[str, str, int], list[float]]:
    """Cell wall times (``cell_wall_s``, else ``train_wall_s``) of existing records by
    (algo, canonical env, timesteps)."""
    table: dict[tuple[str, str, int], list[float]] = {}
    for path in paths:
        for r in load_records(path):
            wall = r.get("cell_wall_s") or r.get("train_wall_s")
            if "algo" not in r or "timesteps" not in r or not wall:
                continue
            key = (r["algo"], canonical_env_name(r["env"]), int(r["timesteps"]))
            table.setdefault(key, []).append(float(wall))
    return table


def estimate(cell: Cell, table: Mapping[tuple[str, str, int], list[float]]) -> tuple[float, str]:
    """Core-seconds of ``cell``: the median wall time of the records with its algorithm, env
    and budget, else ``timesteps x`` :data:`SECONDS_PER_STEP`; and which it was."""
    walls = table.get((cell.algo, canonical_env_name(cell.env), cell.timesteps))
    if walls:
        return statistics.median(walls), "records"
    return cell.timesteps * SECONDS_PER_STEP[cell.algo], "constant"


def dry_run(
    cells: Sequence[Cell],
    profile: AblationProfile,
    out: Path,
    workers: int,
    results: Iterable[Path],
) -> str:
    """The cells (key and kwargs) and their estimated core-seconds by env and budget."""
    table = wall_times(results)
    done = {r["key"] for r in load_records(out) if reusable(r)}
    lines = [f"{c.key} {json.dumps(dict(c.kwargs), sort_keys=True)}" for c in cells]
    groups: dict[tuple[str, str], list[float]] = {}
    sources: dict[str, int] = {"records": 0, "constant": 0}
    total = todo = 0.0
    for c in cells:
        seconds, source = estimate(c, table)
        sources[source] += 1
        label = profile.budget_label(c.algo, c.env, c.timesteps)
        groups.setdefault((canonical_env_name(c.env), label), []).append(seconds)
        total += seconds
        todo += 0.0 if c.key in done else seconds
    lines += ["", "| env | budget | cells | core-seconds |", "|---|---|---|---|"]
    lines += [f"| {e} | {b} | {len(v)} | {sum(v):,.0f} |" for (e, b), v in groups.items()]
    n_done = sum(c.key in done for c in cells)
    lines += [
        "",
        f"{len(cells)} cells -> {out} ({n_done} already recorded with a code commit)",
        f"estimated {total:,.0f} core-seconds in all, {todo:,.0f} still to run: "
        f"~{todo / max(workers, 1) / 3600:.1f} h on {workers} worker(s)",
        f"({sources['records']} cells from the median wall time of records with the same "
        f"algorithm, env and budget in {RESULTS_DIR.name}/*.jsonl, {sources['constant']} from "
        f"timesteps x {SECONDS_PER_STEP} s)",
    ]
    return "\n".join(lines)


# --------------------------------------------------------------------------- report


@dataclasses.dataclass(frozen=True)
class Row:
    """Records of one (env, trajectories, budget, variant) cell, seed -> P."""

    env: str
    n_demos: int
    budget: str
    name: str
    diagnostics: bool
    steps: int
    p: dict[int, float]

    @property
    def variant_key(self) -> str:
        return self.name + (DIAG if self.diagnostics else "")

    @property
    def reference_key(self) -> str:
        return REFERENCE + (DIAG if self.diagnostics else "")


def group_rows(records: Iterable[Mapping[str, Any]], profile: AblationProfile) -> list[Row]:
    """The records of ablation variants as :class:`Row` s, in table order."""
    acc: dict[tuple[str, int, str, str, bool], tuple[int, dict[int, float]]] = {}
    for r in records:
        parsed = parse_label(r.get("variant", ""))
        if parsed is None:
            continue
        name, diag = parsed
        env = canonical_env_name(r["env"])
        budget = profile.budget_label(r["algo"], env, int(r["timesteps"]))
        key = (env, int(r["n_demos"]), budget, name, diag)
        acc.setdefault(key, (int(r["timesteps"]), {}))[1][int(r["seed"])] = float(r["p"])
    order = {v.name: i for i, v in enumerate(VARIANTS)}
    env_order = {e: i for i, e in enumerate(ENV_GROUPS["all"])}
    rows = [Row(*k[:5], steps, p) for k, (steps, p) in acc.items()]
    return sorted(
        rows,
        key=lambda r: (
            r.budget != "paper",
            r.budget,
            -r.n_demos,
            env_order.get(r.env, 99),
            r.env,
            r.diagnostics,
            order.get(r.name, 99),
            r.name,
        ),
    )


def _label(name: str, diagnostics: bool = False) -> str:
    v = VARIANTS_BY_NAME.get(name)
    return (v.label if v else name) + (" (diagnostics)" if diagnostics else "")


def _fmt(x: float, digits: int = 3) -> str:
    return "-" if x is None or not math.isfinite(x) else f"{x:.{digits}f}"


def _ci(ci: tuple[float, float]) -> str:
    return f"[{ci[0]:.3f}, {ci[1]:.3f}]"


def _steps(n: int) -> str:
    return f"{n // 1000}k" if n % 1000 == 0 else str(n)


def _versions(records: Sequence[Mapping[str, Any]]) -> list[str]:
    """Distinct hardware/versions and code commits of ``records``, one Markdown bullet each."""
    seen: dict[str, set[str]] = {}
    for r in records:
        for k, v in (r.get("versions") or {}).items():
            seen.setdefault(k, set()).add(str(v))
    lines = [f"* {k}: {', '.join(sorted(v))}" for k, v in seen.items()]
    commits: dict[str, int] = {}
    for r in records:
        code = r.get("code") or {}
        tag = f"`{str(code.get('commit'))[:10]}`" + (" (dirty)" if code.get("dirty") else "")
        commits[tag] = commits.get(tag, 0) + 1
    lines.append("* code: " + ", ".join(f"{t} ({n} records)" for t, n in sorted(commits.items())))
    return lines


@dataclasses.dataclass(frozen=True)
class Group:
    """The rows of one (budget, trajectories) table and its statistics."""

    budget: str
    n_demos: int
    rows: list[Row]
    summaries: dict[tuple[str, str], stats.Summary]
    improvements: dict[tuple[str, str], stats.Improvement]
    aggregates: dict[str, tuple[stats.Summary, list[str]]]
    aggregate_improvements: dict[str, stats.Improvement]


def analyse(rows: Sequence[Row], *, reps: int, seed: int = 0) -> list[Group]:
    """Statistics of every row, its probability of improvement against full SAIL, and the
    aggregates over the envs of each (budget, trajectories) group."""
    groups: dict[tuple[str, int], list[Row]] = {}
    for r in rows:
        groups.setdefault((r.budget, r.n_demos), []).append(r)
    out = []
    for (budget, n), rs in groups.items():
        by = {(r.env, r.variant_key): r for r in rs}
        summaries = {
            k: stats.summarize(list(r.p.values()), reps=reps, seed=seed) for k, r in by.items()
        }
        improvements = {}
        for (env, vk), r in by.items():
            ref = by.get((env, r.reference_key))
            if ref is not None and vk != r.reference_key:
                improvements[(env, vk)] = stats.improvement(
                    list(ref.p.values()), list(r.p.values()), reps=reps, seed=seed
                )
        aggregates: dict[str, tuple[stats.Summary, list[str]]] = {}
        agg_poi: dict[str, stats.Improvement] = {}
        variant_keys = list(dict.fromkeys(r.variant_key for r in rs))
        for vk in variant_keys:
            per_env = {env: row.p for (env, k), row in by.items() if k == vk}
            if len(per_env) < 2 or not stats.aligned(per_env)[0]:
                continue
            aggregates[vk] = (stats.aggregate(per_env, reps=reps, seed=seed), list(per_env))
            ref_key = next(r.reference_key for r in rs if r.variant_key == vk)
            ref_env = {env: row.p for (env, k), row in by.items() if k == ref_key}
            if vk != ref_key and set(per_env) <= set(ref_env):
                _, mx = stats.aligned({e: ref_env[e] for e in per_env})
                _, my = stats.aligned(per_env)
                if mx.size and my.size:
                    agg_poi[vk] = stats.improvement(mx, my, reps=reps, seed=seed)
        out.append(Group(budget, n, rs, summaries, improvements, aggregates, agg_poi))
    return out


def _plot_group(group: Group, path: Path) -> bool:
    """One panel per env (and the aggregate): variants on the y axis, IQM with 95 % CI."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:  # pragma: no cover - matplotlib is in the dev extra
        return False
    envs = list(dict.fromkeys(r.env for r in group.rows))
    panels: list[tuple[str, list[tuple[str, stats.Summary]]]] = []
    for env in envs:
        items = [
            (_label(r.name, r.diagnostics), group.summaries[(env, r.variant_key)])
            for r in group.rows
            if r.env == env
        ]
        panels.append((env, items))
    if group.aggregates:
        items = [(_label(*_split(vk)), s) for vk, (s, _) in group.aggregates.items()]
        panels.append(("all envs (seeds in every env)", items))
    height = max(2.8, 0.45 * max(len(items) for _, items in panels) + 1.6)
    fig, axes = plt.subplots(
        1,
        len(panels),
        figsize=(max(7.0, 5.0 * len(panels)), height),
        squeeze=False,
        layout="constrained",
    )
    for ax, (title, items) in zip(axes[0], panels, strict=True):
        ys = list(range(len(items)))[::-1]
        for y, (_, s) in zip(ys, items, strict=True):
            ax.errorbar(
                s.iqm,
                y,
                xerr=[[s.iqm - s.iqm_ci[0]], [s.iqm_ci[1] - s.iqm]],
                fmt="o",
                color="C0",
                capsize=4,
            )
        low = min([0.0, *(s.iqm_ci[0] for _, s in items)])
        high = max([1.0, *(s.iqm_ci[1] for _, s in items)])
        ax.set_xlim(low - 0.05, high + 0.05)
        ax.set_ylim(-0.6, len(items) - 0.4)
        ax.set_yticks(ys)
        ax.set_yticklabels([name for name, _ in items])
        ax.set_title(title)
        ax.set_xlabel("P (IQM, 95% CI)")
        ax.grid(axis="x", alpha=0.3)
    traj = "trajectory" if group.n_demos == 1 else "trajectories"
    fig.suptitle(
        f"Ablation: {group.budget} budget, {group.n_demos} teacher {traj}\n"
        "P (normalised return): IQM over seeds, 95% stratified-bootstrap CI"
    )
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return True


def _split(variant_key: str) -> tuple[str, bool]:
    return (variant_key[: -len(DIAG)], True) if variant_key.endswith(DIAG) else (variant_key, False)


#: Per-iteration diagnostics of SAIL's ``train_history`` (``diagnostics=True``): the report's
#: columns, each ``(title, numerator, denominator or None)``.
DIAGNOSTICS: tuple[tuple[str, str, str | None], ...] = (
    ("filter kept", "filter_kept_fraction", None),
    ("D held-out teacher acc", "disc_heldout_teacher_acc", None),
    ("G / BC grad norm", "grad_norm_generator", "grad_norm_bc"),
    ("adv / BC grad norm", "grad_norm_adversarial", "grad_norm_bc"),
    ("G error teacher", "g_error_teacher", None),
    ("G error student", "g_error_student", None),
)


def _diag_value(entry: Mapping[str, Any], num: str, den: str | None) -> float | None:
    a = entry.get(num)
    if a is None:
        return None
    if den is None:
        return float(a)
    b = entry.get(den)
    return float(a) / float(b) if b not in (None, 0) and float(b) != 0.0 else None


def _merge_iterations(history: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """Consecutive entries of one ``iteration`` (stats logged in two parts) as one entry."""
    out: list[dict[str, Any]] = []
    for h in history:
        if out and "iteration" in h and out[-1].get("iteration") == h["iteration"]:
            out[-1].update(h)
        else:
            out.append(dict(h))
    return out


def diagnostics_series(
    records: Iterable[Mapping[str, Any]], profile: AblationProfile
) -> dict[tuple[str, int, str, str], dict[str, list[tuple[float, float]]]]:
    """Mean over seeds, per iteration, of each :data:`DIAGNOSTICS` column, by (env,
    trajectories, budget, variant key); ``{}`` when no record has any of them.

    Iterations are aligned by their position in the (thinned) history, up to the shortest
    seed's; x is the mean of the entries' ``timesteps`` (else the position).
    """
    wanted = {k for _, num, den in DIAGNOSTICS for k in (num, den) if k}
    per: dict[tuple[str, int, str, str], list[list[Mapping[str, Any]]]] = {}
    for r in records:
        parsed = parse_label(r.get("variant", ""))
        history = r.get("train_history") or []
        if parsed is None or not any(wanted & set(h) for h in history):
            continue
        env = canonical_env_name(r["env"])
        budget = profile.budget_label(r["algo"], env, int(r["timesteps"]))
        vk = parsed[0] + (DIAG if parsed[1] else "")
        history = _merge_iterations(history)
        per.setdefault((env, int(r["n_demos"]), budget, vk), []).append(history)
    out: dict[tuple[str, int, str, str], dict[str, list[tuple[float, float]]]] = {}
    for key, histories in per.items():
        length = min(len(h) for h in histories)
        series: dict[str, list[tuple[float, float]]] = {}
        for title, num, den in (("iteration", "iteration", None), *DIAGNOSTICS):
            points = []
            for i in range(length):
                values = [_diag_value(h[i], num, den) for h in histories]
                values = [v for v in values if v is not None and math.isfinite(v)]
                if not values:
                    continue
                xs = [h[i].get("timesteps") for h in histories]
                x = statistics.fmean(xs) if all(v is not None for v in xs) else float(i)
                points.append((x, statistics.fmean(values)))
            if points:
                series[title] = points
        if set(series) - {"iteration"}:
            out[key] = series
    return out


def _diagnostics_section(
    series: Mapping[tuple[str, int, str, str], Mapping[str, list[tuple[float, float]]]],
    md_path: Path,
) -> list[str]:
    lines = [
        "## Diagnostics per iteration",
        "",
        "Mean over seeds of the per-iteration statistics of `diagnostics=True` "
        "(`train_history`, thinned to at most 100 iterations per run), at the first "
        "iteration, a quarter, half, three quarters of the run and the last; gradient "
        "norms relative to the behavioural-cloning gradient of pi.",
        "",
    ]
    titles = [t for t, _, _ in DIAGNOSTICS]
    lines += [
        "| env | trajectories | budget | variant | iteration | env steps | "
        + " | ".join(titles)
        + " |",
        "|---|---|---|---|---|---|" + "---|" * len(titles),
    ]
    for (env, n, budget, vk), s in series.items():
        length = max(len(p) for p in s.values())
        marks = sorted({round(f * (length - 1)) for f in (0, 0.25, 0.5, 0.75, 1)})
        for i in marks:
            x = next((p[i][0] for p in s.values() if i < len(p)), float(i))
            cells = [_fmt(s[t][i][1]) if t in s and i < len(s[t]) else "-" for t in titles]
            it = s["iteration"][i][1] if i < len(s.get("iteration", [])) else i + 1
            lines.append(
                f"| {env} | {n} | {budget} | {_label(*_split(vk))} | {it:g} | {x:,.0f} | "
                + " | ".join(cells)
                + " |"
            )
    lines.append("")
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:  # pragma: no cover
        return lines
    panels = [
        ("D filter: kept fraction", ["filter kept"]),
        ("D held-out teacher accuracy", ["D held-out teacher acc"]),
        ("gradient norm / BC's", ["G / BC grad norm", "adv / BC grad norm"]),
        ("G error: teacher vs student", ["G error teacher", "G error student"]),
    ]
    envs = list(dict.fromkeys(k[0] for k in series))
    for env in envs:
        keys = [k for k in series if k[0] == env]
        colors = plt.get_cmap("tab10" if len(keys) <= 10 else "tab20")
        fig, axes = plt.subplots(
            1,
            len(panels),
            figsize=(4.2 * len(panels), 3.6 + 0.22 * len(keys)),
            layout="constrained",
        )
        for ax, (title, cols) in zip(axes, panels, strict=True):
            for c, key in enumerate(keys):
                _, n, budget, vk = key
                for j, col in enumerate(cols):
                    if col in series[key]:
                        xs, ys = zip(*series[key][col], strict=True)
                        name = f"{_label(*_split(vk))}, {n} traj, {budget} budget"
                        ax.plot(
                            xs,
                            ys,
                            "-" if j == 0 else "--",
                            color=colors(c % colors.N),
                            label=name if (ax is axes[0] and j == 0) else None,
                        )
            if len(cols) > 1:
                title += f"\nsolid: {cols[0]}, dashed: {cols[1]}"
            ax.set_title(title, fontsize=9)
            ax.set_xlabel("env steps")
            ax.grid(alpha=0.3)
        fig.legend(loc="outside lower center", ncols=min(3, len(keys)), fontsize=7)
        fig.suptitle(f"SAIL diagnostics per iteration on {env} (mean over seeds)")
        png = md_path.with_name(f"{md_path.stem}_diagnostics_{env}.png")
        fig.savefig(png, dpi=110)
        plt.close(fig)
        lines += [f"![SAIL diagnostics on {env}]({png.name})", ""]
    return lines


def render_report(
    records: Sequence[Mapping[str, Any]],
    profile: AblationProfile,
    md_path: Path,
    *,
    command: str,
    reps: int = stats.DEFAULT_REPS,
    target_seeds: int = TARGET_SEEDS,
    ignored: int = 0,
) -> str:
    """The Markdown report of ``records`` (written to ``md_path``, plots beside it)."""
    ours = [r for r in records if parse_label(r.get("variant", "")) is not None]
    rows = group_rows(ours, profile)
    groups = analyse(rows, reps=reps)
    seeds = sorted({len(r.p) for r in rows})
    lines = [
        "# Ablation: SAIL's own parts",
        "",
        'Issue "SAIL\'s own parts must earn their place". Produced with '
        "`python -m benchmarks.ablation` (see `benchmarks/README.md` for the exact commands; "
        f"resumable), rendered with `{command}`.",
        "",
        f"{len(ours)} records, {len(rows)} cells; seeds per cell: "
        f"{', '.join(map(str, seeds)) or '-'} (target {target_seeds}; cells with fewer are "
        "marked †). P = (AER - random) / (teacher - random) on held-out evaluation episodes of "
        "the final model. Per cell: mean ± sample std over seeds, the interquartile mean (IQM, "
        "25 % trimmed mean) and 95 % stratified-bootstrap confidence intervals "
        f"(rliable, percentile, {reps} replications); P(full > X): rliable's probability of "
        "improvement of full SAIL over the row's variant (Mann-Whitney U over seed pairs, ties "
        'half), with its bootstrap CI. "Aggregate" pools the envs of a table (the seeds '
        "present in every env; the probability of improvement averaged over envs).",
    ]
    if ignored:
        lines += [
            "",
            f"{ignored} record(s) without a code commit were ignored (they do not reproduce "
            "on current code).",
        ]
    lines += ["", "Hardware and versions of the records:", "", *_versions(ours), ""]
    lines += ["## Variants", "", "| variant | name | algorithm | constructor arguments |"]
    lines += ["|---|---|---|---|"]
    for v in VARIANTS:
        kw = json.dumps(dict(v.kwargs)) if v.kwargs else "-"
        tag = " (redesign, by name only)" if v.redesign else ""
        lines.append(f"| {v.label}{tag} | `{v.name}` | {v.algo} | `{kw}` |")
    lines.append("")
    for g in groups:
        steps = sorted({f"{r.env} {_steps(r.steps)}" for r in g.rows if r.name != "bco"})
        traj = "trajectory" if g.n_demos == 1 else "trajectories"
        lines += [
            f"## {g.budget.capitalize()} budget, {g.n_demos} teacher {traj}",
            "",
            f"Env steps: {', '.join(steps)}"
            + (
                f"; BCO: its random phase, |A| x {profile.bco_random_per_action:,} steps."
                if any(r.name == "bco" for r in g.rows)
                else "."
            ),
            "",
            "| env | variant | steps | seeds | P mean ± std | mean 95% CI | IQM | IQM 95% CI | "
            "P(full > X) | its 95% CI |",
            "|---|---|---|---|---|---|---|---|---|---|",
        ]
        for r in g.rows:
            s = g.summaries[(r.env, r.variant_key)]
            poi = g.improvements.get((r.env, r.variant_key))
            n = f"{s.n}" + (" †" if s.n < target_seeds else "")
            lines.append(
                f"| {r.env} | {_label(r.name, r.diagnostics)} | {_steps(r.steps)} | {n} | "
                f"{_fmt(s.mean)} ± {_fmt(s.std)} | {_ci(s.mean_ci)} | {_fmt(s.iqm)} | "
                f"{_ci(s.iqm_ci)} | {_fmt(poi.p) if poi else '-'} | "
                f"{_ci(poi.ci) if poi else '-'} |"
            )
        if g.aggregates:
            lines += [
                "",
                "Aggregate over envs:",
                "",
                "| variant | envs | seeds per env | P mean | mean 95% CI | IQM | IQM 95% CI | "
                "P(full > X) | its 95% CI |",
                "|---|---|---|---|---|---|---|---|---|",
            ]
            for vk, (s, envs) in g.aggregates.items():
                poi = g.aggregate_improvements.get(vk)
                n = f"{s.n}" + (" †" if s.n < target_seeds else "")
                lines.append(
                    f"| {_label(*_split(vk))} | {', '.join(envs)} | {n} | {_fmt(s.mean)} | "
                    f"{_ci(s.mean_ci)} | {_fmt(s.iqm)} | {_ci(s.iqm_ci)} | "
                    f"{_fmt(poi.p) if poi else '-'} | {_ci(poi.ci) if poi else '-'} |"
                )
        png = md_path.with_name(
            f"{md_path.stem}_intervals_{g.budget.replace(' ', '-')}_{g.n_demos}.png"
        )
        if _plot_group(g, png):
            lines += ["", f"![IQM and 95% CI, {g.budget} budget, {g.n_demos} {traj}]({png.name})"]
        lines.append("")
    series = diagnostics_series(ours, profile)
    if series:
        lines += _diagnostics_section(series, md_path)
    text = "\n".join(lines).rstrip() + "\n"
    md_path.parent.mkdir(parents=True, exist_ok=True)
    md_path.write_text(text)
    return text


# --------------------------------------------------------------------------- CLI


def build_parser() -> argparse.ArgumentParser:
    """The command line (every option documented in ``--help``)."""
    parser = argparse.ArgumentParser(
        prog="python -m benchmarks.ablation",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument(
        "--profile",
        default="paper",
        choices=sorted(PROFILES_ABLATION),
        help="paper (default): the budgets above, 10 seeds, 100 evaluation episodes; smoke: "
        "tiny budgets, CartPole, 2 seeds, 5 trajectories, 10 evaluation episodes",
    )
    parser.add_argument(
        "--envs",
        default=None,
        help="comma-separated env ids and/or discrete, continuous, all (default: the "
        "profile's: the four discrete envs)",
    )
    parser.add_argument(
        "--variants",
        default=None,
        help=f"comma-separated variant names from {list(VARIANTS_BY_NAME)} (default: "
        f"{[v.name for v in VARIANTS if v.default]})",
    )
    parser.add_argument(
        "--seeds", type=int, default=None, help="seeds per cell, 0..n-1 (default: the profile's)"
    )
    parser.add_argument(
        "--teacher",
        default="auto",
        choices=["auto", "trained", "scripted"],
        help="auto (default): the committed trained teacher where there is one, else the "
        "scripted one (MountainCar)",
    )
    parser.add_argument(
        "--episodes",
        type=int,
        default=None,
        help="held-out evaluation episodes per record (default: the profile's)",
    )
    parser.add_argument(
        "--diagnostics",
        action="store_true",
        help="pass diagnostics=True to the SAIL cells; they get the label suffix +diag (cells "
        "of their own, reported as their own rows)",
    )
    parser.add_argument(
        "--out", type=Path, default=DEFAULT_OUT, help=f"JSONL results file (default {DEFAULT_OUT})"
    )
    parser.add_argument(
        "--dry-run",
        action="store_true",
        help="list the cells and their estimated core-seconds; run nothing",
    )
    parser.add_argument(
        "--report",
        action="store_true",
        help="render the records of --out into --md and PNGs beside it; run nothing",
    )
    parser.add_argument(
        "--md", type=Path, default=None, help="report file (default: --out with suffix .md)"
    )
    parser.add_argument(
        "--reps",
        type=int,
        default=stats.DEFAULT_REPS,
        help=f"bootstrap replications of the report's CIs (default {stats.DEFAULT_REPS})",
    )
    add_executor_args(parser)
    return parser


def _command(argv: Sequence[str]) -> str:
    return " ".join(["python -m benchmarks.ablation", *map(shlex.quote, argv)])


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser()
    args = parser.parse_args(argv)
    profile = PROFILES_ABLATION[args.profile]
    out: Path = args.out
    if args.report:
        records = load_records(out)
        kept = [r for r in records if reusable(r)]
        md = args.md or out.with_suffix(".md")
        render_report(
            kept,
            profile,
            md,
            command=_command(argv),
            reps=args.reps,
            target_seeds=args.seeds or profile.seeds,
            ignored=len(records) - len(kept),
        )
        print(f"{len(kept)} records -> {md}")
        return 0
    try:
        variants = parse_variants(args.variants)
    except ValueError as exc:
        parser.error(str(exc))
    envs = parse_envs(args.envs, profile)
    unknown = [e for e in envs if canonical_env_name(e) not in profile.budget]
    if unknown:
        parser.error(f"no budget for env(s) {unknown}; known: {list(ENV_GROUPS['all'])}")
    cells = build_cells(
        profile,
        variants,
        envs,
        seeds=args.seeds or profile.seeds,
        teacher=args.teacher,
        diagnostics=args.diagnostics,
        eval_episodes=args.episodes,
    )
    if args.dry_run:
        results = sorted({*RESULTS_DIR.glob("*.jsonl"), out} - {stale_path(out)})
        print(dry_run(cells, profile, out, args.workers, results))
        return 0
    moved = retire_stale(out)
    if moved:
        print(f"{moved} record(s) without a code commit moved to {stale_path(out)}; re-running")
    run_cells(cells, out, executor=executor_from_args(args))
    print(f"{len(load_records(out))} records in {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
