"""Can PixelCartPole's frames be learned from? Supervised probes of the inverse model and BC.

SAIL, BCO and IUPE label the teacher's frames with an inverse dynamics model M trained on
random transitions; their policy then clones those labels. On ``PixelCartPole-v1`` both steps
failed in the ``images`` profile: M was at chance on held-out random transitions and
imitation's BC, *with* the teacher's true actions, at P 0. This probe separates what the frames
allow from what the models do. It trains, outside any algorithm, on fixed data:

* ``idm``: M on ``--random`` random transitions, scored on held-out random transitions (other
  seeds), in three designs: ``siamese`` (the library's :class:`InverseDynamicsModel` with SB3's
  ``NatureCNN`` encoding each frame stack on its own, the MLP reading ``[phi(s), phi(s') -
  phi(s)]``), ``early`` (one ``NatureCNN`` over the channels of ``s_t`` and ``s_t+1``
  stacked, so its first convolution can compare the two frame stacks pixel by pixel) and
  ``diff`` (early fusion with ``DIFF_GAIN * (s_t+1 - s_t)`` as extra channels);
* ``bc``: a ``NatureCNN`` policy on the teacher's (frame stack, true action) pairs
  (``--trajectories`` episodes), scored by its return on ``--episodes`` held-out episodes
  (seeds from :data:`sail_sb3.evaluation.EVAL_SEED`), and its action accuracy on held-out
  teacher pairs; design ``diff``: the same over the frames and ``DIFF_GAIN`` times the
  differences of consecutive frames (the velocities made explicit); design ``state``: an MLP
  on the hidden state of the same episodes, the same cloning without the perception.

Each at the learning rates of ``--lrs`` and the env settings of ``--settings`` (``size`` and
``frame_skip`` of ``PixelCartPole-v1``, passed to ``gym.make``). Results go to
``results/pixel_probe.jsonl`` (one record per probe, with versions and CPU) and a table to
``results/pixel_probe.md``::

    OMP_NUM_THREADS=1 python -m benchmarks.pixel_probe --probes idm,bc --lrs 5e-3,3e-4
"""

from __future__ import annotations

import argparse
import functools
import json
import time
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import torch as th
from stable_baselines3.common.torch_layers import NatureCNN
from torch import nn

from benchmarks.records import append_record, load_records

RESULTS = Path(__file__).resolve().parent / "results"
ENV_ID = "PixelCartPole-v1"


class CropRender(gym.Wrapper):
    """Renders only rows ``rows[0]:rows[1]`` of the wrapped env's ``rgb_array`` frame."""

    def __init__(self, env: gym.Env, rows: tuple[int, int]):
        super().__init__(env)
        self.rows = (int(rows[0]), int(rows[1]))

    def render(self) -> Any:
        frame = self.env.render()
        return None if frame is None else np.ascontiguousarray(frame[self.rows[0] : self.rows[1]])


def make_env(setting: dict[str, Any]) -> gym.Env:
    """``PixelCartPole-v1`` made with ``setting``; a ``"crop"`` entry ``[r0, r1]`` builds the
    same env (a ``PixelObservation`` of ``CartPole-v1``) on rows ``r0:r1`` of the 600x400
    render, before the resize to ``"size"``."""
    import sail_sb3  # noqa: F401  registers the pixel envs
    from sail_sb3.envs.pixels import (
        DEFAULT_FRAME_SKIP,
        DEFAULT_SIZE,
        FrameProcessing,
        PixelObservation,
    )

    setting = dict(setting)
    crop = setting.pop("crop", None)
    if crop is None:
        return gym.make(ENV_ID, **setting)
    frames = FrameProcessing(
        size=tuple(setting.pop("size", DEFAULT_SIZE)),
        grayscale=setting.pop("grayscale", True),
        n_stack=setting.pop("n_stack", 4),
    )
    frame_skip = setting.pop("frame_skip", DEFAULT_FRAME_SKIP[ENV_ID])
    if setting:
        raise ValueError(f"unknown settings with crop: {sorted(setting)}")
    env = CropRender(gym.make("CartPole-v1", render_mode="rgb_array"), crop)
    return PixelObservation(env, frames, frame_skip=frame_skip)


def _chw(obs: np.ndarray) -> np.ndarray:
    """Channel-last uint8 frames ``(N, H, W, C)`` to channel-first, as ``VecTransposeImage``."""
    return np.ascontiguousarray(np.moveaxis(obs, -1, 1))


def random_transitions(setting: dict[str, Any], n: int, seed: int) -> dict[str, np.ndarray]:
    """``n`` transitions of a uniform random policy, episodes from ``reset(seed=seed + i)``."""
    env = make_env(setting)
    env.action_space.seed(seed)
    obs_l, act_l, next_l = [], [], []
    episode = 0
    obs, _ = env.reset(seed=seed)
    while len(act_l) < n:
        action = int(env.action_space.sample())
        next_obs, _, terminated, truncated, _ = env.step(action)
        obs_l.append(obs)
        act_l.append(action)
        next_l.append(next_obs)
        obs = next_obs
        if terminated or truncated:
            episode += 1
            obs, _ = env.reset(seed=seed + episode)
    env.close()
    return {
        "obs": _chw(np.stack(obs_l)),
        "acts": np.asarray(act_l, dtype=np.int64),
        "next_obs": _chw(np.stack(next_l)),
    }


def teacher_pairs(setting: dict[str, Any], n_episodes: int, seed: int) -> dict[str, np.ndarray]:
    """The scripted teacher's (frame stack, hidden state, action) triples over ``n_episodes``
    episodes from ``reset(seed=seed + i)``; ``"obs"`` channel-first."""
    from sail_sb3.envs.pixels import find_pixel_wrapper
    from sail_sb3.teachers import load_teacher

    env = make_env(setting)
    teacher = load_teacher(ENV_ID).bind_env(env)
    pixels = find_pixel_wrapper(env)
    obs_l, state_l, act_l = [], [], []
    for i in range(n_episodes):
        obs, _ = env.reset(seed=seed + i)
        done = False
        while not done:
            action = int(np.asarray(teacher.predict(obs, deterministic=True)[0]))
            obs_l.append(obs)
            state_l.append(np.asarray(pixels.last_state, dtype=np.float32))
            act_l.append(action)
            obs, _, terminated, truncated, _ = env.step(action)
            done = terminated or truncated
    env.close()
    return {
        "obs": _chw(np.stack(obs_l)),
        "states": np.stack(state_l),
        "acts": np.asarray(act_l, dtype=np.int64),
    }


class EarlyFusionIDM(nn.Module):
    """M over ``s_t`` and ``s_t+1`` stacked along the channels: one ``NatureCNN``, then logits."""

    def __init__(self, space: gym.spaces.Box, n_actions: int, features_dim: int = 128):
        super().__init__()
        c, h, w = space.shape
        fused = gym.spaces.Box(0, 255, (2 * c, h, w), dtype=np.uint8)
        self.cnn = NatureCNN(fused, features_dim=features_dim, normalized_image=False)
        self.head = nn.Sequential(nn.Linear(features_dim, 64), nn.ReLU(), nn.Linear(64, n_actions))

    def forward(self, obs: th.Tensor, next_obs: th.Tensor) -> th.Tensor:
        x = th.cat([obs, next_obs], dim=1).float() / 255.0
        return self.head(self.cnn(x))


#: Gain on the frame differences of the ``diff`` designs: the action's trace in a 64x64 frame
#: is a few edge pixels changing by a fraction of the grey range (``sail_sb3.envs.pixels``).
DIFF_GAIN = 4.0

#: Keypoints per frame of the ``keypoints`` designs (channels of the last convolution).
KEYPOINTS = 8


def _diff_cnn(n_channels: int, h: int, w: int, features_dim: int) -> NatureCNN:
    """A ``NatureCNN`` over ``n_channels`` float channels in [-DIFF_GAIN, DIFF_GAIN]."""
    space = gym.spaces.Box(-DIFF_GAIN, DIFF_GAIN, (n_channels, h, w), dtype=np.float32)
    return NatureCNN(space, features_dim=features_dim, normalized_image=True)


class DiffIDM(nn.Module):
    """Early fusion with the difference made explicit: one ``NatureCNN`` over ``s_t``,
    ``s_t+1`` and ``DIFF_GAIN * (s_t+1 - s_t)``, so the pixels the action moved stand out."""

    def __init__(self, space: gym.spaces.Box, n_actions: int, features_dim: int = 128):
        super().__init__()
        c, h, w = space.shape
        self.cnn = _diff_cnn(3 * c, h, w, features_dim)
        self.head = nn.Sequential(nn.Linear(features_dim, 64), nn.ReLU(), nn.Linear(64, n_actions))

    def forward(self, obs: th.Tensor, next_obs: th.Tensor) -> th.Tensor:
        x, y = obs.float() / 255.0, next_obs.float() / 255.0
        return self.head(self.cnn(th.cat([x, y, DIFF_GAIN * (y - x)], dim=1)))


class SiameseIDM(nn.Module):
    """The library's image M: :class:`InverseDynamicsModel` with a shared ``NatureCNN``."""

    def __init__(self, space: gym.spaces.Box, n_actions: int, features_dim: int = 128):
        super().__init__()
        from sail_sb3.common.networks import InverseDynamicsModel

        self.m = InverseDynamicsModel(
            features_dim, n_actions, encoder=NatureCNN(space, features_dim=features_dim)
        )

    def forward(self, obs: th.Tensor, next_obs: th.Tensor) -> th.Tensor:
        return self.m(obs, next_obs)


class StatePolicyNet(nn.Module):
    """An MLP policy on CartPole's hidden state (4 numbers): BC without the perception."""

    def __init__(self, n_actions: int):
        super().__init__()
        self.net = nn.Sequential(
            nn.Linear(4, 64), nn.ReLU(), nn.Linear(64, 64), nn.ReLU(), nn.Linear(64, n_actions)
        )

    def forward(self, obs: th.Tensor) -> th.Tensor:
        return self.net(obs.float())


class CnnPolicyNet(nn.Module):
    """A ``NatureCNN`` policy head for BC: logits over the actions."""

    def __init__(self, space: gym.spaces.Box, n_actions: int):
        super().__init__()
        self.cnn = NatureCNN(space, features_dim=512)
        self.head = nn.Linear(512, n_actions)

    def forward(self, obs: th.Tensor) -> th.Tensor:
        return self.head(self.cnn(obs.float() / 255.0))


class DiffPolicyNet(nn.Module):
    """A ``NatureCNN`` policy on a grayscale frame stack and ``DIFF_GAIN`` times the
    differences of its consecutive frames: the velocities the teacher acts on, made explicit."""

    def __init__(self, space: gym.spaces.Box, n_actions: int):
        super().__init__()
        c, h, w = space.shape
        self.cnn = _diff_cnn(2 * c - 1, h, w, 512)
        self.head = nn.Linear(512, n_actions)

    def forward(self, obs: th.Tensor) -> th.Tensor:
        x = obs.float() / 255.0
        return self.head(self.cnn(th.cat([x, DIFF_GAIN * (x[:, 1:] - x[:, :-1])], dim=1)))


class SpatialSoftmaxEncoder(nn.Module):
    """Keypoints per frame: a small CNN (stride 2, 8 channels: ~3x ``NatureCNN``'s cost) over
    each frame of the stack on its own (shared weights), then a spatial soft-argmax per channel
    (Levine et al., 2016, "End-to-End Training of Deep Visuomotor Policies"): each channel
    becomes the expected ``(x, y)`` of its activation, a position finer than a pixel, where
    ``NatureCNN``'s stride-4 8x8 first layer blurs the cart's and the pole's few pixels.
    Output: ``n_frames x keypoints x 2`` coordinates in [-1, 1], frame by frame, so the MLP
    after it sees velocities as differences.
    With ``standardise`` (designs ``kp-std``) the frames are inverted (CartPole draws dark
    shapes on white) and each map is standardised over its positions before a learnt inverse
    temperature; without it (designs ``keypoints``) the maps of a fresh network are flat, its
    keypoints sit at the centre whatever the frame and the fit stays at chance.
    """

    def __init__(self, n_frames: int, keypoints: int = KEYPOINTS, *, standardise: bool = False):
        super().__init__()
        self.standardise = standardise
        self.convs = nn.Sequential(
            nn.Conv2d(1, 8, 5, stride=2, padding=2),
            nn.ReLU(),
            nn.Conv2d(8, 8, 3, padding=1),
            nn.ReLU(),
            nn.Conv2d(8, keypoints, 3, padding=1),
        )
        self.temperature = nn.Parameter(th.ones(()))  # a learnt inverse temperature
        self.features_dim = n_frames * keypoints * 2

    def forward(self, frames: th.Tensor) -> th.Tensor:
        n, c, h, w = frames.shape
        x = frames.float().reshape(n * c, 1, h, w) / 255.0
        if not self.standardise:
            return spatial_soft_argmax(self.convs(x)).reshape(n, -1)
        # CartPole renders dark shapes on white: invert, so the shapes are what the maps see
        maps = self.convs(1.0 - x)
        # each map standardised over its positions (at initialisation the convolutions' outputs
        # vary by ~1% over a frame, and their softmax is flat: every keypoint at the centre)
        mean = maps.mean(dim=(2, 3), keepdim=True)
        std = maps.std(dim=(2, 3), keepdim=True)
        return spatial_soft_argmax(self.temperature * (maps - mean) / (std + 1e-6)).reshape(n, -1)


def spatial_soft_argmax(maps: th.Tensor) -> th.Tensor:
    """``(N, K, H, W)`` feature maps to ``(N, K, 2)``: per channel, the ``(x, y)`` expectation
    of the softmax over its ``H x W`` positions, on a grid from -1 to 1 (left/top to
    right/bottom)."""
    n, k, h, w = maps.shape
    attention = th.softmax(maps.reshape(n, k, h * w), dim=-1).reshape(n, k, h, w)
    xs = th.linspace(-1.0, 1.0, w, device=maps.device)
    ys = th.linspace(-1.0, 1.0, h, device=maps.device)
    x = (attention.sum(dim=2) * xs).sum(dim=-1)
    y = (attention.sum(dim=3) * ys).sum(dim=-1)
    return th.stack([x, y], dim=-1)


def _mlp(n_in: int, n_out: int) -> nn.Sequential:
    return nn.Sequential(
        nn.Linear(n_in, 256), nn.ReLU(), nn.Linear(256, 256), nn.ReLU(), nn.Linear(256, n_out)
    )


class KeypointPolicyNet(nn.Module):
    """BC over :class:`SpatialSoftmaxEncoder`'s keypoints of each frame of the stack."""

    def __init__(self, space: gym.spaces.Box, n_actions: int, *, standardise: bool = False):
        super().__init__()
        self.encoder = SpatialSoftmaxEncoder(space.shape[0], standardise=standardise)
        self.head = _mlp(self.encoder.features_dim, n_actions)

    def forward(self, obs: th.Tensor) -> th.Tensor:
        return self.head(self.encoder(obs))


class KeypointIDM(nn.Module):
    """M over the keypoints of ``s_t`` and ``s_t+1`` (one shared encoder, an MLP on both)."""

    def __init__(self, space: gym.spaces.Box, n_actions: int, *, standardise: bool = False):
        super().__init__()
        self.encoder = SpatialSoftmaxEncoder(space.shape[0], standardise=standardise)
        self.head = _mlp(2 * self.encoder.features_dim, n_actions)

    def forward(self, obs: th.Tensor, next_obs: th.Tensor) -> th.Tensor:
        return self.head(th.cat([self.encoder(obs), self.encoder(next_obs)], dim=-1))


def _fit(
    model: nn.Module,
    inputs: list[np.ndarray],
    targets: np.ndarray,
    *,
    steps: int,
    lr: float,
    batch_size: int,
    rng: np.random.Generator,
) -> float:
    """Adam on cross-entropy; returns the last 100 steps' mean loss."""
    opt = th.optim.Adam(model.parameters(), lr=lr)
    losses = []
    for _ in range(steps):
        idx = rng.integers(len(targets), size=batch_size)
        logits = model(*(th.as_tensor(x[idx]) for x in inputs))
        loss = nn.functional.cross_entropy(logits, th.as_tensor(targets[idx]))
        opt.zero_grad()
        loss.backward()
        opt.step()
        losses.append(float(loss.detach()))
    return float(np.mean(losses[-100:]))


@th.no_grad()
def _accuracy(model: nn.Module, inputs: list[np.ndarray], targets: np.ndarray) -> float:
    model.eval()
    preds = []
    for start in range(0, len(targets), 256):
        batch = [th.as_tensor(x[start : start + 256]) for x in inputs]
        preds.append(model(*batch).argmax(-1).numpy())
    model.train()
    return float(np.mean(np.concatenate(preds) == targets))


@th.no_grad()
def _returns(
    policy: nn.Module, setting: dict[str, Any], n_episodes: int, *, on_state: bool = False
) -> list[float]:
    from sail_sb3.envs.pixels import find_pixel_wrapper
    from sail_sb3.evaluation import EVAL_SEED

    env = make_env(setting)
    pixels = find_pixel_wrapper(env)
    policy.eval()
    out = []
    for i in range(n_episodes):
        obs, _ = env.reset(seed=EVAL_SEED + i)
        done, total = False, 0.0
        while not done:
            if on_state:
                x = th.as_tensor(np.asarray(pixels.last_state, dtype=np.float32)[None])
            else:
                x = th.as_tensor(_chw(obs[None]))
            obs, reward, terminated, truncated, _ = env.step(int(policy(x).argmax(-1)[0]))
            total += float(reward)
            done = terminated or truncated
        out.append(total)
    env.close()
    policy.train()
    return out


def probe_idm(args: argparse.Namespace, setting: dict[str, Any], lr: float, design: str, seed: int):
    train = random_transitions(setting, args.random, seed=1000 * seed)
    test = random_transitions(setting, args.random // 5, seed=500_000 + 1000 * seed)
    space = make_env(setting).observation_space
    chw = gym.spaces.Box(0, 255, _chw(np.zeros((1, *space.shape), np.uint8)).shape[1:], np.uint8)
    th.manual_seed(seed)
    model = IDM_DESIGNS[design](chw, 2)
    t0 = time.perf_counter()
    loss = _fit(
        model,
        [train["obs"], train["next_obs"]],
        train["acts"],
        steps=args.steps,
        lr=lr,
        batch_size=args.batch_size,
        rng=np.random.default_rng(seed),
    )
    return {
        "train_loss": loss,
        "train_acc": _accuracy(model, [train["obs"], train["next_obs"]], train["acts"]),
        "test_acc": _accuracy(model, [test["obs"], test["next_obs"]], test["acts"]),
        "fit_s": time.perf_counter() - t0,
        "n_train": len(train["acts"]),
        "n_test": len(test["acts"]),
    }


IDM_DESIGNS: dict[str, Any] = {
    "early": EarlyFusionIDM,
    "siamese": SiameseIDM,
    "diff": DiffIDM,
    "keypoints": KeypointIDM,
    "kp-std": functools.partial(KeypointIDM, standardise=True),
}
BC_DESIGNS: dict[str, Any] = {
    "nature-cnn": CnnPolicyNet,
    "diff": DiffPolicyNet,
    "keypoints": KeypointPolicyNet,
    "kp-std": functools.partial(KeypointPolicyNet, standardise=True),
}


def probe_bc(args: argparse.Namespace, setting: dict[str, Any], lr: float, design: str, seed: int):
    train = teacher_pairs(setting, args.trajectories, seed=1000 * seed)
    test = teacher_pairs(setting, 5, seed=500_000 + 1000 * seed)
    chw = gym.spaces.Box(0, 255, train["obs"].shape[1:], np.uint8)
    th.manual_seed(seed)
    on_state = design == "state"
    policy = StatePolicyNet(2) if on_state else BC_DESIGNS[design](chw, 2)
    inputs = "states" if on_state else "obs"
    t0 = time.perf_counter()
    loss = _fit(
        policy,
        [train[inputs]],
        train["acts"],
        steps=args.steps,
        lr=lr,
        batch_size=args.batch_size,
        rng=np.random.default_rng(seed),
    )
    fit_s = time.perf_counter() - t0
    returns = _returns(policy, setting, args.episodes, on_state=on_state)
    return {
        "train_loss": loss,
        "train_acc": _accuracy(policy, [train[inputs]], train["acts"]),
        "test_acc": _accuracy(policy, [test[inputs]], test["acts"]),
        "return_mean": float(np.mean(returns)),
        "return_std": float(np.std(returns)),
        "fit_s": fit_s,
        "n_train": len(train["acts"]),
    }


def _versions() -> dict[str, str]:
    import stable_baselines3

    from sail_sb3.common.compat import cpu_model

    return {
        "gymnasium": gym.__version__,
        "stable_baselines3": stable_baselines3.__version__,
        "torch": th.__version__,
        "numpy": np.__version__,
        "cpu": cpu_model(),
    }


def write_table(records: list[dict[str, Any]], path: Path) -> None:
    rows = [
        "| probe | design | size | frame_skip | lr | seed | train acc | held-out acc | return "
        "(mean ± std) | fit s |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in records:
        ret = f"{r['return_mean']:.1f} ± {r['return_std']:.1f}" if "return_mean" in r else "-"
        rows.append(
            f"| {r['probe']} | {r['design']} | {r['setting'].get('size', [64, 64])} | "
            f"{r['setting'].get('frame_skip', 2)} | {r['lr']:g} | {r['seed']} | "
            f"{r['train_acc']:.3f} | {r['test_acc']:.3f} | {ret} | {r['fit_s']:.0f} |"
        )
    path.write_text(
        "# PixelCartPole-v1: what the frames allow (`python -m benchmarks.pixel_probe`)\n\n"
        "`idm`: inverse model on random transitions, held-out accuracy on random transitions "
        "of other seeds (chance 0.5). `bc`: a policy (the design column: `nature-cnn`, `diff`, "
        "`keypoints` / `kp-std`, or `state`, an MLP on the hidden state) cloning the scripted "
        "teacher's true actions; return on held-out episodes (teacher 500, random ~19; the "
        "env's reward is summed over the repeated steps). Versions and CPU per record in "
        "`pixel_probe.jsonl`.\n\n" + "\n".join(rows) + "\n"
    )


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(prog="python -m benchmarks.pixel_probe", description=__doc__)
    p.add_argument("--probes", default="idm,bc", help="comma-separated: idm, bc")
    p.add_argument(
        "--designs",
        default="siamese,early",
        help="idm designs: siamese, early, diff, keypoints, kp-std",
    )
    p.add_argument(
        "--bc-designs",
        default="nature-cnn",
        help="bc policies: nature-cnn (on the frames), diff (frames and their differences), "
        "keypoints / kp-std (a spatial soft-argmax per frame), state (an MLP on the hidden state)",
    )
    p.add_argument("--lrs", default="5e-3,3e-4", help="comma-separated Adam learning rates")
    p.add_argument(
        "--settings",
        default='[{"frame_skip": 2}]',
        help='JSON list of gym.make kwargs of PixelCartPole-v1, e.g. [{"frame_skip": 4}]',
    )
    p.add_argument("--seeds", default="0", help="comma-separated seeds")
    p.add_argument("--steps", type=int, default=3000, help="gradient steps per fit")
    p.add_argument("--batch-size", type=int, default=64)
    p.add_argument("--random", type=int, default=10_000, help="random transitions for M")
    p.add_argument("--trajectories", type=int, default=25, help="teacher episodes for BC")
    p.add_argument("--episodes", type=int, default=20, help="held-out episodes for BC's return")
    p.add_argument("--out", type=Path, default=RESULTS / "pixel_probe.jsonl")
    args = p.parse_args(argv)
    th.set_num_threads(1)
    settings = json.loads(args.settings)
    versions = _versions()
    done = {_key(r) for r in load_records(args.out)}
    for setting in settings:
        for probe in args.probes.split(","):
            designs = args.designs.split(",") if probe == "idm" else args.bc_designs.split(",")
            for design in designs:
                for lr in (float(x) for x in args.lrs.split(",")):
                    for seed in (int(s) for s in args.seeds.split(",")):
                        record = {
                            "probe": probe,
                            "design": design,
                            "setting": setting,
                            "lr": lr,
                            "seed": seed,
                            "steps": args.steps,
                            "batch_size": args.batch_size,
                            "data": args.random if probe == "idm" else args.trajectories,
                        }
                        if _key(record) in done:  # resumable: a probe run once is not rerun
                            continue
                        fn = probe_idm if probe == "idm" else probe_bc
                        record |= fn(args, setting, lr, design, seed)
                        record["versions"] = versions
                        print(json.dumps(record), flush=True)
                        append_record(args.out, record)
    write_table(load_records(args.out), args.out.with_suffix(".md"))


def _key(record: dict[str, Any]) -> str:
    """What makes two probes the same run (records from before ``data`` was recorded: the
    defaults, 10,000 random transitions and 25 teacher episodes)."""
    default = 10_000 if record["probe"] == "idm" else 25
    fields = ("probe", "design", "setting", "lr", "seed", "steps", "batch_size")
    return json.dumps([record[f] for f in fields] + [record.get("data", default)])


if __name__ == "__main__":
    main()
