"""Logging: SB3's logger, its CSV/JSON output, and tensorboard."""

import csv

from stable_baselines3.common.logger import configure

from sail_sb3 import SAIL
from sail_sb3.demos import collect_trajectories
from sail_sb3.teachers import scripted_teacher

# Tiny budgets for CI; a real run: total_timesteps=30_000 with the defaults, SMALL dropped.
SMALL = dict(n_random_steps=500, n_steps=500, idm_gradient_steps=20, policy_gradient_steps=20)
demos = collect_trajectories(scripted_teacher("CartPole-v1"), "CartPole-v1", 2)

# 1. tensorboard, the SB3 way: one run directory per learn() call under runs/.
model = SAIL(
    "MlpPolicy",
    "CartPole-v1",
    demonstrations=demos,
    seed=0,
    tensorboard_log="runs",
    verbose=1,
    **SMALL,
)
model.learn(total_timesteps=1_500, tb_log_name="sail_cartpole")  # runs/sail_cartpole_1/

# 2. Any SB3 logger: here stdout + CSV + tensorboard into logs/.
model = SAIL("MlpPolicy", "CartPole-v1", demonstrations=demos, seed=0, **SMALL)
model.set_logger(configure("logs", ["stdout", "csv", "tensorboard"]))
model.learn(total_timesteps=1_500)

with open("logs/progress.csv") as f:
    rows = list(csv.DictReader(f))
print(sorted(rows[-1]))  # train/idm_accuracy, train/discriminator_accuracy, ...
