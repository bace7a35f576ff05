"""SAIL on MuJoCo's InvertedPendulum (pip install "sail-sb3[mujoco]")."""

from sail_sb3 import SAIL
from sail_sb3.common.compat import resolve_env_id
from sail_sb3.demos import collect_trajectories
from sail_sb3.evaluation import evaluate_performance
from sail_sb3.teachers import load_teacher

env_id = resolve_env_id("InvertedPendulum")  # -v4 on gymnasium 0.29, -v5 on 1.x
teacher = load_teacher(env_id, kind="scripted")  # linear state feedback, return 1000
demos = collect_trajectories(teacher, env_id, 2)

# Tiny budgets for CI. A real run: 4 demonstrations, total_timesteps=100_000, the defaults.
model = SAIL(
    "MlpPolicy",
    env_id,
    demonstrations=demos,
    n_random_steps=600,
    n_steps=400,
    idm_gradient_steps=20,
    policy_gradient_steps=20,
    seed=0,
).learn(1_400)
result = evaluate_performance(model, env_id, teacher, n_episodes=2)
print(f"AER {result.model.mean_return:.1f}, P {result.performance:.2f}")
