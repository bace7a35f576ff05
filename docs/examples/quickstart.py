"""Quick start: teacher -> observation-only demonstrations -> SAIL -> AER and P on CartPole."""

from sail_sb3 import SAIL
from sail_sb3.demos import collect_trajectories
from sail_sb3.evaluation import evaluate_performance
from sail_sb3.teachers import load_teacher

# Tiny budgets so this page's code runs in CI in seconds. For a real run use
# N_DEMOS = 10, TIMESTEPS = 30_000, N_EVAL = 100 and drop SMALL (the defaults).
N_DEMOS, TIMESTEPS, N_EVAL = 2, 1_500, 3
SMALL = dict(n_random_steps=500, n_steps=500, idm_gradient_steps=20, policy_gradient_steps=20)

teacher = load_teacher("CartPole-v1")  # the PPO teacher shipped in the package
demos = collect_trajectories(teacher, "CartPole-v1", N_DEMOS)  # teacher actions never read

model = SAIL("MlpPolicy", "CartPole-v1", demonstrations=demos, seed=0, verbose=0, **SMALL)
model.learn(total_timesteps=TIMESTEPS)

model.save("sail_cartpole")
model = SAIL.load("sail_cartpole")  # predicting needs neither demonstrations nor an env

result = evaluate_performance(model, "CartPole-v1", teacher, n_episodes=N_EVAL)
print(f"AER {result.model.mean_return:.1f}  P {result.performance:.2f}")
