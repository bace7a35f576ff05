"""BCO and BCO(alpha) on CartPole."""

from sail_sb3 import BCO
from sail_sb3.demos import collect_trajectories
from sail_sb3.teachers import load_teacher

# Tiny budgets for CI. A real run: n_random_steps=None (|A| x 5000), the default gradient
# steps, total_timesteps=10_000 for BCO(0) on CartPole.
SMALL = dict(n_random_steps=500, idm_gradient_steps=20, policy_gradient_steps=20)
demos = collect_trajectories(load_teacher("CartPole-v1"), "CartPole-v1", 2)

bco = BCO("MlpPolicy", "CartPole-v1", demonstrations=demos, seed=0, **SMALL)
bco.learn(total_timesteps=500)  # BCO(0): one round, the random phase is the whole budget

bco_alpha = BCO("MlpPolicy", "CartPole-v1", demonstrations=demos, alpha=0.5, seed=0, **SMALL)
bco_alpha.learn(total_timesteps=1_500)  # + rollouts of alpha x n_random_steps per iteration
print(bco_alpha.predict([0.0, 0.0, 0.01, 0.0], deterministic=True)[0])
