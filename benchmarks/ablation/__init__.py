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

The package: :mod:`benchmarks.ablation.grid` (variants, profiles, cells, reuse of records, cost
estimate), :mod:`benchmarks.ablation.report` (statistics, plots, markdown) and
:mod:`benchmarks.ablation.cli` (the command line).
"""

from benchmarks.ablation.cli import build_parser, main
from benchmarks.ablation.grid import (
    DEFAULT_OUT,
    DIAG,
    ENV_GROUPS,
    PREFIX,
    PROFILES_ABLATION,
    REFERENCE,
    SECONDS_PER_STEP,
    TARGET_SEEDS,
    VARIANTS,
    VARIANTS_BY_NAME,
    AblationProfile,
    Variant,
    build_cells,
    cell_kwargs,
    dry_run,
    estimate,
    parse_envs,
    parse_label,
    parse_variants,
    record_label,
    wall_times,
)
from benchmarks.ablation.report import (
    Group,
    Row,
    analyse,
    diagnostics_series,
    group_rows,
    render_report,
)
from benchmarks.records import retire_stale, reusable, stale_path

__all__ = [
    "DEFAULT_OUT",
    "DIAG",
    "ENV_GROUPS",
    "PREFIX",
    "PROFILES_ABLATION",
    "REFERENCE",
    "SECONDS_PER_STEP",
    "TARGET_SEEDS",
    "VARIANTS",
    "VARIANTS_BY_NAME",
    "AblationProfile",
    "Group",
    "Row",
    "Variant",
    "analyse",
    "build_cells",
    "build_parser",
    "cell_kwargs",
    "diagnostics_series",
    "dry_run",
    "estimate",
    "group_rows",
    "main",
    "parse_envs",
    "parse_label",
    "parse_variants",
    "record_label",
    "render_report",
    "retire_stale",
    "reusable",
    "stale_path",
    "wall_times",
]
