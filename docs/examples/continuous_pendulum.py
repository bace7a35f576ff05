"""SAIL on Pendulum-v1: continuous (Box) actions, learned from the teacher's states only."""

from stable_baselines3.common.evaluation import evaluate_policy

from sail_sb3 import SAIL
from sail_sb3.demos import collect_trajectories
from sail_sb3.teachers import load_teacher

# Tiny budgets for CI. A real run: 4 demonstrations, total_timesteps=50_000 or more, the
# defaults otherwise (n_random_steps = |A| x 5000 = 5000 for Pendulum's 1-D torque).
SMALL = dict(n_random_steps=600, n_steps=400, idm_gradient_steps=20, policy_gradient_steps=20)
teacher = load_teacher("Pendulum-v1", kind="scripted")  # energy swing-up + balance controller
demos = collect_trajectories(teacher, "Pendulum-v1", 2)

model = SAIL(
    "MlpPolicy",
    "Pendulum-v1",
    demonstrations=demos,
    bc_loss="mse",  # the Box default: squared error of pi's mean ("nll": Gaussian likelihood)
    generator_action="mean",  # G takes pi's mean action itself ("sample": a reparameterised draw)
    seed=0,
    **SMALL,
)
model.learn(total_timesteps=1_400)
action, _ = model.predict(model.env.reset(), deterministic=True)
print("action", action, "inside", model.action_space)
mean, std = evaluate_policy(model, model.env, n_eval_episodes=2)
print(f"return {mean:.1f} +- {std:.1f}")
