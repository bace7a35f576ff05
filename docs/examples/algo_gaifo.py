"""GAIfO from observation-only demonstrations, through sail_sb3.GAIFO (needs imitation)."""

from sail_sb3 import GAIFO
from sail_sb3.demos import collect_trajectories, observation_only
from sail_sb3.teachers import load_teacher

teacher = load_teacher("CartPole-v1")
trajectories = collect_trajectories(teacher, "CartPole-v1", 2)
demos = observation_only([t.obs for t in trajectories])  # no teacher actions anywhere

model = GAIFO(
    "MlpPolicy",
    "CartPole-v1",
    demonstrations=demos,
    seed=0,
    allow_variable_horizon=True,  # CartPole episodes end early: see "Variable horizon" below
    gen_kwargs={"n_steps": 256, "batch_size": 64},
    demo_batch_size=64,
)
model.learn(total_timesteps=512)  # tiny, for CI; a real CartPole run: ~80_000 or more
print(model.last_train_stats["discriminator_accuracy"])
model.save("gaifo_cartpole.zip")  # the generator, an SB3 PPO zip
