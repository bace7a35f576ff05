"""IUPE on CartPole, with the shipped goal-aware function and with a custom one."""

from sail_sb3 import IUPE
from sail_sb3.common.buffers import StudentTrajectory
from sail_sb3.demos import collect_trajectories
from sail_sb3.iupe import goal_for
from sail_sb3.teachers import load_teacher

# Tiny budgets for CI; a real CartPole run: total_timesteps=100_000 with the defaults.
SMALL = dict(n_random_steps=500, n_steps=500, idm_gradient_steps=20, policy_gradient_steps=20)
demos = collect_trajectories(load_teacher("CartPole-v1"), "CartPole-v1", 2)

model = IUPE("MlpPolicy", "CartPole-v1", demonstrations=demos, seed=0, **SMALL)
model.learn(total_timesteps=1_500)  # goal: sail_sb3.iupe.goals.cartpole_goal (>= 195 steps)
print(goal_for("CartPole-v1").__name__)


def lasted_50_steps(trajectory: StudentTrajectory) -> bool:
    """A goal-aware function reads observations and episode ends only, never rewards."""
    return len(trajectory) >= 50


model = IUPE(
    "MlpPolicy", "CartPole-v1", demonstrations=demos, goal_fn=lasted_50_steps, seed=0, **SMALL
)
model.learn(total_timesteps=1_500)
