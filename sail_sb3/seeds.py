"""Seed ranges: which seeds training uses and which are held out for evaluation.

Evaluation episodes are seeded from :data:`EVAL_SEED` upwards (episode ``i`` with
``EVAL_SEED + i``). Everything seeded for training (demonstration collection, random exploration,
rollouts) uses seeds below :data:`EVAL_SEED`, so evaluation always happens on seeds never seen in
training. The data side (:mod:`sail_sb3.demos`) and the scoring side
(:mod:`sail_sb3.evaluation`) both take the boundary from here.
"""

from __future__ import annotations

#: First seed of evaluation episodes. Every seed used for training is smaller.
EVAL_SEED = 1_000_000

#: First seed of the evaluation episodes that score hyper-parameter search trials
#: (``benchmarks/tune.py``): episode ``i`` of a trial's evaluation is seeded ``TUNE_SEED + i``.
#: Disjoint from the training seeds (``0 .. EVAL_SEED - 1``: demonstrations ``0 .. n - 1``,
#: model seeds ``0 .. K - 1``), from the held-out final evaluation episodes (``EVAL_SEED ..``)
#: and from the learning curves (``EVAL_SEED + 500_000 ..``, ``benchmarks.harness.CURVE_SEED``),
#: as long as each of those uses fewer than 500,000 episodes. A configuration is chosen on
#: these episodes and reported on the ``EVAL_SEED`` ones, which the search never sees.
TUNE_SEED = 2_000_000
