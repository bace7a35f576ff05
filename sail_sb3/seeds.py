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
