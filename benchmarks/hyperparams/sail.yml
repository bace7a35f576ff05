# Hyper-parameters of sail, rl-zoo3 style: env -> constructor arguments + n_timesteps.
# Written by benchmarks/tune.py; read with sail_sb3.common.hyperparams.load_hyperparams or sail-sb3 train --hyperparams FILE.

# python -m benchmarks.tune --algo sail --env LunarLanderContinuous --profile continuous --trials 8 --seeds 2 --demos 4 --episodes 10 --report-every 50000 --enqueue-default --seed 1
# 8 trials (1 complete, 7 pruned, 0 failed; local backend, 28.3 min); best: trial 0
# best score: mean P 0.759 over training seeds 0..1 (P per seed [0.6912, 0.8261]), each on episodes 2000000..2000009 (TUNE_SEED; never the held-out EVAL_SEED ones)
# the default configuration (trial 0): mean P 0.759 (P per seed [0.6912, 0.8261])
# profile continuous, 4 scripted teacher trajectories, 2026-12-15T16:26:21Z
# sail-sb3 0.1.0, gymnasium 0.29.1, stable-baselines3 2.2.1, torch 2.13.0+cpu, numpy 1.26.4, imitation 1.0.1, optuna 5.1.0, ray 2.61.0; python 3.11.7
LunarLanderContinuous:
  n_timesteps: 100000
  policy_kwargs:
    net_arch:
    - 64
    - 64
  policy_obs_norm: teacher+random
  learning_rate: 0.0005
  idm_learning_rate: 0.005
  batch_size: 128
  idm_batch_size: 128
  policy_gradient_steps: 500
  idm_gradient_steps: 500
  n_steps: 2048
  adversarial_coef: 0.1
  generator_coef: 1.0
  disc_gradient_steps: 10
  filter_threshold: 0.5
