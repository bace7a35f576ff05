"""What SAIL's discriminator filter keeps on LunarLander, and where its inverse model errs.

The SAIL paper motivates the filter with LunarLander's ground-contact states, where the
teacher mostly does nothing and an inverse model trained on random play labels those pairs
badly. This probe trains SAIL (the ablation's full-SAIL arguments for LunarLander, plus
``--set``: with none, the run of the ablation's cell of that seed and budget) and records
after every iteration, split by the state a transition starts in (a leg touching the ground
or none) and by the action:

* on the teacher's state pairs (their true actions read from the prepared ``-full.npz``; SAIL
  itself never reads them): how often M's labels (the draws of line 8, and M's mode) and pi's
  mode (after line 9) equal the teacher's action, and how many pairs are contact / no-op;
* on the student's transitions of the iteration's rollouts (line 12): their share in contact
  and with the no-op action, D's mean teacher probability and the fraction the filter keeps
  (``filter_threshold``) in each group.

    python -m benchmarks.filter_probe --seeds 0,1

Records (one per run, with the per-iteration rows) go to
``benchmarks/results/filter_probe.jsonl`` (resumable by ``env|variant|seed``); the summary to
``filter_probe.md`` and the per-iteration plot to ``filter_probe.png``.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from benchmarks.harness import RESULTS_DIR, load_records, prepare
from benchmarks.probes import probe_parser, run_seeds, train_probed, write_summary
from sail_sb3.common.compat import versions

#: LunarLander's observation: x, y, vx, vy, angle, angular velocity, leg 1 and leg 2 contact.
CONTACT_DIMS = (6, 7)
#: LunarLander's "do nothing" action.
NO_OP = 0
#: The groups of a transition (rows: states it starts in, actions): name -> mask.
GROUPS = ("all", "contact", "free", "noop")


def groups(states: np.ndarray, actions: np.ndarray) -> dict[str, np.ndarray]:
    """Boolean masks of the transitions starting in ``states`` (rows) with ``actions``: every
    one, a leg on the ground, no leg on the ground, the no-op action."""
    contact = (states[:, list(CONTACT_DIMS)] > 0.5).any(axis=1)
    return {
        "all": np.ones(len(states), dtype=bool),
        "contact": contact,
        "free": ~contact,
        "noop": np.asarray(actions).reshape(-1) == NO_OP,
    }


def _rate(values: np.ndarray, mask: np.ndarray) -> float | None:
    return float(values[mask].mean()) if mask.any() else None


def probe(
    env_id: str,
    seed: int,
    variant: str,
    extra: dict[str, Any],
    *,
    timesteps: int,
    episodes: int,
    n_demos: int = 25,
    ref_episodes: int = 100,
    cache: Path,
    keep_top: float | None = None,
) -> dict[str, Any]:
    """One SAIL run with its per-iteration rows; returns the run's record.

    ``keep_top`` (an experiment, not a library switch): line 12 keeps each iteration's
    ``keep_top`` fraction of the student's transitions that D finds most teacher-like (by
    rank: calibration-free), instead of those at or above ``filter_threshold``.
    """
    import torch as th

    from benchmarks.ablation.grid import PROFILES_ABLATION, VARIANTS_BY_NAME, cell_kwargs
    from sail_sb3 import SAIL
    from sail_sb3.common.buffers import StudentTrajectory
    from sail_sb3.common.compat import canonical_env_name
    from sail_sb3.common.hyperparams import parse_hyperparams
    from sail_sb3.evaluation import evaluate, performance

    if canonical_env_name(env_id) != "LunarLander":
        raise SystemExit(f"this probe reads LunarLander's leg-contact flags, not {env_id}'s")
    if keep_top is not None and not (0.0 < keep_top <= 1.0):
        raise SystemExit(f"--keep-top must be in (0, 1], got {keep_top}")
    th.set_num_threads(1)
    full_sail = VARIANTS_BY_NAME["full"]
    ablation_kwargs = cell_kwargs(PROFILES_ABLATION["paper"], full_sail, env_id, False)
    kwargs = parse_hyperparams({**ablation_kwargs, **extra})
    prep = prepare(env_id, n_demos, "trained", ref_episodes, cache)
    full = np.load(prep["full"])
    true_acts = np.asarray(full["acts"]).reshape(-1)
    rows: list[dict[str, Any]] = []

    class Probed(SAIL):
        def _label_teacher(self) -> th.Tensor:
            labels = super()._label_teacher()
            obs, next_obs = self._teacher
            with th.no_grad():
                mode = self.idm_head.mode(self.idm(obs, next_obs))
            g = groups(obs.cpu().numpy(), true_acts)
            row: dict[str, Any] = {"iteration": self._iteration + 0}
            for name, mask in g.items():
                row[f"teacher_share_{name}"] = float(mask.mean())
                row[f"m_label_acc_{name}"] = _rate(labels.cpu().numpy() == true_acts, mask)
                row[f"m_mode_acc_{name}"] = _rate(mode.cpu().numpy() == true_acts, mask)
            rows.append(row)
            return labels

        def _behavioural_cloning(self, labels: th.Tensor) -> dict[str, float]:
            out = super()._behavioural_cloning(labels)
            obs, _ = self._teacher
            with th.no_grad():
                pi = self.action_head.mode(self.policy.action_params(obs)).cpu().numpy()
            g = groups(obs.cpu().numpy(), true_acts)
            for name, mask in g.items():
                rows[-1][f"pi_acc_{name}"] = _rate(pi == true_acts, mask)
            return out

        def _select_transitions(self, trajectories: list[StudentTrajectory]) -> list[np.ndarray]:
            masks = super()._select_transitions(trajectories)
            probs_list = self._filter_probs
            if keep_top is not None and probs_list and self.filter_weighting == "hard":
                # the top keep_top fraction by D's teacher probability (ties: all of them)
                cut = np.quantile(np.concatenate(probs_list), 1.0 - keep_top)
                masks = [p >= cut for p in probs_list]
            row = rows[-1]
            row["timesteps"] = self.num_timesteps
            if not trajectories:
                return masks
            states = np.concatenate([t.obs[:-1] for t in trajectories])
            acts = np.concatenate([t.acts for t in trajectories])
            kept = np.concatenate(masks)  # without the filter: every transition
            probs = None if self._filter_probs is None else np.concatenate(self._filter_probs)
            if probs is not None and self.filter_weighting == "hard" and keep_top is None:
                assert (kept == (probs >= self.filter_threshold)).all()
            row["student_transitions"] = len(states)
            for name, mask in groups(states.reshape(len(states), -1), acts).items():
                row[f"student_share_{name}"] = float(mask.mean())
                if probs is not None:
                    row[f"teacher_prob_{name}"] = _rate(probs, mask)
                if probs is not None and self.filter_weighting == "soft":
                    # every transition is appended; what a hard cut would keep
                    row[f"kept_{name}"] = _rate(probs >= self.filter_threshold, mask)
                else:
                    row[f"kept_{name}"] = _rate(kept, mask)
            print(json.dumps(row), flush=True)
            return masks

    model = train_probed(
        Probed,
        env_id,
        prep["demos"],
        seed=seed,
        timesteps=timesteps,
        kwargs=kwargs,
        n_true=len(true_acts),
    )
    final = evaluate(model, env_id, n_episodes=episodes)
    return {
        "key": f"{env_id}|{variant}|{seed}",
        "env": env_id,
        "variant": variant,
        "seed": seed,
        "kwargs": dict(extra),
        "n_demos": n_demos,
        "keep_top": keep_top,
        "timesteps": timesteps,
        "eval_episodes": episodes,
        "final_p": performance(final.mean_return, prep["random"], prep["teacher"]),
        "rows": rows,
        "versions": versions(),
    }


#: The table's columns after variant and seed: (title, record-row prefix, groups).
COLUMNS = (
    ("teacher pairs contact / no-op", "teacher_share", ("contact", "noop")),
    ("M label acc. all / contact / free / no-op", "m_label_acc", GROUPS),
    ("pi acc. all / contact / free / no-op", "pi_acc", GROUPS),
    ("student contact / no-op", "student_share", ("contact", "noop")),
    ("D teacher prob. contact / free", "teacher_prob", ("contact", "free")),
    ("filter kept all / contact / free / no-op", "kept", GROUPS),
)


def _medians(record: dict[str, Any]) -> list[list[float | None]]:
    """Per column of :data:`COLUMNS`, the median of each group over the record's iterations
    from the 4th on (all of them in a shorter run)."""
    rows = record["rows"][3:] or record["rows"]
    out = []
    for _, prefix, names in COLUMNS:
        cells = []
        for name in names:
            values = [r[f"{prefix}_{name}"] for r in rows if r.get(f"{prefix}_{name}") is not None]
            cells.append(float(np.median(values)) if values else None)
        out.append(cells)
    return out


def _fmt(cells: list[float | None]) -> str:
    return " / ".join("-" if c is None else f"{c:.3f}" for c in cells)


def _table(records: list[dict[str, Any]]) -> list[str]:
    lines = [
        "Medians over a run's iterations from the 4th on (where M has seen some student data); "
        "contact = a leg on the ground in the state the transition starts from, free = none, "
        "no-op = the teacher's (teacher columns) or the student's (student columns) action 0. "
        "A variant's **mean** row averages its seeds' medians.",
        "",
        "| variant | seed | trajectories | final P | " + " | ".join(c[0] for c in COLUMNS) + " |",
        "|" + "---|" * (4 + len(COLUMNS)),
    ]
    for variant in sorted({r["variant"] for r in records}):
        runs = sorted((r for r in records if r["variant"] == variant), key=lambda r: r["seed"])
        medians = [_medians(r) for r in runs]
        for r, m in zip(runs, medians, strict=True):
            cols = " | ".join(_fmt(c) for c in m)
            n = r["n_demos"]
            lines.append(f"| {variant} | {r['seed']} | {n} | {r['final_p']:.3f} | {cols} |")
        if len(runs) > 1:
            means = []
            for j, (_, _, names) in enumerate(COLUMNS):
                cells: list[float | None] = []
                for k in range(len(names)):
                    values = [m[j][k] for m in medians if m[j][k] is not None]
                    cells.append(float(np.mean(values)) if values else None)
                means.append(_fmt(cells))
            p = np.mean([r["final_p"] for r in runs])
            n_demos = "/".join(sorted({str(r["n_demos"]) for r in runs}))
            lines.append(
                f"| **{variant}** | **mean** | {n_demos} | {p:.3f} | " + " | ".join(means) + " |"
            )
    return lines


#: The ablation's cells a probe variant's final P is compared with: label -> variant label.
ABLATION_BASELINES = {"full SAIL": "ablation-full", "loop only": "ablation-loop-only"}


def _against_ablation(records: list[dict[str, Any]], ablation: Path) -> list[str]:
    """Each probe variant's final P beside the ablation's full-SAIL and loop-only cells of the
    same trajectories and budget (rliable: mean ± std, IQM [95% CI], and the probability that
    the variant beats each)."""
    from benchmarks import stats

    if not ablation.exists():
        return [f"(No `{ablation.name}`: no comparison with the ablation's cells.)"]
    cells: dict[tuple[str, int, int], list[float]] = {}
    for r in load_records(ablation):
        if r.get("env") == "LunarLander" and r.get("variant") in ABLATION_BASELINES.values():
            cell = (r["variant"], r["n_demos"], r["timesteps"], r["eval_episodes"])
            cells.setdefault(cell, []).append(r["p"])
    lines = [
        "Final P beside the ablation's cells of the same trajectories and env steps "
        f"(`{ablation.name}`, runs not made by this probe):",
        "",
        "| run | trajectories | env steps | episodes | seeds | P mean ± std | IQM [95% CI] | "
        + " | ".join(f"P(run > {b})" for b in ABLATION_BASELINES)
        + " |",
        "|" + "---|" * (7 + len(ABLATION_BASELINES)),
    ]
    blank = " |" * len(ABLATION_BASELINES)
    for n, t, e in sorted({(r["n_demos"], r["timesteps"], r["eval_episodes"]) for r in records}):
        for label, variant in ABLATION_BASELINES.items():
            base = cells.get((variant, n, t, e))
            if base:
                cols = " | ".join(_summary_cells(base))
                lines.append(
                    f"| ablation: {label} | {n} | {t} | {e} | {len(base)} | {cols} |{blank}"
                )
        for variant in sorted({r["variant"] for r in records}):
            ps = [
                r["final_p"]
                for r in records
                if r["variant"] == variant
                and (r["n_demos"], r["timesteps"], r["eval_episodes"]) == (n, t, e)
            ]
            if not ps:
                continue
            cols = _summary_cells(ps)
            for base_variant in ABLATION_BASELINES.values():
                base = cells.get((base_variant, n, t, e))
                if base and len(ps) > 1:
                    imp = stats.improvement(ps, base)
                    cols.append(f"{imp.p:.2f} [{imp.ci[0]:.2f}, {imp.ci[1]:.2f}]")
                else:
                    cols.append("-")
            cols_text = " | ".join(cols)
            lines.append(f"| probe: {variant} | {n} | {t} | {e} | {len(ps)} | {cols_text} |")
    return lines


def _summary_cells(ps: list[float]) -> list[str]:
    from benchmarks import stats

    if len(ps) < 2:
        return [f"{ps[0]:.3f}", "-"]
    s = stats.summarize(ps)
    return [f"{s.mean:.3f} ± {s.std:.3f}", f"{s.iqm:.3f} [{s.iqm_ci[0]:.3f}, {s.iqm_ci[1]:.3f}]"]


def _plot(records: list[dict[str, Any]], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    panels = (
        ("kept", "filter: fraction of student transitions kept"),
        ("m_label_acc", "M's labels = teacher's action (teacher pairs)"),
        ("pi_acc", "pi's mode = teacher's action (teacher pairs)"),
    )
    variants = sorted({r["variant"] for r in records})
    fig, axes = plt.subplots(
        len(variants),
        len(panels),
        figsize=(4.2 * len(panels), 3.0 * len(variants) + 0.4),
        sharex=True,
        squeeze=False,
    )
    for row_axes, variant in zip(axes, variants, strict=True):
        runs = [r for r in records if r["variant"] == variant]
        for ax, (prefix, title) in zip(row_axes, panels, strict=True):
            for name in GROUPS:
                xs: dict[int, list[float]] = {}
                for r in runs:
                    for row in r["rows"]:
                        v = row.get(f"{prefix}_{name}")
                        if v is not None:
                            xs.setdefault(row["iteration"], []).append(v)
                if xs:
                    its = sorted(xs)
                    ax.plot(its, [np.mean(xs[i]) for i in its], label=name)
            ax.set_title(f"{variant} ({len(runs)} seeds): {title}", fontsize=8)
            ax.set_ylim(0, 1.02)
        row_axes[0].legend(fontsize=7)
    for ax in axes[-1]:
        ax.set_xlabel("iteration")
    fig.suptitle("SAIL on LunarLander, mean over seeds per variant", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv: list[str] | None = None) -> None:
    parser = probe_parser(__doc__, seeds="0,1", out=RESULTS_DIR / "filter_probe.jsonl")
    parser.set_defaults(env="LunarLander", variant="full", timesteps=60_000)
    parser.add_argument("--episodes", type=int, default=100, help="held-out final episodes")
    parser.add_argument("--demos", type=int, default=25, help="teacher trajectories")
    parser.add_argument(
        "--ablation",
        type=Path,
        default=RESULTS_DIR / "ablation.jsonl",
        help="the ablation's records the final P is compared with",
    )
    parser.add_argument(
        "--keep-top",
        type=float,
        default=None,
        help="Q in (0, 1]: line 12 keeps each iteration's Q most teacher-like fraction of the "
        "student's transitions by D's rank, not those over filter_threshold (an experiment)",
    )
    args = parser.parse_args(argv)
    run_seeds(
        args,
        probe,
        expect={
            "kwargs": json.loads(args.set),
            "n_demos": args.demos,
            "timesteps": args.timesteps,
            "eval_episodes": args.episodes,
            "keep_top": args.keep_top,
        },
        timesteps=args.timesteps,
        episodes=args.episodes,
        n_demos=args.demos,
        ref_episodes=args.ref_episodes,
        cache=args.cache,
        keep_top=args.keep_top,
    )
    records = load_records(args.out)
    png = args.out.with_suffix(".png")
    _plot(records, png)
    write_summary(
        args.out,
        [
            *_table(records),
            "",
            *_against_ablation(records, args.ablation),
            "",
            f"![Per iteration, mean over seeds]({png.name})",
        ],
        argv,
        "filter_probe",
        "SAIL with the ablation's full-SAIL arguments for LunarLander plus the variant's "
        "(`--set`; `--keep-top` where the record has `keep_top`), the trajectories, env steps "
        "and held-out evaluation episodes of the second table; the per-iteration rows are in "
        "the records, their means over seeds in `filter_probe.png`.",
    )


if __name__ == "__main__":
    main()
