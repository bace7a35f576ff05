"""Where do LfO policies fail on PixelMiniGrid? Stuck episodes against the teacher's coverage.

In the ``images`` profile SAIL's P on ``PixelMiniGrid-Empty-6x6-v0`` is bimodal over seeds
(about 0.99 or 0.6-0.75): a run either solves every held-out episode or loses the same
~15 % of them. This probe trains one cell of the harness (the ``images`` profile's SAIL or
IUPE configuration, with ``--set`` arguments on top), then reads the MiniGrid state
(``env.unwrapped.agent_pos`` / ``agent_dir``, which the learner never sees) to say

* how much of the env the teacher's demonstrations cover: the distinct ``(x, y, direction)``
  states of the ``--demos`` episodes the harness collects (reset seeds ``0..demos-1``), of the
  grid's free cells x 4 directions;
* whether the inverse model M labels those teacher pairs right (its mode against the
  scripted teacher's true action), and whether pi reproduces the teacher's action on the
  teacher's own states;
* on ``--episodes`` held-out episodes (reset seeds from
  :data:`sail_sb3.evaluation.EVAL_SEED`, as the harness evaluates), which fail, and where
  they end: a failing episode is *stuck* when its last :data:`STUCK_STEPS` steps all left the
  agent's state unchanged (``forward`` into a wall, a no-op under a deterministic policy,
  repeats forever), with pi's and the teacher's action there and whether the teacher's
  demonstrations ever visited that state.

Results go to ``results/minigrid_probe.jsonl`` (one record per trained cell, with versions and
CPU) and a table to ``results/minigrid_probe.md``::

    XDG_RUNTIME_DIR=/tmp OMP_NUM_THREADS=1 python -m benchmarks.minigrid_probe --seeds 0,4
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from collections import Counter
from collections.abc import Callable
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from benchmarks.records import append_record, load_records

RESULTS = Path(__file__).resolve().parent / "results"
ENV_ID = "PixelMiniGrid-Empty-6x6-v0"

#: Steps without a change of the agent's state that make a failing episode "stuck".
STUCK_STEPS = 8

State = tuple[int, int, int]  # (x, y, direction)


def agent_state(env: gym.Env) -> State:
    """The MiniGrid agent's ``(x, y, direction)`` (hidden from the learner)."""
    u: Any = env.unwrapped
    x, y = (int(v) for v in u.agent_pos)
    return x, y, int(u.agent_dir)


def free_states(env: gym.Env) -> int:
    """Free cells of the current grid (nothing on them) x 4 directions."""
    u: Any = env.unwrapped
    free = sum(
        u.grid.get(i, j) is None or (i, j) == tuple(u.agent_pos)
        for i in range(u.grid.width)
        for j in range(u.grid.height)
    )
    return 4 * int(free)


def _teacher_for(env: gym.Env) -> Any:
    from sail_sb3.envs.minigrid import minigrid_teacher

    return minigrid_teacher(env)


def _act(policy: Any, obs: np.ndarray) -> int:
    return int(np.asarray(policy.predict(obs, deterministic=True)[0]).reshape(-1)[0])


def teacher_data(env_id: str, n_demos: int, seed: int = 0) -> dict[str, Any]:
    """The teacher's demonstration episodes (reset seeds ``seed..seed+n_demos-1``, as
    :func:`benchmarks.harness.prepare` collects them): states, frames, true actions."""
    from sail_sb3.common.compat import resolve_env_id

    env = gym.make(resolve_env_id(env_id))
    teacher = _teacher_for(env)
    states: list[State] = []
    obs_l, next_l, acts = [], [], []
    n_free = 0
    for ep in range(n_demos):
        obs, _ = env.reset(seed=seed + ep)
        n_free = max(n_free, free_states(env))
        done = False
        while not done:
            states.append(agent_state(env))
            action = _act(teacher, obs)
            next_obs, _, terminated, truncated, _ = env.step(action)
            obs_l.append(obs)
            next_l.append(next_obs)
            acts.append(action)
            obs, done = next_obs, terminated or truncated
    env.close()
    return {
        "states": states,
        "obs": np.stack(obs_l),
        "next_obs": np.stack(next_l),
        "actions": np.asarray(acts),
        "free_states": n_free,
    }


def trace_episodes(
    policy: Any, env_id: str, n_episodes: int, *, seed: int | None = None
) -> list[dict[str, Any]]:
    """``policy``'s greedy episodes on held-out reset seeds, with where each ends.

    Returns one dict per episode: ``start`` and ``end`` states, ``return``, ``steps``,
    ``stuck`` (it failed and its last :data:`STUCK_STEPS` steps left the state unchanged),
    and the policy's and the teacher's action in the end state.
    """
    from sail_sb3.common.compat import resolve_env_id
    from sail_sb3.evaluation import EVAL_SEED

    first = EVAL_SEED if seed is None else seed
    env = gym.make(resolve_env_id(env_id))
    teacher = _teacher_for(env)
    out = []
    for ep in range(n_episodes):
        obs, _ = env.reset(seed=first + ep)
        start = agent_state(env)
        unchanged, ret, steps, done = 0, 0.0, 0, False
        while not done:
            before = agent_state(env)
            obs, reward, terminated, truncated, _ = env.step(_act(policy, obs))
            unchanged = unchanged + 1 if agent_state(env) == before else 0
            ret, steps, done = ret + float(reward), steps + 1, terminated or truncated
        end = agent_state(env)
        failed = ret <= 0.0
        out.append(
            {
                "start": start,
                "end": end,
                "return": ret,
                "steps": steps,
                "stuck": failed and unchanged >= STUCK_STEPS,
                "policy_action": _act(policy, obs) if failed else None,
                "teacher_action": _act(teacher, obs) if failed else None,
            }
        )
    env.close()
    return out


def label_accuracy(model: Any, data: dict[str, Any]) -> float | None:
    """M's mode on the teacher's pairs against the teacher's true actions (``None`` without
    an inverse model)."""
    import torch as th

    if getattr(model, "idm", None) is None:
        return None
    policy = model.policy
    with th.no_grad():
        obs = policy.obs_to_tensor(data["obs"])[0]
        nxt = policy.obs_to_tensor(data["next_obs"])[0]
        labels = model.idm_head.to_env(model.idm_head.mode(model.idm(obs, nxt)))
    return float(np.mean(labels.cpu().numpy().reshape(-1) == data["actions"]))


def analyse(model: Any, env_id: str, n_demos: int, episodes: int) -> dict[str, Any]:
    """Coverage, labels and failures of a trained ``model`` (see the module docstring)."""
    data = teacher_data(env_id, n_demos)
    seen = set(data["states"])
    pi_acc = float(
        np.mean([_act(model, o) == a for o, a in zip(data["obs"], data["actions"], strict=True)])
    )
    eps = trace_episodes(model, env_id, episodes)
    failed = [e for e in eps if e["return"] <= 0.0]
    stuck = Counter(tuple(e["end"]) for e in failed if e["stuck"])
    at = {tuple(e["end"]): e for e in reversed(failed)}  # an episode ending in each state
    return {
        "teacher_pairs": len(data["states"]),
        "teacher_states": len(seen),
        "free_states": data["free_states"],
        "label_accuracy": label_accuracy(model, data),
        "policy_accuracy_on_teacher_states": pi_acc,
        "episodes": episodes,
        "failed": len(failed),
        "stuck": sum(stuck.values()),
        "stuck_states": [
            {
                "state": list(s),
                "episodes": n,
                "in_demonstrations": s in seen,
                "policy_action": at[s]["policy_action"],
                "teacher_action": at[s]["teacher_action"],
            }
            for s, n in stuck.most_common()
        ],
        "mean_return": float(np.mean([e["return"] for e in eps])),
    }


def train_cell(
    algo: str, env_id: str, seed: int, n_demos: int, timesteps: int, kwargs: dict[str, Any]
) -> Any:
    """One harness cell (``images`` profile configuration + ``kwargs``), trained; the model."""
    import torch as th

    from benchmarks.harness import Cell, _make_algo, prepare
    from benchmarks.run import PROFILES
    from sail_sb3.demos import load_demonstrations

    th.set_num_threads(1)
    profile_kwargs = dict(PROFILES["images"].kwargs.get(algo, {}))
    cell = Cell(
        algo,
        env_id,
        seed,
        n_demos,
        timesteps,
        teacher="scripted",
        kwargs=tuple(sorted({**profile_kwargs, **kwargs}.items())),
    )
    with tempfile.TemporaryDirectory() as cache:
        prepared = prepare(env_id, n_demos, "scripted", 10, Path(cache))
        model = _make_algo(cell, load_demonstrations(prepared["demos"]), prepared)
    model.learn(timesteps)
    return model


def render_table(records: list[dict[str, Any]]) -> str:
    lines = [
        "# PixelMiniGrid: where the policies fail",
        "",
        "Written by `python -m benchmarks.minigrid_probe` (commands in `benchmarks/README.md`). "
        "Greedy held-out episodes (reset seeds from `EVAL_SEED`); *stuck*: a failing episode "
        f"whose last {STUCK_STEPS} steps left the agent's (x, y, direction) unchanged. "
        "States are (x, y, direction), direction 0 east, 1 south, 2 west, 3 north; actions "
        "0 left, 1 right, 2 forward (DoorKey: also 3 pickup, 4 toggle; its layout changes "
        "with the reset seed, and a state there is only the agent's (x, y, direction)).",
        "",
        "| env | algo | variant | seed | steps | teacher states / free | M labels right | "
        "pi = teacher on its states | failed / episodes | stuck | stuck at (state: episodes, "
        "pi / teacher action, in demos) |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in records:
        a = r["analysis"]
        where = "; ".join(
            f"{tuple(s['state'])}: {s['episodes']}, {s['policy_action']} / {s['teacher_action']}"
            f", {'yes' if s['in_demonstrations'] else 'no'}"
            for s in a["stuck_states"]
        )
        acc = "-" if a["label_accuracy"] is None else f"{a['label_accuracy']:.3f}"
        lines.append(
            f"| {r['env']} | {r['algo']} | {r['variant']} | {r['seed']} | {r['timesteps']} | "
            f"{a['teacher_states']} / {a['free_states']} | {acc} | "
            f"{a['policy_accuracy_on_teacher_states']:.3f} | {a['failed']} / {a['episodes']} | "
            f"{a['stuck']} | {where or '-'} |"
        )
    return "\n".join(lines) + "\n"


def _key(record: dict[str, Any]) -> tuple[Any, ...]:
    return tuple(record[k] for k in ("env", "algo", "variant", "seed", "timesteps", "demos"))


def main(argv: list[str] | None = None, *, train: Callable[..., Any] = train_cell) -> int:
    from benchmarks.records import code_version
    from sail_sb3.common.compat import versions

    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--env", default=ENV_ID)
    p.add_argument("--algo", default="sail", choices=("sail", "iupe", "bco"))
    p.add_argument("--seeds", default="0", help="comma-separated training seeds")
    p.add_argument("--demos", type=int, default=25)
    p.add_argument("--timesteps", type=int, default=50_000)
    p.add_argument("--episodes", type=int, default=100)
    p.add_argument("--variant", default="default", help="label of the --set arguments")
    p.add_argument("--set", dest="set_kwargs", default="{}", help="JSON constructor arguments")
    p.add_argument("--out", type=Path, default=RESULTS / "minigrid_probe.jsonl")
    args = p.parse_args(argv)
    kwargs = json.loads(args.set_kwargs)
    done = {_key(r) for r in load_records(args.out)}
    for seed in (int(s) for s in args.seeds.split(",")):
        key = (args.env, args.algo, args.variant, seed, args.timesteps, args.demos)
        if key in done:  # resumable: a recorded cell is not trained again
            continue
        start = time.perf_counter()
        model = train(args.algo, args.env, seed, args.demos, args.timesteps, kwargs)
        record = {
            "env": args.env,
            "algo": args.algo,
            "variant": args.variant,
            "kwargs": kwargs,
            "seed": seed,
            "timesteps": args.timesteps,
            "demos": args.demos,
            "analysis": analyse(model, args.env, args.demos, args.episodes),
            "wall_s": round(time.perf_counter() - start, 1),
            "versions": versions(),
            "code": code_version(),
        }
        append_record(args.out, record)
        print(json.dumps({k: record[k] for k in ("variant", "seed", "analysis")}))
    args.out.with_suffix(".md").write_text(render_table(load_records(args.out)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
