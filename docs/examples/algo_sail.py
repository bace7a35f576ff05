"""SAIL on CartPole, with the switches of every deliberate departure from the paper."""

from sail_sb3 import SAIL
from sail_sb3.demos import collect_trajectories
from sail_sb3.teachers import load_teacher

# Tiny budgets for CI. A real run: 25 demonstrations, total_timesteps=100_000 (CartPole,
# MountainCar, Acrobot) or 200_000 (LunarLander, learning_rate=5e-3), the defaults otherwise.
SMALL = dict(n_random_steps=500, n_steps=500, idm_gradient_steps=20, policy_gradient_steps=20)
demos = collect_trajectories(load_teacher("CartPole-v1"), "CartPole-v1", 2)

model = SAIL(
    "MlpPolicy",
    "CartPole-v1",
    demonstrations=demos,
    generator_loss=True,  # Eq. 2 back-propagates into pi (Algorithm 1 line 9)
    adversarial_loss=True,  # Eq. 1 flows from D through G into pi
    discriminator_filter=True,  # line 12: append only what D takes for the teacher
    generator_action="straight_through",  # "soft": feed softmax(pi) to G instead
    generator_on_interactions=True,  # anchor G on I^s with the actions really taken
    seed=0,
    **SMALL,
)
model.learn(total_timesteps=1_500)
print({k: round(v, 3) for k, v in model.last_train_stats.items()})
