"""Diagnostics of SAIL's parts (``SAIL(diagnostics=True)``): where does each part fail?

Everything here only *reads* the models. It draws its random numbers from the model's own
diagnostic generators (``_diag_rng`` for numpy, ``_diag_th_gen`` for torch), never from the
training streams (``_np_rng``, ``_th_gen``, torch's global RNG), changes no module's mode for
longer than it reads, and takes gradients with :func:`torch.autograd.grad` (which leaves every
``.grad`` untouched): a run with diagnostics trains exactly as one without, apart from the
teacher trajectories held out of D's training (:func:`split_teacher`).

The statistics (keys of ``last_train_stats``, ``train_history`` and SB3's ``train/`` logs):

* ``grad_norm_bc``, ``grad_norm_generator``, ``grad_norm_adversarial``: L2 norms, over pi's
  parameters, of the gradient of each weighted term of pi's update: the BC loss (Algorithm 1
  line 9), ``generator_coef`` x Eq. 2 (line 9) and ``adversarial_coef`` x Eq. 1 (after line
  11); a term switched off (``generator_loss=False`` / ``adversarial_loss=False``) has norm 0.
* ``grad_cos_generator_bc``, ``grad_cos_adversarial_bc``: cosine between that term's gradient
  and the BC gradient on the same parameters (0 where either gradient is 0). The generator
  cosine uses the update's own teacher minibatch; the adversarial one a teacher minibatch
  drawn for the purpose, at the parameters of that adversarial step.
* ``disc_heldout_teacher_acc``: D's (eval mode) accuracy on windows of the teacher
  trajectories held out of its training; ``disc_heldout_student_acc``: on windows of the
  student episodes of this iteration, which D has not trained on yet (both measured before
  this iteration's D updates); ``disc_train_teacher_acc``: the same D on windows of the
  teacher trajectories it trains on (the gap to the held-out value is D's overfitting).
* ``g_error_teacher``: G's one-step error (its loss: MSE in its standardised space) on teacher
  pairs with pi's action as input (Eq. 2's loss); ``g_error_student``: on the student pairs of
  this iteration with pi's action (the reconstructions D judges), ``g_error_student_taken``:
  with the actions the student actually took (G's dynamics error alone). The student pairs are
  not yet in I^s, so G has not fitted them.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np
import torch as th

from sail_sb3.common.buffers import StudentTrajectory

if TYPE_CHECKING:
    from sail_sb3.sail.sail import SAIL

#: Fraction of the teacher trajectories held out of D's training (at least 1, when there are
#: 2 or more; none with a single trajectory).
DISC_HOLDOUT_FRACTION = 0.2

#: Gradient statistics of pi's BC update are taken every this many policy gradient steps
#: (the first step of each iteration included): three backward passes instead of one on those.
GRAD_EVERY = 10

#: At most this many windows per set (held-out teacher, training teacher, student) and this
#: many pairs per set for G's errors are evaluated per iteration (a random subset beyond).
MAX_WINDOWS = 256
MAX_PAIRS = 2048


def split_teacher(n_trajectories: int, rng: np.random.Generator) -> tuple[list[int], list[int]]:
    """Indices of the teacher trajectories D trains on, and of those held out of its training.

    Args:
        n_trajectories: number of teacher trajectories.
        rng: the generator that picks the held-out ones.

    Returns:
        ``(train, heldout)``, each sorted; ``heldout`` is empty for fewer than 2 trajectories.
    """
    if n_trajectories < 2:
        return list(range(n_trajectories)), []
    n_hold = max(1, int(round(DISC_HOLDOUT_FRACTION * n_trajectories)))
    perm = rng.permutation(n_trajectories)
    return sorted(int(i) for i in perm[n_hold:]), sorted(int(i) for i in perm[:n_hold])


def flat_grad(loss: th.Tensor, params: Sequence[th.Tensor]) -> th.Tensor:
    """Gradient of ``loss`` w.r.t. ``params`` as one flat vector (zeros where it does not
    reach), the graph kept for the update's own backward pass."""
    if not loss.requires_grad:
        return th.zeros(sum(p.numel() for p in params), device=params[0].device)
    grads = th.autograd.grad(loss, list(params), retain_graph=True, allow_unused=True)
    return th.cat(
        [
            (th.zeros_like(p) if g is None else g).reshape(-1)
            for g, p in zip(grads, params, strict=True)
        ]
    )


def cosine(a: th.Tensor, b: th.Tensor) -> float:
    """Cosine between two flat vectors; 0 where either is 0."""
    na, nb = float(a.norm()), float(b.norm())
    if na == 0.0 or nb == 0.0:
        return 0.0
    return float(th.dot(a, b)) / (na * nb)


def _policy_params(model: SAIL) -> list[th.Tensor]:
    return [p for p in model.policy.parameters() if p.requires_grad]


def bc_gradient_stats(
    model: SAIL, bc_loss: th.Tensor, generator_term: th.Tensor
) -> dict[str, float]:
    """``grad_norm_bc``, ``grad_norm_generator``, ``grad_cos_generator_bc`` of one policy
    update (Algorithm 1 line 9): ``bc_loss`` is pi's BC loss on the update's minibatch,
    ``generator_term`` the weighted Eq. 2 term added to it."""
    params = _policy_params(model)
    g_bc = flat_grad(bc_loss, params)
    g_gen = flat_grad(generator_term, params)
    return {
        "grad_norm_bc": float(g_bc.norm()),
        "grad_norm_generator": float(g_gen.norm()),
        "grad_cos_generator_bc": cosine(g_gen, g_bc),
    }


def adversarial_gradient_stats(model: SAIL, adversarial_term: th.Tensor | None) -> dict[str, float]:
    """``grad_norm_adversarial`` and ``grad_cos_adversarial_bc`` of one adversarial update
    (``adversarial_term``: ``adversarial_coef`` x Eq. 1; ``None`` when the loss is off). The
    BC gradient is taken on a teacher minibatch drawn with the diagnostic generator, with the
    labels of this iteration's line 8."""
    if adversarial_term is None:
        return {"grad_norm_adversarial": 0.0, "grad_cos_adversarial_bc": 0.0}
    params = _policy_params(model)
    g_adv = flat_grad(adversarial_term, params)
    labels = model._diag_labels
    stats = {"grad_norm_adversarial": float(g_adv.norm()), "grad_cos_adversarial_bc": 0.0}
    if labels is not None:
        obs = model._teacher[0]
        idx = th.as_tensor(
            model._diag_rng.integers(len(obs), size=model.batch_size), device=model.device
        )
        bc = model._bc_loss(model.policy.action_params(obs[idx]), labels[idx])
        stats["grad_cos_adversarial_bc"] = cosine(g_adv, flat_grad(bc, params))
    return stats


def consecutive_windows(states: np.ndarray, seq_len: int) -> list[np.ndarray]:
    """A trajectory's states cut into consecutive windows of ``seq_len`` transitions (the
    cut the D filter of line 12 uses)."""
    return [states[k : k + seq_len + 1] for k in range(0, len(states) - 1, seq_len)]


def _subset(items: list, limit: int, rng: np.random.Generator) -> list:
    if len(items) <= limit:
        return items
    return [items[i] for i in np.sort(rng.choice(len(items), size=limit, replace=False))]


@th.no_grad()
def _teacher_accuracy(model: SAIL, trajectories: Sequence[np.ndarray]) -> float:
    windows = [w for t in trajectories for w in consecutive_windows(t, model.disc_seq_len)]
    seqs, lengths = model._window_features(_subset(windows, MAX_WINDOWS, model._diag_rng))
    return float((model.discriminator(seqs, lengths) > 0).float().mean())


@th.no_grad()
def _student_accuracy(model: SAIL, trajectories: Sequence[StudentTrajectory]) -> float:
    states = [model._window_states(t.obs) for t in trajectories]
    windows = [w for s in states for w in consecutive_windows(s, model.disc_seq_len)]
    windows = _subset(windows, MAX_WINDOWS, model._diag_rng)
    seqs, lengths = model._student_sequences(windows, generator=model._diag_th_gen)
    return float((model.discriminator(seqs, lengths) <= 0).float().mean())


@th.no_grad()
def _generator_error(
    model: SAIL, obs: th.Tensor, next_obs: th.Tensor, actions: th.Tensor | None = None
) -> float:
    """G's loss on pairs (``obs``, ``next_obs``: model inputs, see ``LfOAlgorithm._states``),
    fed ``actions`` (encoded) or pi's action."""
    if actions is None:
        actions = model.action_input(model.policy.action_params(obs), model._diag_th_gen)
    f_obs, f_next = model._features(obs), model._features(next_obs)
    return float(model.generator.loss(f_obs, actions, f_next))


def iteration_stats(model: SAIL, trajectories: Sequence[StudentTrajectory]) -> dict[str, float]:
    """D's held-out accuracies and G's one-step errors, measured after line 9 and before this
    iteration's D updates (the student episodes of ``trajectories`` are unseen by D and G).

    Keys of student statistics are absent when no episode completed in this rollout phase;
    ``disc_heldout_teacher_acc`` when no teacher trajectory is held out.
    """
    stats: dict[str, float] = {}
    was_training = model.discriminator.training
    model.discriminator.eval()
    try:
        if model._disc_heldout_trajs:
            stats["disc_heldout_teacher_acc"] = _teacher_accuracy(model, model._disc_heldout_trajs)
        stats["disc_train_teacher_acc"] = _teacher_accuracy(model, model._disc_train_trajs)
        if trajectories:
            stats["disc_heldout_student_acc"] = _student_accuracy(model, trajectories)
    finally:
        model.discriminator.train(was_training)
    obs, next_obs = model._teacher
    rows = th.as_tensor(
        np.sort(model._diag_rng.choice(len(obs), size=min(len(obs), MAX_PAIRS), replace=False)),
        device=model.device,
    )
    stats["g_error_teacher"] = _generator_error(model, obs[rows], next_obs[rows])
    if trajectories:
        s_obs = np.concatenate([t.obs[:-1] for t in trajectories])
        s_next = np.concatenate([t.obs[1:] for t in trajectories])
        s_acts = np.concatenate([t.acts for t in trajectories])
        keep = np.sort(
            model._diag_rng.choice(len(s_obs), size=min(len(s_obs), MAX_PAIRS), replace=False)
        )
        head = model.action_head
        st_obs, st_next = model._states(s_obs[keep]), model._states(s_next[keep])
        stats["g_error_student"] = _generator_error(model, st_obs, st_next)
        taken = head.encode(head.to_internal(s_acts[keep], model.device))
        stats["g_error_student_taken"] = _generator_error(model, st_obs, st_next, taken)
    return stats
