"""Training on several environments with SB3 callbacks."""

from stable_baselines3.common.callbacks import (
    BaseCallback,
    CallbackList,
    CheckpointCallback,
    EvalCallback,
)
from stable_baselines3.common.env_util import make_vec_env

from sail_sb3 import SAIL
from sail_sb3.demos import collect_trajectories
from sail_sb3.evaluation import make_eval_env
from sail_sb3.teachers import scripted_teacher

# Tiny budgets for CI. A real CartPole run: total_timesteps=30_000 with the defaults
# (n_random_steps = |A| x 5000, 500 gradient steps per iteration), eval_freq=5_000.
SMALL = dict(n_random_steps=500, n_steps=250, idm_gradient_steps=20, policy_gradient_steps=20)

demos = collect_trajectories(scripted_teacher("CartPole-v1"), "CartPole-v1", 2)
venv = make_vec_env("CartPole-v1", n_envs=2, seed=0)  # any VecEnv; SubprocVecEnv works too


class StopWhenLabelsAgree(BaseCallback):
    """Stop once pi agrees with M's labels on 99% of the teacher's states."""

    def _on_step(self) -> bool:
        stats = getattr(self.model, "last_train_stats", {})
        return stats.get("policy_label_agreement", 0.0) < 0.99


callbacks = CallbackList(
    [
        CheckpointCallback(save_freq=500, save_path="checkpoints", name_prefix="sail"),
        # Held-out seeds (sail_sb3.evaluation.EVAL_SEED and up), like every number in these docs.
        EvalCallback(make_eval_env("CartPole-v1"), n_eval_episodes=2, eval_freq=500, verbose=0),
        StopWhenLabelsAgree(),
    ]
)
model = SAIL("MlpPolicy", venv, demonstrations=demos, seed=0, **SMALL)
model.learn(total_timesteps=1_500, callback=callbacks)  # progress_bar=True shows a bar
print(model.num_timesteps, "environment steps;", model.last_train_stats)
