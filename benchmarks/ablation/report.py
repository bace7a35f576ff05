"""The ablation's report: rows per cell, rliable statistics, interval and diagnostics plots."""

from __future__ import annotations

import dataclasses
import json
import math
import statistics
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

from benchmarks import stats
from benchmarks.ablation.grid import (
    DIAG,
    ENV_GROUPS,
    REFERENCE,
    TARGET_SEEDS,
    VARIANTS,
    VARIANTS_BY_NAME,
    AblationProfile,
    parse_label,
)
from benchmarks.records import version_counts
from sail_sb3.common.compat import canonical_env_name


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
    lines = [f"* {k}: {', '.join(sorted(v))}" for k, v in version_counts(records).items()]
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
