"""LfO baseline suite: any grid of algorithm x env x seed x number of teacher trajectories.

    python -m benchmarks.run --profile smoke
    python -m benchmarks.run --profile paper --workers 2
    python -m benchmarks.run --algos sail,iupe,bco,gaifo,bc,gail \\
        --envs CartPole-v1,MountainCar-v0,Acrobot-v1,LunarLander --seeds 5 \\
        --demos 1,25,50,75,100 [--teacher auto|trained|scripted] [--profile smoke|paper] \\
        [--workers N] [--out benchmarks/results/grid.jsonl]

Algorithms: ``sail``, ``iupe``, ``bco`` (this package, observations only), ``gaifo``
(imitation's GAIL with a state-only discriminator, observations only), ``bc`` and ``gail``
(imitation, trained with the teacher's *actions*). ``gaifo``, ``bc`` and ``gail`` need
``imitation`` (compat stack); on a stack without it they are skipped with a message.

Budgets: ``gaifo`` and ``gail`` run twice, variant ``equal-budget`` (the env steps SAIL gets on
that env, rounded up to whole rollouts) and ``own-budget`` (their own, larger default; in the
paper profile 80k / 120k, short of where their curves flatten), and with ``--budget
long-budget`` or ``all`` also ``long-budget`` (the paper profile: 500k env steps, 1M on
LunarLander; the report's "end of curve" column says whether a curve flattened). ``bco`` uses
only its random phase (``|A| x 5000`` steps), ``bc`` no env steps.

Every cell is one JSONL record (see ``benchmarks.harness.run_cell``) naming the commit of the
code that made it; finished cells are skipped on re-run, so an interrupted grid resumes.
Records without a commit (made before records carried one) do not reproduce on current code:
they are moved to ``<out>.stale.jsonl`` and their cells run again (``--keep-stale`` keeps
them). A record whose settings (constructor arguments, evaluation episodes, curve) are not
those of this grid's cell of the same key, because a profile changed since it was made, is
moved there too and its cell runs again (:func:`retire_superseded`); the report marks such
records † until then. So a profile's change re-runs only the cells it changes. Render the
tables and plots with ``python -m benchmarks.report``.

Profiles:

* ``smoke``: tiny budgets, 1 seed, CartPole + Acrobot, 5 trajectories, 10 evaluation
  episodes; end to end in about a minute on one core (checks the plumbing, not quality).
* ``paper``: the paper's protocol: 4 envs, 5 seeds as the paper's, 100 held-out evaluation
  episodes (240 cells; about 165 min with ``--workers 2``, see ``PAPER_ESTIMATE``); Table I at
  25 trajectories for every algorithm, Table II for SAIL at 1, 25, 50, 75, 100; SAIL/IUPE get
  30k env steps (60k on LunarLander), GAIL/GAIfO the same (equal-budget) and 80k (120k)
  (own-budget). ``--seeds 3`` is the profile at 60 % of the cost.
* ``images``: image observations (issue "Learning from video"): MovingDot-v0,
  PixelMiniGrid-Empty-6x6-v0, PixelMiniGrid-DoorKey-5x5-v0 and PixelCartPole-v1, 25 teacher
  trajectories (recorded frames), 5 seeds, 100 held-out episodes; SAIL/IUPE/BCO with
  ``CnnPolicy``, imitation's BC with SB3's ``ActorCriticCnnPolicy`` (with actions) and GAIfO
  with a CNN discriminator; each record carries its wall time and peak memory.
* ``continuous``: Box actions (issue "Continuous actions"): Pendulum-v1,
  MountainCarContinuous-v0, LunarLanderContinuous and InvertedPendulum (``mujoco`` extra),
  5 seeds, 100 held-out episodes; 4 teacher
  trajectories for every algorithm and 25 more for SAIL and BC; SAIL/IUPE 100k env steps,
  GAIL/GAIfO the same (equal-budget) and 5x that (``5x-budget``: still far below imitation's
  own 1-10 M steps, so never called their own), with rl-zoo3's Pendulum PPO settings as their
  generator. About 9 hours on 2 workers (``CONTINUOUS_ESTIMATE``): run subsets with
  ``--algos``/``--seeds``; the file resumes.
* ``mujoco``: Hopper and HalfCheetah (``mujoco`` extra) with PPO teachers trained here (on
  normalised observations; Hopper's below its band); SAIL at 4 and 25 trajectories, 1M env
  steps; BCO; BC with actions; 3 seeds, 100 held-out episodes (``MUJOCO_ESTIMATE``: about 7.5
  hours on 2 workers). GAIL/GAIfO are not in it yet (their PPO generator has no ``VecNormalize``).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from benchmarks.executors import add_executor_args, executor_from_args
from benchmarks.harness import RESULTS_DIR, Cell, load_records, run_cells
from benchmarks.records import retire, retire_stale, reusable, stale_path
from sail_sb3.common.compat import canonical_env_name, imitation_available
from sail_sb3.teachers import auto_teacher_kind

ALGOS = ("sail", "iupe", "bco", "gaifo", "bc", "gail")
NEEDS_IMITATION = ("gaifo", "bc", "gail")
ENVS = ("CartPole-v1", "MountainCar-v0", "Acrobot-v1", "LunarLander")
#: Continuous-control environments of the ``continuous`` profile: classic control, Box2D and
#: MuJoCo's InvertedPendulum (the ``mujoco`` extra; Hopper and HalfCheetah: ``mujoco`` profile).
CONTINUOUS_ENVS = (
    "Pendulum-v1",
    "MountainCarContinuous-v0",
    "LunarLanderContinuous",
    "InvertedPendulum",
)
#: ``|A|`` of BCO's random phase ``|A| x bco_random_per_action``: the number of actions of a
#: Discrete space, the number of dimensions of a Box (as ``LfOAlgorithm``'s default).
N_ACTIONS = {
    "CartPole-v1": 2,
    "MountainCar-v0": 3,
    "Acrobot-v1": 3,
    "LunarLander": 4,
    "Pendulum-v1": 1,
    "MountainCarContinuous-v0": 1,
    "LunarLanderContinuous": 2,
    "InvertedPendulum": 1,
    "Hopper": 3,
    "HalfCheetah": 6,
    "MovingDot-v0": 5,
    "PixelCartPole-v1": 2,
    "PixelMiniGrid-Empty-6x6-v0": 3,
    "PixelMiniGrid-DoorKey-5x5-v0": 5,
}
#: Image-observation environments of the ``images`` profile (:mod:`sail_sb3.envs`).
IMAGE_ENVS = (
    "MovingDot-v0",
    "PixelMiniGrid-Empty-6x6-v0",
    "PixelMiniGrid-DoorKey-5x5-v0",
    "PixelCartPole-v1",
)


@dataclasses.dataclass(frozen=True)
class Profile:
    """Defaults of a grid; command-line options override them.

    Attributes:
        envs, algos, seeds: the grid.
        demos: trajectory counts of SAIL (Table II).
        baseline_demos: trajectory counts of the other algorithms (Table I).
        lfo_budget: env steps of SAIL and IUPE per env (also GAIL/GAIfO's equal budget).
        adversarial_budget: GAIL/GAIfO's own budget per env.
        long_budget: GAIL/GAIfO's long budget per env (variant ``long-budget``, run with
            ``--budget long-budget`` or ``all``): where their learning curves should have
            flattened; the report's "end of curve" column says whether they did.
        bco_random_per_action: BCO's random phase, ``|A| x`` this many steps.
        kwargs: constructor arguments per algorithm.
        env_kwargs: constructor arguments per algorithm and env (canonical name), on top of
            ``kwargs`` (rl-zoo3's per-env hyper-parameters; a key replaces ``kwargs``' value
            whole, e.g. all of ``policy_kwargs``).
        eval_episodes: held-out evaluation episodes per record (and for the references).
        curve_freq, curve_episodes: learning-curve evaluation every this many env steps.
        demos_by_algo: trajectory counts of algorithms that use neither ``demos`` nor
            ``baseline_demos``.
    """

    envs: tuple[str, ...]
    algos: tuple[str, ...]
    seeds: int
    demos: tuple[int, ...]
    baseline_demos: tuple[int, ...]
    lfo_budget: dict[str, int]
    adversarial_budget: dict[str, int]
    bco_random_per_action: int
    kwargs: dict[str, dict[str, Any]]
    eval_episodes: int
    curve_freq: int
    curve_episodes: int
    demos_by_algo: dict[str, tuple[int, ...]] = dataclasses.field(default_factory=dict)
    adversarial_label: str = "own-budget"
    long_budget: dict[str, int] = dataclasses.field(default_factory=dict)
    env_kwargs: dict[str, dict[str, dict[str, Any]]] = dataclasses.field(default_factory=dict)

    def kwargs_for(self, algo: str, env: str) -> dict[str, Any]:
        """Constructor arguments of ``algo`` on ``env``: ``kwargs``, then ``env_kwargs``."""
        per_env = self.env_kwargs.get(algo, {}).get(canonical_env_name(env), {})
        return {**self.kwargs.get(algo, {}), **per_env}

    def demo_counts(self, algo: str) -> tuple[int, ...]:
        """Teacher-trajectory counts of ``algo`` in this profile."""
        if algo in self.demos_by_algo:
            return self.demos_by_algo[algo]
        return self.demos if algo == "sail" else self.baseline_demos


#: rl-zoo3's PPO settings for Pendulum-v1 (hyperparams/ppo.yml), the continuous profile's
#: GAIL/GAIfO generator: the CartPole settings that GAIfO defaults to do not suit torque control.
ZOO_PPO_PENDULUM: dict[str, Any] = {
    "n_envs": 4,
    "gen_kwargs": {
        "n_steps": 1024,
        "gae_lambda": 0.95,
        "gamma": 0.9,
        "n_epochs": 10,
        "ent_coef": 0.0,
        "learning_rate": 1e-3,
        "clip_range": 0.2,
        "use_sde": True,
        "sde_sample_freq": 4,
    },
}

#: GAIfO on a task whose episodes end at a goal (Acrobot, MovingDot, MiniGrid-Empty): the
#: generator's reward ``log D`` (a step cost) instead of imitation's ``-log(1 - D)``, which is
#: positive at every step and so pays the generator for never reaching the goal (GAIfO then
#: holds out to the time limit). Measured at the equal budget
#: (benchmarks/results/gaifo_reward_probe.md): Acrobot P 0.98 on 5 of 5 seeds against
#: 0.00-0.75, MovingDot 1.00 against -0.98 (3 seeds), MiniGrid-Empty 0.67 against -0.86. Not on
#: MountainCar (no difference: neither reaches the flag) nor on LunarLander (worse: -0.65).
GAIFO_GOAL: dict[str, Any] = {"reward": "log-d"}

_SMOKE_LFO = dict(n_random_steps=1000, n_steps=500, policy_gradient_steps=20, idm_gradient_steps=20)

PROFILES: dict[str, Profile] = {
    "smoke": Profile(
        envs=("CartPole-v1", "Acrobot-v1"),
        algos=ALGOS,
        seeds=1,
        demos=(5,),
        baseline_demos=(5,),
        lfo_budget={env: 2000 for env in ENVS},
        adversarial_budget={env: 4096 for env in ENVS},
        bco_random_per_action=500,
        kwargs={
            "sail": {**_SMOKE_LFO, "disc_gradient_steps": 2},
            "iupe": dict(_SMOKE_LFO),
            "bco": {"policy_gradient_steps": 20, "idm_gradient_steps": 20},
            "gaifo": {"demo_batch_size": 256, "n_disc_updates_per_round": 2},
            "gail": {"demo_batch_size": 256, "n_disc_updates_per_round": 2},
            "bc": {"n_batches": 100},
        },
        eval_episodes=10,
        curve_freq=1000,
        curve_episodes=3,
    ),
    "paper": Profile(
        envs=ENVS,
        algos=ALGOS,
        seeds=5,
        demos=(1, 25, 50, 75, 100),
        baseline_demos=(25,),
        lfo_budget={
            "CartPole-v1": 30_000,
            "MountainCar-v0": 30_000,
            "Acrobot-v1": 30_000,
            "LunarLander": 60_000,
        },
        adversarial_budget={
            "CartPole-v1": 80_000,
            "MountainCar-v0": 80_000,
            "Acrobot-v1": 80_000,
            "LunarLander": 120_000,
        },
        bco_random_per_action=5000,
        kwargs={"bc": {"n_batches": 3000}},
        env_kwargs={"gaifo": {"Acrobot-v1": GAIFO_GOAL}},
        eval_episodes=100,
        curve_freq=10_000,
        curve_episodes=10,
        # the 80k / 120k "own" budgets are short of where GAIL/GAIfO plateau (GAIL reached
        # P 1.00 on CartPole only after ~210k steps when measured here; GAIfO and GAIL were
        # still rising on Acrobot and LunarLander at the end of them, report.md's "end of
        # curve"): 500k on classic control, 1M on LunarLander (imitation's own configs use
        # ~1M+). About 45,000 core-seconds at 5 seeds (measured on one core: 600-760 s per
        # 500k cell, 2,270-2,600 s per 1M LunarLander cell).
        long_budget={
            "CartPole-v1": 500_000,
            "MountainCar-v0": 500_000,
            "Acrobot-v1": 500_000,
            "LunarLander": 1_000_000,
        },
    ),
}

#: How long the paper profile takes, and how that was estimated. Measured on this project's
#: 2-core "Intel(R) Xeon(R) Processor" machine while another benchmark used one core (so
#: probably pessimistic), training wall per cell: SAIL CartPole 30k steps 35 s, SAIL
#: LunarLander 60k 116 s, IUPE CartPole 30k 32 s, GAIfO CartPole 20k 28 s (1.4 ms/step), smoke
#: cells of BC/BCO under 1 s (paper: 3000 BC batches, |A| x 5000 BCO steps: ~10 s); a
#: 100-episode evaluation of a CartPole policy at P = 1 takes ~10 s. Extrapolated linearly in
#: env steps, plus ~13 s of evaluation per classic-control cell and ~30 s per LunarLander cell:
#: SAIL 60 cells ~4500 s, IUPE 12 cells ~900 s, BCO + BC 24 cells ~360 s, GAIfO and GAIL 48
#: cells ~2550 s each; about 10,900 core-seconds, 5,450 s on 2 workers, plus ~6 min of
#: demonstration collection and reference evaluation in the main process: about 95 minutes.
#: Measured: the 144 cells' summed wall time was 11,904 s (about 99 minutes on 2 workers, run
#: while other jobs shared the cores), see benchmarks/README.md.
#: At 5 seeds (the profile's default since) 240 cells: 5/3 of that.
PAPER_ESTIMATE = "240 cells, about 165 minutes with --workers 2"

#: pi for continuous control, chosen during this profile's first runs (and not separated from
#: seed noise): 2 x 64 after one SAIL Pendulum run with the paper's 2 x 32 reached P 0.80
#: (benchmarks/results/grid-continuous-net32.jsonl; cloning the SAC teacher's true actions
#: reaches 0.98 with 2 x 32 and 0.97 with 2 x 64, `python -m benchmarks.bc_loss --teacher
#: trained`); pi's standardisation on the teacher's and the random phase's states because
#: InvertedPendulum's LQR teacher keeps every state within ~0.004 of upright (it helps little:
#: cloning the true actions P 0.03 -> 0.10, SAIL 0.00 -> 0.07, see benchmarks/README.md).
CONTINUOUS_LFO: dict[str, Any] = {
    "policy_kwargs": {"net_arch": [64, 64]},
    "policy_obs_norm": "teacher+random",
}

#: SAIL on InvertedPendulum, whose LQR teacher pushes with forces of ~1e-3 of the action range
#: (below M's own spread): labels are M's mean (a draw from M's Gaussian is mostly its noise:
#: `python -m benchmarks.idm_labels`), the loop alone (G's loss, the adversarial loss and D's
#: filter off: with them SAIL ends at P 0.00), pi standardised on the teacher's states and
#: initialised as SB3 does. P 1.00 on 6 of 10 seeds (0.26-0.66 on the others; mean 0.77) where
#: the profile's settings got 0.07 (benchmarks/results/grid-continuous-ip.jsonl). Chosen from the
#: labels' measurement and one seed, confirmed on the others; not tuned. Since commit 1a60e53
#: also policy_selection="energy" (the iterate whose rollouts are nearest the teacher's
#: states): 1.00 on 8 of 10 seeds, mean 0.91 (variant ``ortho-mode-loop-select``; mean
#: difference +0.14 [-0.01, +0.32] over the same seeds). Since then "energy_time" (the same
#: on (state, time step)), which picked iterates at least as good on every seed of the same 10
#: runs (``python -m benchmarks.selection_probe``, benchmarks/results/selection_probe.md).
CONTINUOUS_SAIL_INVERTED_PENDULUM: dict[str, Any] = {
    "policy_kwargs": {"net_arch": [64, 64], "ortho_init": True},
    "policy_obs_norm": "teacher",
    "sample_labels": False,
    "generator_loss": False,
    "adversarial_loss": False,
    "discriminator_filter": False,
    "policy_selection": "energy_time",
}

#: SAIL on Pendulum: pi standardised on the teacher's states alone and the iterate whose
#: rollouts are nearest the teacher's (state, time step) pairs (``policy_selection``): P 0.952
#: ± 0.017 over 10 seeds at 4 trajectories, where the common settings got 0.757 over 5
#: (variant ``obs-teacher-select-time``, benchmarks/results/grid-continuous-pendulum.jsonl and
#: continuous_pendulum_selection_comparison.md; the profile's since the batched change).
CONTINUOUS_SAIL_PENDULUM: dict[str, Any] = {
    **CONTINUOUS_LFO,
    "policy_obs_norm": "teacher",
    "policy_selection": "energy_time",
}

PROFILES["continuous"] = Profile(
    envs=CONTINUOUS_ENVS,
    algos=ALGOS,
    seeds=5,
    demos=(4, 25),
    baseline_demos=(4,),
    demos_by_algo={"bc": (4, 25)},
    lfo_budget={env: 100_000 for env in CONTINUOUS_ENVS},
    # 5x SAIL's budget; still short of imitation's own 1-10 M steps: labelled "5x-budget",
    # never "own budget".
    adversarial_budget={env: 500_000 for env in CONTINUOUS_ENVS},
    adversarial_label="5x-budget",
    bco_random_per_action=5000,
    kwargs={
        "sail": dict(CONTINUOUS_LFO),
        "iupe": dict(CONTINUOUS_LFO),
        "bco": dict(CONTINUOUS_LFO),
        # the same width as pi's; 20,000 batches, not the paper profile's 3,000, where BC
        # had not converged at 25 trajectories (P 0.03-0.16 on InvertedPendulum and Pendulum
        # against 0.99-1.00: benchmarks/results/continuous_bc_budget_comparison.md)
        "bc": {"n_batches": 20_000, "net_arch": [64, 64]},
        "gaifo": ZOO_PPO_PENDULUM,
        "gail": ZOO_PPO_PENDULUM,
    },
    env_kwargs={
        "sail": {
            "Pendulum-v1": CONTINUOUS_SAIL_PENDULUM,
            "InvertedPendulum": CONTINUOUS_SAIL_INVERTED_PENDULUM,
        }
    },
    eval_episodes=100,
    curve_freq=10_000,
    curve_episodes=10,
)

#: How long the continuous profile takes, estimated from single runs on this project's 2-core
#: machine: SAIL / IUPE at 100k env steps ~300 s of training per cell plus ~60 s of curve and
#: final evaluation (Pendulum's episodes are always 200 steps); BCO and BC under 60 s; PPO as
#: GAIL/GAIfO generator ~1.5 ms per env step, i.e. ~150 s at the equal budget and ~750 s at 5x,
#: plus ~60 s of evaluation. 4 envs x 5 seeds: SAIL 40 cells ~14,400 s, IUPE 20 ~7,200 s,
#: BCO + BC 60 ~2,700 s, GAIL and GAIfO 80 cells ~40,800 s: about 65,000 core-seconds, ~9
#: hours on 2 workers.
CONTINUOUS_ESTIMATE = "200 cells, about 9 hours with --workers 2"

#: The LfO algorithms on frames: CnnPolicy (NatureCNN), M's siamese NatureCNN encoder, and
#: fewer gradient steps per iteration than on vectors (a CNN step costs ~50x an MLP's on 2
#: cores) over longer rollout phases.
IMAGE_LFO: dict[str, Any] = {
    "policy": "CnnPolicy",
    "n_steps": 4096,
    "policy_gradient_steps": 200,
    "idm_gradient_steps": 200,
}

PROFILES["images"] = Profile(
    envs=IMAGE_ENVS,
    algos=("sail", "bco", "iupe", "bc", "gaifo"),
    seeds=5,
    demos=(25,),
    baseline_demos=(25,),
    lfo_budget={
        "MovingDot-v0": 30_000,
        "PixelMiniGrid-Empty-6x6-v0": 50_000,
        "PixelMiniGrid-DoorKey-5x5-v0": 100_000,
        "PixelCartPole-v1": 300_000,
    },
    adversarial_budget={
        "MovingDot-v0": 150_000,
        "PixelMiniGrid-Empty-6x6-v0": 250_000,
        "PixelMiniGrid-DoorKey-5x5-v0": 500_000,
        "PixelCartPole-v1": 1_500_000,
    },
    adversarial_label="5x-budget",
    bco_random_per_action=5000,
    kwargs={
        "sail": dict(IMAGE_LFO),
        "iupe": dict(IMAGE_LFO),
        "bco": {"policy": "CnnPolicy"},
        "bc": {"policy": "CnnPolicy", "n_batches": 3000},
        # rl-zoo3's Atari PPO settings (hyperparams/ppo.yml) for the CNN generator
        "gaifo": {
            "policy": "CnnPolicy",
            "n_envs": 8,
            "gen_kwargs": {
                "n_steps": 128,
                "n_epochs": 4,
                "batch_size": 256,
                "learning_rate": 2.5e-4,
                "clip_range": 0.1,
                "vf_coef": 0.5,
                "ent_coef": 0.01,
            },
        },
    },
    env_kwargs={
        "gaifo": {"MovingDot-v0": GAIFO_GOAL, "PixelMiniGrid-Empty-6x6-v0": GAIFO_GOAL},
    },
    eval_episodes=100,
    curve_freq=10_000,
    curve_episodes=10,
)

#: The images profile's size (measured per cell in the records: train_wall_s, peak_rss_mb).
IMAGES_ESTIMATE = "see benchmarks/README.md: run subsets with --algos/--envs/--seeds"

#: MuJoCo locomotion (the ``mujoco`` extra) with rl-zoo3's PPO teachers, trained here on
#: normalised observations (``sail_sb3.teachers.recipes``, ``benchmarks/teachers/README.md``).
#: Both ship; Hopper's is below its band (1,552 against 2,300: ``BELOW_BAND_FLOORS``), and P on
#: Hopper is measured against it.
MUJOCO_ENVS = ("Hopper", "HalfCheetah")

#: GAIL/GAIfO's generator on MuJoCo: imitation's own tuned configuration for GAIL on
#: seals/HalfCheetah-v0 (benchmarking/example_gail_seals_half_cheetah_best_hp_eval.json in the
#: imitation repository: PPO with these values, 8 envs x 512 steps, pi and vf 2 x 32
#: (``FeedForward32Policy``), observations standardised in the policy by
#: ``NormalizeFeaturesExtractor``; discriminator batch 8192, 512 generator transitions kept, 8
#: updates per round) for both envs. imitation trains it for 10M steps; the profile gives 1M.
IMITATION_GAIL_MUJOCO: dict[str, Any] = {
    "n_envs": 8,
    "normalize_obs": True,
    "demo_batch_size": 8192,
    "gen_replay_buffer_capacity": 512,
    "n_disc_updates_per_round": 8,
    "gen_kwargs": {
        "n_steps": 512,
        "batch_size": 64,
        "clip_range": 0.1,
        "ent_coef": 3.992371122209408e-06,
        "gae_lambda": 0.95,
        "gamma": 0.95,
        "learning_rate": 0.00026250519057717037,
        "max_grad_norm": 0.8,
        "n_epochs": 5,
        "vf_coef": 0.11483689492120866,
        "policy_kwargs": {"net_arch": [32, 32]},
    },
}

#: BC on MuJoCo: imitation's tuned configuration for seals/HalfCheetah-v0
#: (benchmarking/example_bc_seals_half_cheetah_best_hp_eval.json: 2 x 32 policy with
#: NormalizeFeaturesExtractor, Adam lr 0.0081, L2 weight 0.0057, batch 64, 20 epochs).
IMITATION_BC_MUJOCO: dict[str, Any] = {
    "normalize_obs": True,
    "net_arch": [32, 32],
    "batch_size": 64,
    "l2_weight": 0.005728455628518169,
    "optimizer_kwargs": {"lr": 0.008056922426724927},
    "n_epochs": 20,
}

PROFILES["mujoco"] = Profile(
    envs=MUJOCO_ENVS,
    algos=("sail", "bco", "bc", "gaifo", "gail"),
    seeds=3,
    demos=(4, 25),
    baseline_demos=(4,),
    demos_by_algo={"bc": (4, 25)},
    # the target: P >= 0.90 within 1M env steps
    lfo_budget={env: 1_000_000 for env in MUJOCO_ENVS},
    adversarial_budget={env: 1_000_000 for env in MUJOCO_ENVS},
    bco_random_per_action=5000,
    kwargs={
        "sail": dict(CONTINUOUS_LFO),
        "bco": dict(CONTINUOUS_LFO),
        "bc": IMITATION_BC_MUJOCO,
        "gaifo": IMITATION_GAIL_MUJOCO,
        "gail": IMITATION_GAIL_MUJOCO,
    },
    adversarial_label="10x-short",
    eval_episodes=100,
    curve_freq=50_000,
    curve_episodes=10,
)

#: The mujoco profile's size: SAIL ~1.2-2.9 ms per env step on one shared core of this
#: machine (HalfCheetah at 200k steps: 240-580 s of training), so up to ~3,000 s per 1M-step
#: cell plus ~300 s of curve and final evaluation (1000-step episodes); 2 envs x 3 seeds x 2
#: demo counts = 12 SAIL cells ~40,000 core-seconds; GAIL and GAIfO 12 cells at 1M, ~740 s of
#: training each (measured) plus evaluation, ~12,000; BCO and BC 18 cells under 100 s each:
#: about 7.5 hours on 2 workers.
MUJOCO_ESTIMATE = "42 cells, about 7.5 hours with --workers 2 (run subsets: --envs/--seeds)"


def _csv(text: str) -> list[str]:
    return [t.strip() for t in text.split(",") if t.strip()]


def build_cells(
    profile: Profile,
    *,
    algos: list[str],
    envs: list[str],
    seeds: int,
    demos: list[int] | None,
    teacher: str,
    eval_episodes: int | None = None,
) -> list[Cell]:
    """The grid's cells, SAIL's (and every shorter) ones first."""
    episodes = eval_episodes or profile.eval_episodes
    cells: list[Cell] = []

    # the teacher of each env: with "auto", the committed trained one, else the scripted one
    kinds = {env: auto_teacher_kind(env) if teacher == "auto" else teacher for env in envs}

    def add(algo: str, env: str, seed: int, n: int, steps: int, variant: str = "default") -> None:
        kwargs = tuple(sorted(profile.kwargs_for(algo, env).items()))
        cells.append(
            Cell(
                algo=algo,
                env=env,
                seed=seed,
                n_demos=n,
                timesteps=steps,
                teacher=kinds[env],
                variant=variant,
                kwargs=kwargs,
                eval_episodes=episodes,
                curve_freq=0 if algo in ("bc", "bco") else profile.curve_freq,
                curve_episodes=profile.curve_episodes,
            )
        )

    for algo in algos:
        for env in envs:
            name = canonical_env_name(env)
            lfo = profile.lfo_budget[name]
            counts = demos or list(profile.demo_counts(algo))
            for n in counts:
                for seed in range(seeds):
                    if algo in ("sail", "iupe"):
                        add(algo, env, seed, n, lfo)
                    elif algo == "bco":
                        add(algo, env, seed, n, N_ACTIONS[name] * profile.bco_random_per_action)
                    elif algo == "bc":
                        add(algo, env, seed, n, 0)
                    else:  # gaifo, gail
                        own = profile.adversarial_budget[name]
                        add(algo, env, seed, n, lfo, "equal-budget")
                        if own != lfo:
                            add(algo, env, seed, n, own, profile.adversarial_label)
                        if name in profile.long_budget:
                            add(algo, env, seed, n, profile.long_budget[name], "long-budget")
    return cells


def _bco_kwargs(cell: Cell) -> Cell:
    """BCO's random phase is its whole budget."""
    if cell.algo != "bco":
        return cell
    kwargs = dict(cell.kwargs)
    kwargs.setdefault("n_random_steps", cell.timesteps)
    return dataclasses.replace(cell, kwargs=tuple(sorted(kwargs.items())))


def cell_json(fields: Mapping[str, Any]) -> str:
    """A cell's settings (every :class:`Cell` field: a record holds them all) as canonical
    JSON, from a :class:`Cell`'s fields or a record; the env by its canonical name."""
    names = [f.name for f in dataclasses.fields(Cell)]
    out = {name: fields.get(name) for name in names}
    out["env"] = canonical_env_name(str(out["env"]))
    out["kwargs"] = dict(out["kwargs"] or {})
    return json.dumps(out, sort_keys=True)


def _fields(cell: Cell) -> dict[str, Any]:
    return {f.name: getattr(cell, f.name) for f in dataclasses.fields(Cell)}


def made_with(cell: Cell, record: Mapping[str, Any]) -> bool:
    """Whether ``record`` is a run of ``cell``: the same key and every setting the same."""
    return record.get("key") == cell.key and cell_json(record) == cell_json(_fields(cell))


def profile_cells(record: Mapping[str, Any]) -> list[Cell]:
    """The cells of ``record``'s key that the profiles build now, one per profile that builds
    it (what ``--profile P --algos A --envs E --demos N --seeds S+1 --teacher T`` runs for it);
    none for a variant's key, an ``--lfo-steps`` budget or an env a profile does not have."""
    name = canonical_env_name(str(record.get("env")))
    found = []
    for profile in PROFILES.values():
        if name not in profile.lfo_budget or record.get("algo") not in ALGOS:
            continue
        cells = build_cells(
            profile,
            algos=[str(record["algo"])],
            envs=[name],
            seeds=int(record["seed"]) + 1,
            demos=[int(record["n_demos"])],
            teacher=str(record["teacher"]),
        )
        found += [c for c in map(_bco_kwargs, cells) if c.key == record.get("key")]
    return found


def superseded(record: Mapping[str, Any]) -> bool:
    """Whether a profile now builds ``record``'s key with other settings (constructor
    arguments, evaluation episodes, curve) and none with the record's: the profile changed
    since the run, which then no longer stands for the profile's cell."""
    cells = profile_cells(record)
    return bool(cells) and not any(made_with(c, record) for c in cells)


def stands(record: Mapping[str, Any], cells: Mapping[str, Cell]) -> bool:
    """Whether ``record`` may stand for the cell of its key in ``cells`` (key -> cell): there
    is none, or the record was made with it."""
    cell = cells.get(str(record.get("key")))
    return cell is None or made_with(cell, record)


def retire_superseded(out: Path, cells: list[Cell]) -> int:
    """Move the records of ``out`` whose key is one of ``cells`` but whose settings are not
    that cell's to ``<out>.stale.jsonl`` (their cells then run again with the grid's
    settings); returns how many."""
    by_key = {c.key: c for c in cells}
    return retire(out, lambda r: not stands(r, by_key))


def _variant_label(variant: str, cell: Cell) -> str:
    """A ``--variant`` cell's label: the variant, with a GAIL/GAIfO cell's budget label after
    it (their cells at each budget must keep apart keys)."""
    own = {"default", "equal-budget", "long-budget"} | {
        p.adversarial_label for p in PROFILES.values()
    }
    if variant in own or "|" in variant:
        raise SystemExit(f"--variant {variant!r}: a profile's own label or a '|' is not a variant")
    return f"{variant}-{cell.variant}" if cell.algo in ("gaifo", "gail") else variant


def _tuned(cells: list[Cell], path: Path, parser: argparse.ArgumentParser) -> list[Cell]:
    """The cells of the yaml's algorithm (its file name: ``sail.yml``) with its kwargs for
    their env on top, labelled ``tuned``; the profile's budget stays (``n_timesteps`` of the
    file is not used: budgets are the grid's, the same for every variant)."""
    from sail_sb3.common.hyperparams import load_hyperparams, plain_hyperparams

    algo = path.stem
    if algo not in ALGOS:
        parser.error(f"--hyperparams: the file name must be an algorithm ({list(ALGOS)}.yml)")
    out = []
    for c in cells:
        if c.algo != algo:
            continue
        tuned = plain_hyperparams(load_hyperparams(path, env=c.env, algo=algo))
        tuned.pop("n_timesteps", None)
        kwargs = tuple(sorted({**dict(c.kwargs), **tuned}.items()))
        out.append(dataclasses.replace(c, variant="tuned", kwargs=kwargs))
    if not out:
        parser.error(f"--hyperparams {path}: no {algo} cells in this grid (see --algos)")
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--profile", default="paper", choices=sorted(PROFILES))
    parser.add_argument("--algos", default=None, help=f"comma-separated, from {ALGOS}")
    parser.add_argument("--envs", default=None, help="comma-separated env ids")
    parser.add_argument("--seeds", type=int, default=None, help="number of seeds (0..n-1)")
    parser.add_argument(
        "--demos",
        default=None,
        help="comma-separated trajectory counts, for every algorithm (default: the profile's)",
    )
    parser.add_argument(
        "--teacher",
        default="auto",
        choices=["auto", "trained", "scripted"],
        help="auto (default): the committed trained teacher where there is one (CartPole, "
        "Acrobot, LunarLander), else the scripted one (MountainCar)",
    )
    parser.add_argument("--episodes", type=int, default=None, help="evaluation episodes")
    parser.add_argument(
        "--lfo-steps",
        type=int,
        default=None,
        help="SAIL/IUPE env steps (and GAIL/GAIfO's equal budget) instead of the profile's, "
        "e.g. a first look at a long budget; the steps are in each cell's key",
    )
    parser.add_argument("--out", type=Path, default=None, help="JSONL results file")
    parser.add_argument("--dry-run", action="store_true", help="list the cells, run nothing")
    parser.add_argument(
        "--budget",
        default="profile",
        choices=["profile", "equal-budget", "long-budget", "all"],
        help="GAIL/GAIfO cells: the equal (SAIL's) and own budgets (profile, the default), "
        "only the equal budget, only the long budget (where their curves flatten; the paper "
        "profile: 500k, 1M on LunarLander), or all three",
    )
    parser.add_argument(
        "--variant",
        default=None,
        help="name of a configuration variant: its cells get this label (in the key) and the "
        "--set constructor arguments on top of the profile's; GAIL/GAIfO cells keep their "
        "budget in the label (e.g. 'log-d-equal-budget'); pick the --algos the arguments fit",
    )
    parser.add_argument(
        "--set",
        default="{}",
        dest="set_kwargs",
        help="JSON constructor arguments for --variant, e.g. '{\"adversarial_loss\": false}'",
    )
    parser.add_argument(
        "--hyperparams",
        type=Path,
        default=None,
        help="rl-zoo3-style yaml (benchmarks.tune's output): its kwargs for each env it names "
        "go on top of the profile's, for the --algos cells of the file's algorithm "
        "(sail.yml: sail); the cells get the variant label 'tuned'",
    )
    parser.add_argument(
        "--keep-stale",
        action="store_true",
        help="keep the records of --out that carry no code commit (made before records "
        "named the code that made them) and skip their cells; by default they are moved to "
        "<out>.stale.jsonl and their cells run again on this code",
    )
    add_executor_args(parser)
    args = parser.parse_args(argv)

    profile = PROFILES[args.profile]
    algos = _csv(args.algos) if args.algos else list(profile.algos)
    unknown = sorted(set(algos) - set(ALGOS))
    if unknown:
        parser.error(f"unknown algorithm(s) {unknown}; known: {list(ALGOS)}")
    if not imitation_available():
        skipped = [a for a in algos if a in NEEDS_IMITATION]
        if skipped:
            print(
                f"imitation is not installed: skipping {skipped} "
                "(pip install 'sail-sb3[imitation]', compat stack)",
                file=sys.stderr,
            )
        algos = [a for a in algos if a not in NEEDS_IMITATION]
    envs = _csv(args.envs) if args.envs else list(profile.envs)
    demos = [int(d) for d in _csv(args.demos)] if args.demos else None
    if args.lfo_steps is not None:
        if args.lfo_steps <= 0:
            parser.error(f"--lfo-steps must be > 0, got {args.lfo_steps}")
        # the budget is in every key: these cells never stand for the profile's own
        profile = dataclasses.replace(
            profile, lfo_budget={env: args.lfo_steps for env in profile.lfo_budget}
        )
    cells = build_cells(
        profile,
        algos=algos,
        envs=envs,
        seeds=args.seeds or profile.seeds,
        demos=demos,
        teacher=args.teacher,
        eval_episodes=args.episodes,
    )
    cells = [_bco_kwargs(c) for c in cells]
    adversarial = ("gaifo", "gail")
    if args.budget == "profile":
        cells = [c for c in cells if c.algo not in adversarial or c.variant != "long-budget"]
    elif args.budget != "all":
        cells = [c for c in cells if c.algo not in adversarial or c.variant == args.budget]
    extra = json.loads(args.set_kwargs)
    if extra and not args.variant:
        parser.error("--set needs --variant (its cells must not share the default cells' keys)")
    if args.variant:
        cells = [
            dataclasses.replace(
                c,
                variant=_variant_label(args.variant, c),
                kwargs=tuple(sorted({**dict(c.kwargs), **extra}.items())),
            )
            for c in cells
        ]
    if args.hyperparams:
        cells = _tuned(cells, args.hyperparams, parser)
    out = args.out or RESULTS_DIR / (
        "grid.jsonl" if args.profile == "paper" else f"grid-{args.profile}.jsonl"
    )
    if args.dry_run:
        by_key = {c.key: c for c in cells}
        done = {
            r["key"]
            for r in load_records(out)
            if (args.keep_stale or reusable(r)) and stands(r, by_key)
        }
        for c in cells:
            print(c.key, json.dumps(dict(c.kwargs)), *(["(recorded)"] if c.key in done else []))
        todo = sum(c.key not in done for c in cells)
        print(f"{len(cells)} cells -> {out} ({todo} to run)")
        return 0
    if not args.keep_stale:
        moved = retire_stale(out)
        if moved:
            print(f"{moved} record(s) without a code commit moved to {stale_path(out)}; re-running")
    moved = retire_superseded(out, cells)
    if moved:
        print(
            f"{moved} record(s) made with other settings than this grid's cells of the same "
            f"key moved to {stale_path(out)}; re-running them"
        )
    run_cells(cells, out, executor=executor_from_args(args))
    print(f"{len(load_records(out))} records in {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
