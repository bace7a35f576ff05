"""Memory benchmark (issue "Reliability"): a long SAIL run keeps its memory bounded.

SAIL on CartPole-v1 from 25 teacher trajectories for 1M env steps (default arguments: I^s
holds at most ``idm_buffer_size`` transitions, the replay buffer ``replay_buffer_size``); the
resident set size (RSS) of the process is sampled after every rollout.

    python -m benchmarks.memory [--timesteps 1000000] [--kwargs '{"idm_buffer_size": 100000}']

Writes ``benchmarks/results/memory-<variant>.json`` (the samples, versions, CPU model), a
Markdown summary (``.md``, shown in the docs) and a PNG of RSS against env steps, and prints
whether RSS levelled off: the growth over the second half of the run compared with the first
half and with the preallocated buffer bound.
"""

from __future__ import annotations

import argparse
import json
import resource
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback

from benchmarks.harness import RESULTS_DIR, prepare
from sail_sb3 import SAIL
from sail_sb3.common.compat import cpu_model, versions
from sail_sb3.demos import load_demonstrations
from sail_sb3.teachers import auto_teacher_kind


def rss_mib() -> float:
    """Current resident set size of this process in MiB (Linux ``/proc``)."""
    with open("/proc/self/statm") as f:
        pages = int(f.read().split()[1])
    return pages * resource.getpagesize() / 2**20


def peak_rss_mib() -> float:
    """Peak resident set size of this process so far, in MiB (``ru_maxrss`` is KiB on Linux)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


class RSSRecorder(BaseCallback):
    """Samples RSS after every rollout of the LfO loop."""

    def __init__(self) -> None:
        super().__init__()
        self.samples: list[dict[str, float]] = []
        self._start = time.perf_counter()

    def _on_step(self) -> bool:
        return True

    def _on_rollout_end(self) -> None:
        rss = rss_mib()
        # the kernel updates its high-water mark lazily: the peak is at least what we sampled
        peak = max([peak_rss_mib(), rss, *(s["peak_rss_mib"] for s in self.samples[-1:])])
        self.samples.append(
            {
                "timesteps": int(self.num_timesteps),
                "wall_s": round(time.perf_counter() - self._start, 2),
                "rss_mib": round(rss, 2),
                "peak_rss_mib": round(peak, 2),
                "idm_buffer": len(self.model.idm_buffer),  # type: ignore[attr-defined]
                "replay_buffer": self.model.replay_buffer.n_transitions,  # type: ignore[attr-defined]
            }
        )


def levelled_off(samples: list[dict[str, float]]) -> dict[str, float]:
    """RSS growth over the first and the second half of the run (after the first rollout)."""
    steps = np.array([s["timesteps"] for s in samples], dtype=float)
    rss = np.array([s["rss_mib"] for s in samples])
    half = steps[-1] / 2
    first = rss[steps <= half]
    second = rss[steps >= half]
    return {
        "rss_start_mib": float(rss[0]),
        "rss_half_mib": float(first[-1]),
        "rss_end_mib": float(rss[-1]),
        "growth_first_half_mib": float(first[-1] - rss[0]),
        "growth_second_half_mib": float(rss[-1] - second[0]),
        # the kernel's high-water mark is updated lazily: at least the largest sample
        "peak_rss_mib": float(max(max(s["peak_rss_mib"], s["rss_mib"]) for s in samples)),
    }


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--env", default="CartPole-v1")
    parser.add_argument("--timesteps", type=int, default=1_000_000)
    parser.add_argument("--demos", type=int, default=25)
    parser.add_argument("--policy", default="MlpPolicy", help="MlpPolicy, or CnnPolicy on frames")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--variant", default="default", help="name of the configuration")
    parser.add_argument("--kwargs", default="{}", help="JSON of SAIL constructor arguments")
    parser.add_argument("--out-dir", type=Path, default=RESULTS_DIR)
    parser.add_argument(
        "--cache", type=Path, default=RESULTS_DIR / "data", help="demonstrations cache"
    )
    parser.add_argument(
        "--render", type=Path, default=None, help="only re-render the .md and .png of a JSON record"
    )
    args = parser.parse_args(argv)
    if args.render is not None:
        record = json.loads(args.render.read_text())
        _write_outputs(record, args.render.with_suffix(""))
        return
    kwargs: dict[str, Any] = json.loads(args.kwargs)

    prepared = prepare(args.env, args.demos, auto_teacher_kind(args.env), 10, args.cache)
    demos = load_demonstrations(prepared["demos"])
    model = SAIL(args.policy, args.env, demonstrations=demos, seed=args.seed, **kwargs)
    # the buffers' preallocated arrays (touched lazily, so RSS grows while they fill)
    bound = (model.idm_buffer.obs.nbytes * 2 + model.idm_buffer.acts.nbytes) / 2**20
    recorder = RSSRecorder()
    start = time.perf_counter()
    model.learn(args.timesteps, callback=recorder)
    wall = time.perf_counter() - start

    summary = levelled_off(recorder.samples)
    record = {
        "env": args.env,
        "timesteps": args.timesteps,
        "demos": args.demos,
        "seed": args.seed,
        "variant": args.variant,
        "kwargs": kwargs,
        "policy": args.policy,
        "obs_dtype": str(model.idm_buffer.obs.dtype),
        "idm_buffer_size": model.idm_buffer.capacity,
        "replay_buffer_size": model.replay_buffer.capacity,
        "idm_buffer_bound_mib": round(bound, 2),
        "train_wall_s": round(wall, 1),
        **{k: round(v, 2) for k, v in summary.items()},
        "command": "python -m benchmarks.memory "
        + " ".join(sys.argv[1:] if argv is None else argv),
        "versions": versions(),
        "cpu": cpu_model(),
        "samples": recorder.samples,
    }
    args.out_dir.mkdir(parents=True, exist_ok=True)
    out = args.out_dir / f"memory-{args.variant}.json"
    out.write_text(json.dumps(record, indent=1) + "\n")
    _write_outputs(record, out.with_suffix(""))
    print(
        f"{args.timesteps} steps in {wall:.0f} s; RSS {summary['rss_start_mib']:.0f} -> "
        f"{summary['rss_half_mib']:.0f} (half) -> {summary['rss_end_mib']:.0f} MiB (end), peak "
        f"{summary['peak_rss_mib']:.0f} MiB; growth first half "
        f"{summary['growth_first_half_mib']:+.1f} MiB, second half "
        f"{summary['growth_second_half_mib']:+.1f} MiB (I^s preallocates {bound:.0f} MiB) -> {out}"
    )


def _write_outputs(record: dict[str, Any], stem: Path) -> None:
    """``<stem>.md`` (the summary table the docs include) and ``<stem>.png``."""
    stem.with_suffix(".md").write_text(render_markdown(record))
    _plot(record, stem.with_suffix(".png"))


def render_markdown(record: dict[str, Any]) -> str:
    """Summary and RSS every tenth of the run, as Markdown."""
    samples = record["samples"]
    summary = levelled_off(samples)
    rows = []
    total = samples[-1]["timesteps"]
    marks = [total * k / 10 for k in range(1, 11)]
    picked = {next(i for i, x in enumerate(samples) if x["timesteps"] >= m) for m in marks}
    for s in (samples[i] for i in sorted(picked)):
        rows.append(
            f"| {s['timesteps']:,} | {s['wall_s']:.0f} | {s['rss_mib']:.1f} | "
            f"{s['idm_buffer']:,} | {s['replay_buffer']:,} |"
        )
    v = record["versions"]
    stack = ", ".join(
        f"{k} {v[k]}" for k in ("gymnasium", "stable-baselines3", "torch", "numpy") if k in v
    )
    return "\n".join(
        [
            f"SAIL on {record['env']}, {record['demos']} teacher trajectories, seed "
            f"{record['seed']}, {record['timesteps']:,} env steps, variant `{record['variant']}` "
            f"(`{record['command']}`; {stack}; {record['cpu']}). I^s capacity "
            f"{record['idm_buffer_size']:,} transitions ({record['idm_buffer_bound_mib']:.0f} MiB "
            f"preallocated, touched as it fills), replay buffer {record['replay_buffer_size']:,}.",
            "",
            "| env steps | wall s | RSS MiB | I^s transitions | RB transitions |",
            "|---|---|---|---|---|",
            *rows,
            "",
            f"RSS after the first rollout {summary['rss_start_mib']:.1f} MiB, at half-time "
            f"{summary['rss_half_mib']:.1f} MiB, at the end {summary['rss_end_mib']:.1f} MiB; "
            f"peak {summary['peak_rss_mib']:.1f} MiB. Growth over the first half "
            f"{summary['growth_first_half_mib']:+.1f} MiB, over the second half "
            f"{summary['growth_second_half_mib']:+.1f} MiB.",
            "",
            f"![RSS over the run](memory-{record['variant']}.png)",
            "",
        ]
    )


def _plot(record: dict[str, Any], path: Path) -> None:
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:  # the plot is optional; the JSON holds the data
        return
    steps = [s["timesteps"] for s in record["samples"]]
    fig, ax = plt.subplots(figsize=(6, 3.5))
    ax.plot(steps, [s["rss_mib"] for s in record["samples"]], label="RSS")
    ax.plot(steps, [s["peak_rss_mib"] for s in record["samples"]], "--", label="peak RSS")
    ax.set_xlabel("env steps")
    ax.set_ylabel("MiB")
    ax.set_title(f"SAIL {record['env']} ({record['variant']}): memory over a long run")
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


if __name__ == "__main__":
    main()
