"""The evaluation protocol: AER on held-out seeds, and the Performance P."""

from sail_sb3 import SAIL
from sail_sb3.demos import collect_trajectories
from sail_sb3.evaluation import (
    EVAL_SEED,
    evaluate,
    evaluate_performance,
    performance,
    random_return,
)
from sail_sb3.teachers import scripted_teacher

# A real evaluation (every reported number) uses N_EVAL = 100, the default; 3 here for CI.
N_EVAL = 3
SMALL = dict(n_random_steps=500, n_steps=500, idm_gradient_steps=20, policy_gradient_steps=20)

teacher = scripted_teacher("CartPole-v1")
demos = collect_trajectories(teacher, "CartPole-v1", 2)  # seeds 0, 1: far below EVAL_SEED
model = SAIL("MlpPolicy", "CartPole-v1", demonstrations=demos, seed=0, **SMALL)
model.learn(total_timesteps=1_500)

# AER: episodes seeded EVAL_SEED, EVAL_SEED + 1, ... never used in training.
student = evaluate(model, "CartPole-v1", n_episodes=N_EVAL)
print(f"AER {student.mean_return:.1f} +- {student.std_return:.1f} from seed {EVAL_SEED}")

# P = (AER - random) / (teacher - random), both references measured the same way.
rand = random_return("CartPole-v1", n_episodes=N_EVAL)
expert = evaluate(teacher, "CartPole-v1", n_episodes=N_EVAL)
print("P =", performance(student.mean_return, rand.mean_return, expert.mean_return))

# Or all at once, with every EvaluationResult (returns, lengths, versions) kept.
result = evaluate_performance(
    model, "CartPole-v1", teacher, n_episodes=N_EVAL, references=(rand, expert)
)
print(result.performance, result.to_dict()["model"]["versions"]["stable-baselines3"])
