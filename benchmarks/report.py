"""Render the benchmark grid (``benchmarks.run``) as the paper's tables, beside its numbers.

    python -m benchmarks.report [--results benchmarks/results/grid.jsonl]
                                [--out benchmarks/results/report.md]

Writes a Markdown report with

* Table I: algorithm x env, AER and P (ours beside the paper's);
* Table II: SAIL's P by number of teacher trajectories;
* Table III: SAIL's discriminator accuracy, generator loss and P;
* in words, every (env, baseline) where SAIL does not beat the baseline;
* PNG plots next to the report: P against env steps per env and algorithm (records'
  ``curve``), and D accuracy / G loss over env steps where recorded.

Every number in the report is computed from the JSONL records, except those of
:data:`PAPER`, which are copied from the paper. Cells whose records were retired to
``<results>.stale.jsonl`` (made before records carried their commit, or with settings a
profile has changed since; ``benchmarks.run`` re-runs them) and not yet re-run are reported
from the stale records, marked †, so a table never loses a cell while a grid is being
regenerated.
"""

from __future__ import annotations

import argparse
import functools
from collections import Counter, defaultdict
from pathlib import Path
from typing import Any

import numpy as np

from benchmarks.harness import RESULTS_DIR, first_reaching, load_records
from benchmarks.records import code_version, same_code, stale_path, version_counts
from sail_sb3.common.compat import canonical_env_name
from sail_sb3.evaluation import performance

ENVS = ("CartPole-v1", "MountainCar-v0", "Acrobot-v1", "LunarLander")

#: The paper's published numbers (Monteiro, Gavenski, Meneguzzi, Barros, "Self-Supervised
#: Adversarial Imitation Learning", papers/sail-paper.tex). They are data from the paper, not
#: our measurements. ``None`` where the paper prints no value.
PAPER: dict[str, Any] = {
    # Table I ("SAIL and baselines results for all environments", label tab:results):
    # algorithm -> env -> (AER mean, AER std, P).
    "table1": {
        "Random": {
            "CartPole-v1": (21.92, None, 0.0),
            "MountainCar-v0": (-200.0, 0.0, 0.0),
            "Acrobot-v1": (-499.36, None, 0.0),
            "LunarLander": (-170.47, None, 0.0),
        },
        "Expert": {
            "CartPole-v1": (500.0, 0.0, 1.0),
            "MountainCar-v0": (-98.03, 8.17, 1.0),
            "Acrobot-v1": (-74.85, 8.61, 1.0),
            "LunarLander": (256.79, 21.38, 1.0),
        },
        "bc": {
            "CartPole-v1": (218.53, 160.71, 0.37),
            "MountainCar-v0": (-102.06, 4.23, 0.97),
            "Acrobot-v1": (-80.21, 3.61, 0.99),
            "LunarLander": (63.05, 79.50, 0.63),
        },
        "gail": {
            "CartPole-v1": (302.03, 158.96, 0.41),
            "MountainCar-v0": (-200.0, 0.0, 0.0),
            "Acrobot-v1": (-274.27, 116.85, 0.54),
            "LunarLander": (120.21, 28.03, 0.66),
        },
        "gaifo": {
            "CartPole-v1": (500.0, 0.0, 1.0),
            "MountainCar-v0": (-200.0, 0.0, 0.0),
            "Acrobot-v1": (-128.20, 15.88, 0.85),
            "LunarLander": (200.0, 29.95, 0.86),
        },
        "iupe": {
            "CartPole-v1": (500.0, 0.0, 1.0),
            "MountainCar-v0": (-166.97, 18.34, 0.32),
            "Acrobot-v1": (-75.65, 12.85, 1.0),
            "LunarLander": (-81.34, 74.5, 0.21),
        },
        "sail": {
            "CartPole-v1": (500.0, 0.0, 1.0),
            "MountainCar-v0": (-99.35, 1.84, 0.99),
            "Acrobot-v1": (-78.84, 0.41, 0.99),
            "LunarLander": (183.62, 5.63, 0.83),
        },
    },
    # Table II ("Results for SAIL with different sample sizes", label tab:efficiency):
    # env -> trajectories -> (P, AER avg, AER min, AER max, SD). The CartPole 1-trajectory
    # AER avg reads 1.55 in the paper (inconsistent with its P of 0.55); copied as printed.
    "table2": {
        "CartPole-v1": {
            1: (0.55, 1.55, 86.23, 457.30, 133.98),
            25: (1.0, 500.0, 500.0, 500.0, 0.0),
            50: (1.0, 500.0, 500.0, 500.0, 0.0),
            75: (1.0, 500.0, 500.0, 500.0, 0.0),
            100: (1.0, 500.0, 500.0, 500.0, 0.0),
        },
        "MountainCar-v0": {
            1: (0.0, -200.0, -200.0, -200.0, 0.0),
            25: (0.87, -109.96, -114.40, -103.60, 4.21),
            50: (0.96, -101.78, -103.70, -99.11, 2.02),
            75: (0.99, -99.35, -102.10, -97.38, 1.84),
            100: (0.98, -101.31, -109.90, -97.87, 4.93),
        },
        "Acrobot-v1": {
            1: (0.98, -87.47, -112.20, -77.75, 14.03),
            25: (0.99, -77.95, -79.75, -76.78, 1.16),
            50: (0.99, -79.33, -80.33, -78.23, 0.96),
            75: (0.99, -78.84, -79.46, -78.46, 0.41),
            100: (0.99, -79.36, -80.72, -76.43, 1.73),
        },
        "LunarLander": {
            1: (0.31, -30.13, -76.95, 55.28, 52.28),
            25: (0.86, 196.50, 148.0, 242.20, 36.86),
            50: (0.83, 133.19, -24.84, 207.30, 98.04),
            75: (0.83, 183.62, 175.20, 188.90, 5.63),
            100: (0.81, 151.26, 10.72, 204.50, 79.45),
        },
    },
    # Table III ("Discriminator's accuracy, Generator's loss and Policy's performance",
    # label tab:mimic): env -> (D accuracy %, its std, G loss, P).
    "table3": {
        "CartPole-v1": (49.44, 1.12, 0.0015, 1.0),
        "MountainCar-v0": (49.76, 0.83, 0.0029, 0.98),
        "Acrobot-v1": (50.13, 3.21, 0.8685, 0.99),
        "LunarLander": (49.08, 1.28, 0.0308, 0.81),
    },
}

#: Display names; the paper has no "equal-budget"/"own-budget" split.
NAMES = {"sail": "SAIL", "iupe": "IUPE", "bco": "BCO", "gaifo": "GAIfO", "bc": "BC", "gail": "GAIL"}
ORDER = ("bc", "gail", "gaifo", "bco", "iupe", "sail")


def _fmt(x: float | None, digits: int = 2) -> str:
    return "-" if x is None or not np.isfinite(x) else f"{x:.{digits}f}"


@functools.lru_cache(maxsize=256)
def _same_code(a: str | None, b: str | None, algo: str | None) -> bool:
    return same_code(a, b, algo=algo)


def made_by(record: dict[str, Any], commit: str | None) -> bool:
    """Whether ``record`` was made by the code of ``commit`` (the same commit, or one whose
    code files are the same for the record's algorithm: a later commit that only added
    results or docs, changed a profile or another algorithm's own sub-package), without
    uncommitted changes, and with the settings the profiles give its key now (not
    :func:`benchmarks.run.superseded`: a profile changed since the run)."""
    code = record.get("code") or {}
    algo = record.get("algo")
    return (
        code.get("dirty") is False
        and _same_code(code.get("commit"), commit, algo if isinstance(algo, str) else None)
        and not _superseded(record)
    )


def _superseded(record: dict[str, Any]) -> bool:
    from benchmarks.run import cell_json

    try:
        settings = cell_json(record)
    except (KeyError, TypeError, ValueError):  # not a grid's record
        return False
    return _superseded_settings(str(record.get("key")), settings)


@functools.lru_cache(maxsize=4096)
def _superseded_settings(key: str, settings: str) -> bool:
    import json

    from benchmarks.run import superseded

    try:
        return superseded({**json.loads(settings), "key": key})
    except (KeyError, TypeError, ValueError):  # not a grid's record
        return False


def _mark(rs: list[dict[str, Any]], commit: str | None) -> str:
    """``†`` where a group holds runs made by other code than ``commit`` (none: no marks)."""
    return "" if commit is None or all(made_by(r, commit) for r in rs) else " †"


def provenance(records: list[dict[str, Any]], commit: str | None) -> list[str]:
    """Which code made the records: runs per commit, against the commit being reported."""
    counts: Counter[str] = Counter()
    for r in records:
        code = r.get("code") or {}
        if not code.get("commit"):
            counts["unknown (made before records carried their commit)"] += 1
        else:
            tag = f"`{code['commit'][:10]}`" + (
                " with uncommitted changes" if code["dirty"] else ""
            )
            counts[tag + (" (this commit)" if code["commit"] == commit else "")] += 1
    stale = sum(not made_by(r, commit) for r in records)
    lines = [
        f"Reported at commit `{commit[:10] if commit else 'unknown'}`: {stale} of "
        f"{len(records)} runs were made by other code (marked † in Tables I and II: their "
        "numbers may not reproduce on this commit, or a profile now gives their cells other "
        "settings; re-run them to regenerate).",
        "",
        "| code | runs |",
        "|---|---|",
    ]
    lines += [f"| {tag} | {n} |" for tag, n in counts.most_common()]
    return lines


def versions_lines(records: list[dict[str, Any]], commit: str | None) -> list[str]:
    """One Markdown bullet per ``versions`` entry: each value with its runs, and how many of
    them other code made (the same seed on another CPU or library version is another run)."""
    other = version_counts(r for r in records if not made_by(r, commit))
    lines = []
    for key, counts in version_counts(records).items():
        values = []
        for value, n in counts.most_common():
            m = other.get(key, Counter())[value]
            values.append(f"`{value}` ({n} runs" + (f", {m} †)" if m else ")"))
        lines.append(f"* {key}: " + ", ".join(values))
    return lines


def _label(algo: str, variant: str) -> str:
    name = NAMES.get(algo, algo)
    return name if variant == "default" else f"{name} ({variant})"


def _steps(n: int) -> str:
    return (
        f"{n // 1_000_000}M" if n % 1_000_000 == 0 else f"{n // 1000}k" if n % 1000 == 0 else str(n)
    )


def _groups(records: list[dict[str, Any]]) -> dict[tuple[str, str, str, int], list[dict]]:
    """Runs by (algorithm, variant, env, trajectories). Runs of one variant at several budgets
    in the same env are never pooled: the largest budget keeps the variant's name, each smaller
    one is a variant of its own named with its budget (e.g. ``default, 200k steps``)."""
    budgets: dict[tuple[str, str, str, int], set[int]] = defaultdict(set)
    for r in records:
        key = (r["algo"], r["variant"], canonical_env_name(r["env"]), int(r["n_demos"]))
        budgets[key].add(int(r["timesteps"]))
    out: dict[tuple[str, str, str, int], list[dict]] = defaultdict(list)
    for r in records:
        algo, variant, env = r["algo"], r["variant"], canonical_env_name(r["env"])
        steps = int(r["timesteps"])
        if steps != max(budgets[(algo, variant, env, int(r["n_demos"]))]):
            variant = f"{variant}, {_steps(steps)} steps"
        out[(algo, variant, env, int(r["n_demos"]))].append(r)
    return out


def _mean(values: list[float]) -> float:
    return float(np.mean(values)) if values else float("nan")


def _std(values: list[float]) -> float:
    return float(np.std(values)) if values else float("nan")


def main_demos(records: list[dict[str, Any]]) -> int | None:
    """The trajectory count shared by the most algorithms (Table I's), ties to the smaller."""
    by_n: Counter[int] = Counter()
    for n in {int(r["n_demos"]) for r in records}:
        by_n[n] = len({(r["algo"], r["variant"]) for r in records if r["n_demos"] == n})
    if not by_n:
        return None
    return sorted(by_n.items(), key=lambda kv: (-kv[1], kv[0]))[0][0]


def _envs(records: list[dict[str, Any]]) -> list[str]:
    present = {canonical_env_name(r["env"]) for r in records}
    return [e for e in ENVS if e in present] + sorted(present - set(ENVS))


def _long_budget_words(records: list[dict[str, Any]]) -> str:
    """``; `long-budget`: ...`` naming its env steps per env, from the records ('' if none)."""
    steps: dict[str, set[int]] = {}
    for r in records:
        if r["variant"] == "long-budget":
            steps.setdefault(canonical_env_name(r["env"]), set()).add(int(r["timesteps"]))
    if not steps:
        return ""
    per_env = ", ".join(f"{e} {'/'.join(_steps(t) for t in sorted(ts))}" for e, ts in steps.items())
    return (
        f"; `long-budget`: GAIL/GAIfO given far more env steps ({per_env}), to see where "
        "they level off"
    )


def _runs(counts: list[int]) -> str:
    """A row's runs: one number where every env has the same, else one per env in column
    order (``5/2/2/1``), so a row filled unevenly is not read as fully seeded."""
    return str(counts[0]) if len(set(counts)) == 1 else "/".join(map(str, counts))


def table1(
    records: list[dict[str, Any]], n: int, commit: str | None = None
) -> tuple[list[str], list[str]]:
    """Table I rows and the sentences on where SAIL does not beat a baseline (``†``: runs
    made by other code than ``commit``)."""
    groups = _groups(records)
    envs = _envs(records)
    head = "| algorithm | runs | " + " | ".join(
        f"{e} AER (ours) | {e} P (ours) | {e} P (paper)" for e in envs
    )
    lines = [head + " |", "|---|---|" + "---|---|---|" * len(envs)]
    for ref in ("Random", "Expert"):
        cells = []
        for e in envs:
            rs = [r for r in records if canonical_env_name(r["env"]) == e]
            key = "random_return" if ref == "Random" else "teacher_return"
            ours = rs[0][key] if rs else None
            paper = PAPER["table1"][ref].get(e)
            p_ours = (
                performance(ours, rs[0]["random_return"], rs[0]["teacher_return"]) if rs else None
            )
            cells.append(f"{_fmt(ours)} | {_fmt(p_ours)} | ")
            cells[-1] += _fmt(paper[2]) if paper else "-"
        lines.append(f"| {ref} (measured) | - | " + " | ".join(cells) + " |")
    variants = sorted(
        {(a, v) for (a, v, _, m) in groups if m == n},
        key=lambda av: (ORDER.index(av[0]) if av[0] in ORDER else 99, av[1]),
    )
    p_of: dict[tuple[str, str, str], float] = {}
    for algo, variant in variants:
        cells, counts = [], []
        for e in envs:
            rs = groups.get((algo, variant, e, n), [])
            counts.append(len(rs))
            aers, ps = [r["aer"] for r in rs], [r["p"] for r in rs]
            paper = PAPER["table1"].get(algo, {}).get(e)
            if rs:
                p_of[(algo, variant, e)] = _mean(ps)
                cells.append(
                    f"{_fmt(_mean(aers))} ± {_fmt(_std(aers))} | {_fmt(_mean(ps))}"
                    f"{_mark(rs, commit)} | {_fmt(paper[2]) if paper else '-'}"
                )
            else:
                cells.append(f"- | - | {_fmt(paper[2]) if paper else '-'}")
        lines.append(f"| {_label(algo, variant)} | {_runs(counts)} | " + " | ".join(cells) + " |")
    words = []
    for e in envs:
        sail = p_of.get(("sail", "default", e))
        if sail is None:
            words.append(f"- {e}: no SAIL runs at {n} trajectories.")
            continue
        for algo, variant in variants:
            if algo == "sail" or (algo, variant, e) not in p_of:
                continue
            other = p_of[(algo, variant, e)]
            if sail <= other:
                words.append(
                    f"- {e}: SAIL (P {_fmt(sail)}) does **not** beat {_label(algo, variant)} "
                    f"(P {_fmt(other)})."
                )
    if not words:
        words.append("- SAIL's mean P beats every baseline on every env measured.")
    return lines, words


def table2(records: list[dict[str, Any]], commit: str | None = None) -> list[str]:
    groups = _groups(records)
    envs = _envs(records)
    counts = sorted({int(r["n_demos"]) for r in records if r["algo"] == "sail"})
    lines = [
        "| env | trajectories | runs | P (ours) | AER avg | AER min | AER max | SD "
        "| P (paper) | AER avg (paper) |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for e in envs:
        for n in counts:
            rs = groups.get(("sail", "default", e, n), [])
            paper = PAPER["table2"].get(e, {}).get(n)
            if not rs and paper is None:
                continue
            aers = [r["aer"] for r in rs]
            lines.append(
                f"| {e} | {n} | {len(rs)} | "
                f"{_fmt(_mean([r['p'] for r in rs]))}{_mark(rs, commit)} | "
                f"{_fmt(_mean(aers))} | {_fmt(min(aers) if aers else None)} | "
                f"{_fmt(max(aers) if aers else None)} | {_fmt(_std(aers))} | "
                f"{_fmt(paper[0]) if paper else '-'} | {_fmt(paper[1]) if paper else '-'} |"
            )
    return lines


def table3(records: list[dict[str, Any]], n: int) -> list[str]:
    groups = _groups(records)
    lines = [
        "| env | runs | D accuracy % (ours) | G loss (ours) | P (ours) | D accuracy % (paper) "
        "| G loss (paper) | P (paper) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for e in _envs(records):
        rs = groups.get(("sail", "default", e, n), [])
        d = [100 * r["d_accuracy"] for r in rs if r.get("d_accuracy") is not None]
        g = [r["g_loss"] for r in rs if r.get("g_loss") is not None]
        paper = PAPER["table3"].get(e)
        lines.append(
            f"| {e} | {len(rs)} | {_fmt(_mean(d))} ± {_fmt(_std(d))} | {_fmt(_mean(g), 4)} | "
            f"{_fmt(_mean([r['p'] for r in rs]))} | "
            + (
                f"{_fmt(paper[0])} ± {_fmt(paper[1])} | {_fmt(paper[2], 4)} | {_fmt(paper[3])} |"
                if paper
                else "- | - | - |"
            )
        )
    return lines


#: P levels of the sample-efficiency table.
EFFICIENCY_LEVELS = (0.9, 0.99)


#: Change of the mean learning curve over its last quarter below which it counts as flat.
PLATEAU_TOLERANCE = 0.05


def curve_end(rs: list[dict[str, Any]]) -> str:
    """Where runs stand on their learning curve at the end of their budget: the mean curve's
    last quarter of points against the quarter before (``flat``, ``rising +d``, ``falling
    -d``), so a budget too small for a method shows as such."""
    curves = [[p["p"] for p in r.get("curve") or []] for r in rs]
    length = min((len(c) for c in curves), default=0)
    if length < 4:
        return "-"
    mean = np.mean([c[:length] for c in curves], axis=0)
    q = max(1, length // 4)
    delta = float(mean[-q:].mean() - mean[-2 * q : -q].mean())
    if abs(delta) < PLATEAU_TOLERANCE:
        return f"flat ({delta:+.2f})"
    return f"{'rising' if delta > 0 else 'falling'} {delta:+.2f}"


def efficiency_table(records: list[dict[str, Any]], n: int) -> list[str]:
    """Env steps to first reach each P level on the learning curves (held-out seeds), per
    algorithm and env: runs that got there, their median, and the ratio to SAIL's median."""
    groups = _groups(records)
    head = "| env | algorithm | runs with a curve | end of curve | " + " | ".join(
        f"reached P >= {lv} | median steps | x SAIL" for lv in EFFICIENCY_LEVELS
    )
    lines = [head + " |", "|---|---|---|---|" + "---|---|---|" * len(EFFICIENCY_LEVELS)]
    for e in _envs(records):
        medians: dict[tuple[str, str, float], float] = {}
        rows = []
        keys = sorted(
            {(a, v) for (a, v, env, m) in groups if env == e and m == n},
            key=lambda av: (ORDER.index(av[0]) if av[0] in ORDER else 99, av[1]),
        )
        for algo, variant in keys:
            rs = [r for r in groups[(algo, variant, e, n)] if r.get("curve")]
            if not rs:
                continue
            cells = []
            for lv in EFFICIENCY_LEVELS:
                points = (first_reaching(r, lv) for r in rs)
                hits = [int(p["timesteps"]) for p in points if p is not None]
                med = float(np.median(hits)) if hits else None
                if med is not None:
                    medians[(algo, variant, lv)] = med
                cells.append((len(hits), med))
            rows.append((algo, variant, len(rs), curve_end(rs), cells))
        for algo, variant, runs, end, cells in rows:
            parts = []
            for lv, (hits, med) in zip(EFFICIENCY_LEVELS, cells, strict=True):
                sail = medians.get(("sail", "default", lv))
                ratio = _fmt(med / sail) if med is not None and sail else "-"
                parts.append(f"{hits}/{runs} | {_fmt(med, 0)} | {ratio}")
            label = _label(algo, variant)
            lines.append(f"| {e} | {label} | {runs} | {end} | " + " | ".join(parts) + " |")
    return lines


def cost_table(records: list[dict[str, Any]]) -> list[str]:
    """Per env and algorithm: P, training wall time and peak memory of each run's process.

    ``peak_rss_mb`` is the resident-memory high-water mark of the worker process that ran the
    cell; only records with ``peak_rss_scope == "cell"`` (one fresh process per cell:
    ``--workers`` >= 2) are shown, as in-process runs record the driver's peak so far.
    """
    rows = [
        "| env | algorithm | trajectories | runs | P mean ± std | train wall s (mean) | "
        "peak RSS MiB (max) |",
        "|---|---|---|---|---|---|---|",
    ]
    groups = _groups(records)
    for env in _envs(records):
        for (algo, variant, e, n), rs in sorted(groups.items()):
            if e != env:
                continue
            p = [r["p"] for r in rs]
            walls = [r["train_wall_s"] for r in rs if r.get("train_wall_s") is not None]
            rss = [r["peak_rss_mb"] for r in rs if r.get("peak_rss_scope") == "cell"]
            rows.append(
                f"| {env} | {_label(algo, variant)} | {n} | {len(rs)} | "
                f"{_fmt(_mean(p))} ± {_fmt(_std(p))} | {_fmt(_mean(walls), 0)} | "
                f"{_fmt(max(rss) if rss else None, 0)} |"
            )
    return rows


def _mean_curve(rs: list[dict[str, Any]], field: str) -> tuple[np.ndarray, np.ndarray]:
    """Mean of ``field`` over runs at each curve point index (points are at fixed steps)."""
    by_step: dict[int, list[tuple[float, float]]] = defaultdict(list)
    for r in rs:
        points = [p for p in (r.get("curve") or []) if p.get(field) is not None]
        for i, p in enumerate(points):
            by_step[i].append((p["timesteps"], p[field]))
    idx = sorted(by_step)
    x = np.array([np.mean([t for t, _ in by_step[i]]) for i in idx])
    y = np.array([np.mean([v for _, v in by_step[i]]) for i in idx])
    return x, y


def _colours(groups: dict[tuple[str, str, str, int], list[dict]]) -> dict[str, Any]:
    """One colour per (algorithm, variant) label, the same in every plot of the report."""
    import matplotlib

    labels = sorted({_label(a, v) for (a, v, _, _) in groups})
    cycle = matplotlib.colormaps["tab10"]
    return {label: cycle(i % 10) for i, label in enumerate(labels)}


def plots(
    records: list[dict[str, Any]], out_dir: Path, n: int | None, prefix: str = ""
) -> list[Path]:
    """P against env steps per env (all algorithms); D accuracy / G loss where recorded."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    written: list[Path] = []
    groups = _groups(records)
    colour = _colours(groups)
    for e in _envs(records):
        fig, ax = plt.subplots(figsize=(7, 4.5))
        for (algo, variant, env, m), rs in sorted(groups.items()):
            if env != e or (n is not None and m != n):
                continue
            x, y = _mean_curve(rs, "p")
            final_x = _mean([r["env_steps"] for r in rs])
            final_y = _mean([r["p"] for r in rs])
            label = _label(algo, variant)
            if algo == "bc":  # no env steps: its final P as a horizontal line
                ax.axhline(final_y, ls="--", lw=1, color=colour[label], label=f"{label} (final)")
                continue
            ax.plot(
                np.append(x, final_x),
                np.append(y, final_y),
                marker=".",
                color=colour[label],
                label=label,
            )
            ax.plot([final_x], [final_y], marker="*", ms=10, color=colour[label])
        ax.axhline(1.0, color="grey", lw=0.5)
        ax.axhline(0.0, color="grey", lw=0.5)
        ax.set_xlabel("env steps")
        ax.set_ylabel("P (curve: held-out curve seeds; star: final, evaluation seeds)")
        ax.set_title(f"{e}: P against env steps" + (f" ({n} trajectories)" if n else ""))
        ax.legend(fontsize=7)
        path = out_dir / f"{prefix}p_vs_steps_{e}.png"
        fig.tight_layout()
        fig.savefig(path, dpi=100)
        plt.close(fig)
        written.append(path)

        series = []
        for (algo, variant, env, m), rs in sorted(groups.items()):
            if env != e or (n is not None and m != n):
                continue
            for field in ("discriminator_accuracy", "generator_loss"):
                x, y = _mean_curve(rs, field)
                if len(x) == 0 and any(r.get("train_history") for r in rs):
                    hist = [h for h in rs[0]["train_history"] if h.get(field) is not None]
                    x = np.array([h["timesteps"] for h in hist])
                    y = np.array([h[field] for h in hist])
                if len(x):
                    series.append((field, _label(algo, variant), x, y))
        if series:
            fig, axes = plt.subplots(1, 2, figsize=(12, 4.5))
            for field, label, x, y in series:
                axes[0 if field == "discriminator_accuracy" else 1].plot(
                    x, y, marker=".", color=colour[label], label=label
                )
            axes[0].set_title(f"{e}: discriminator accuracy", fontsize=10)
            axes[0].axhline(0.5, color="grey", lw=0.5)
            # two lines, so the title fits its axes
            axes[1].set_title(
                f"{e}: generator loss\n(SAIL: G's MSE; GAIL/GAIfO: PPO loss)", fontsize=10
            )
            for a in axes:
                a.set_xlabel("env steps")
                a.legend(fontsize=7)
            path = out_dir / f"{prefix}d_g_{e}.png"
            fig.tight_layout()
            fig.savefig(path, dpi=100)
            plt.close(fig)
            written.append(path)
    return written


def report_records(results: Path) -> list[dict[str, Any]]:
    """The records of ``results``, and those of its stale file whose cells it lacks."""
    records = load_records(results)
    keys = {r["key"] for r in records}
    stale = {r["key"]: r for r in load_records(stale_path(results))}  # the last one of a key
    return records + [r for key, r in stale.items() if key not in keys]


def render(results: Path, out: Path) -> str:
    """Write the report (and its PNGs next to it); returns the Markdown."""
    records = report_records(results)
    if not records:
        raise SystemExit(f"no records in {results}: run `python -m benchmarks.run` first")
    out.parent.mkdir(parents=True, exist_ok=True)
    n = main_demos(records)
    assert n is not None
    commit = code_version()["commit"]
    t1, words = table1(records, n, commit)
    try:
        # report.md keeps the plain names; other reports beside it prefix theirs (no clashes)
        prefix = "" if out.name == "report.md" else f"{out.stem}-"
        pngs = plots(records, out.parent, n, prefix)
        plot_lines = [f"![{p.stem}]({p.name})" for p in pngs]
    except ImportError:  # matplotlib is optional (installed on the compat stack)
        plot_lines = ["matplotlib is not installed: no plots (`pip install matplotlib`)."]
    by_env: dict[str, set[str]] = {}
    for r in records:
        by_env.setdefault(canonical_env_name(r["env"]), set()).add(r["teacher"])
    teachers = [f"{env} {'/'.join(sorted(kinds))}" for env, kinds in by_env.items()]
    episodes = sorted({r["eval_episodes"] for r in records})
    text = [
        "# LfO benchmark report",
        "",
        f"Results: `{results.name}` ({len(records)} runs; teacher per env: {', '.join(teachers)}; "
        f"{', '.join(map(str, episodes))} held-out evaluation episodes per run). Our AER is "
        "the mean over runs (seeds) ± its std across runs; P = (AER - random) / "
        "(teacher - random) with the random and teacher returns measured by the same protocol. "
        "Paper columns are copied from the paper (`PAPER` in benchmarks/report.py), not "
        "measured. BC and GAIL learn from the teacher's actions; the others from observations "
        "only. `equal-budget`: the env steps SAIL had; `own-budget`: the baseline's default"
        + _long_budget_words(records)
        + ". `runs`: seeds per row, one number per env in column order where they differ.",
        "",
        f"## Table I: algorithms x environments ({n} trajectories)",
        "",
        *t1,
        "",
        "Where SAIL does not beat a baseline (mean P over runs):",
        "",
        *words,
        "",
        "## Table II: SAIL by number of teacher trajectories",
        "",
        *table2(records, commit),
        "",
        f"## Table III: SAIL's discriminator accuracy, generator loss and P ({n} trajectories)",
        "",
        *table3(records, n),
        "",
        "D accuracy and G loss are SAIL's `last_train_stats` at the end of training.",
        "",
        f"## Sample efficiency ({n} trajectories)",
        "",
        *efficiency_table(records, n),
        "",
        "Env steps at the first learning-curve evaluation (every `curve_freq` steps, on held-out "
        "seeds) with P at or above the level; `x SAIL`: the ratio of medians to SAIL's. A run "
        "that never got there is counted in `runs` only; BC and BCO have no curve. `end of "
        "curve`: the mean curve's last quarter against the quarter before (flat within "
        f"{PLATEAU_TOLERANCE}, else still rising or falling): a method still rising at the end "
        "of its budget had too few steps to show where it plateaus.",
        "",
        *(
            [
                "## Cost: training time and peak memory",
                "",
                *cost_table(records),
                "",
                "Training wall time excludes evaluation; peak RSS is the resident-memory "
                "high-water mark of the process that ran the cell (runs made in one process "
                "with others, `--workers 1`, show `-`).",
                "",
            ]
            if any("peak_rss_mb" in r for r in records)
            else []
        ),
        "## Plots",
        "",
        *plot_lines,
        "",
        "## Which code made these numbers",
        "",
        *provenance(records, commit),
        "",
        "Hardware and versions (runs per value, † = made by other code than this commit):",
        "",
        *versions_lines(records, commit),
        "",
    ]
    md = "\n".join(text)
    out.write_text(md)
    return md


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--results", type=Path, default=RESULTS_DIR / "grid.jsonl")
    parser.add_argument(
        "--out", type=Path, default=None, help="Markdown report (default: report.md beside it)"
    )
    args = parser.parse_args(argv)
    out = args.out or args.results.parent / "report.md"
    render(args.results, out)
    print(f"report written to {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
