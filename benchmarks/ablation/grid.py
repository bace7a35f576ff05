"""The ablation's grid: variants, profiles, cells, which records are reused, cost estimate."""

from __future__ import annotations

import dataclasses
import json
import statistics
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

from benchmarks.harness import RESULTS_DIR, Cell, load_records
from benchmarks.records import reusable
from benchmarks.run import (
    _SMOKE_LFO,
    CONTINUOUS_ENVS,
    CONTINUOUS_LFO,
    ENVS,
    N_ACTIONS,
    PROFILES,
    stands,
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
    by_key = {c.key: c for c in cells}
    done = {r["key"] for r in load_records(out) if reusable(r) and stands(r, by_key)}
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
