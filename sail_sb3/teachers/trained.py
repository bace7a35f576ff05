"""Trained teachers: Stable-Baselines3 zips, where they are found, how they are trained and
loaded on either supported stack.

Trained zips are looked up in the cache directory (:func:`teacher_cache_dir`) and then among
the teachers shipped with the package (``sail_sb3/data/teachers``, package data: in the wheel
too), and loaded with the class of their own algorithm (:func:`teacher_algorithm`). Saved zips
load on both supported stacks (gymnasium 0.29 / SB3 2.2 and gymnasium 1.x / SB3 2.9) whichever
stack saved them: :func:`load_sb3_teacher` replaces every pickled object that differs between
the stacks (schedules, spaces, action noise, rollout bookkeeping) with fresh ones.
"""

from __future__ import annotations

import dataclasses
import json
import os
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from sail_sb3.common.compat import canonical_env_name, make_env, resolve_env_id
from sail_sb3.teachers.recipes import TEACHER_CONFIGS, TeacherConfig

__all__ = [
    "OBS_NORMALIZATION_SUFFIX",
    "SB3_ALGOS",
    "SHIPPED_TEACHER_DIR",
    "TEACHER_DIR_ENV_VAR",
    "committed_teacher_dir",
    "ObsNormalization",
    "ObsNormalizedTeacher",
    "load_sb3_teacher",
    "obs_normalization_path",
    "shipped_below_band_teachers",
    "shipped_trained_teachers",
    "teacher_algorithm",
    "teacher_cache_dir",
    "teacher_path",
    "train_teacher",
    "zip_algorithms",
]

#: Environment variable naming the directory of trained teachers.
TEACHER_DIR_ENV_VAR = "SAIL_SB3_TEACHER_DIR"


def _constant(value: float) -> Callable[[float], float]:
    """A constant schedule (used when loading: the saved schedules are never unpickled)."""

    def schedule(_: float) -> float:
        return value

    return schedule


#: Suffix of the file beside a teacher zip holding its observation statistics.
OBS_NORMALIZATION_SUFFIX = ".obs_norm.json"


def obs_normalization_path(zip_path: str | os.PathLike[str]) -> Path:
    """The observation-statistics file of a teacher zip: ``<name>.obs_norm.json`` beside it."""
    path = Path(zip_path)
    return path.with_name(path.stem + OBS_NORMALIZATION_SUFFIX)


@dataclasses.dataclass(frozen=True)
class ObsNormalization:
    """The observation statistics of SB3's ``VecNormalize``, as plain numbers.

    Saved as JSON (not the pickled ``VecNormalize``), so a teacher trained on one stack acts
    the same on the other. :meth:`normalize` is ``VecNormalize.normalize_obs``:
    ``clip((obs - mean) / sqrt(var + epsilon), -clip_obs, clip_obs)``.

    Attributes:
        mean: running mean of the training observations, the observation's shape.
        var: running variance, same shape.
        clip_obs: bound of the normalised observation.
        epsilon: added to the variance.
    """

    mean: np.ndarray
    var: np.ndarray
    clip_obs: float
    epsilon: float

    def __post_init__(self) -> None:
        mean = np.asarray(self.mean, dtype=np.float64)
        var = np.asarray(self.var, dtype=np.float64)
        if mean.shape != var.shape:
            raise ValueError(f"mean shape {mean.shape} != var shape {var.shape}")
        if not (np.all(np.isfinite(mean)) and np.all(np.isfinite(var)) and np.all(var >= 0)):
            raise ValueError("observation statistics must be finite, with a variance >= 0")
        if not self.clip_obs > 0 or not self.epsilon > 0:
            raise ValueError(
                f"clip_obs and epsilon must be > 0, got {self.clip_obs} and {self.epsilon}"
            )
        object.__setattr__(self, "mean", mean)
        object.__setattr__(self, "var", var)

    @classmethod
    def from_vec_normalize(cls, venv: Any) -> ObsNormalization:
        """The statistics of a ``VecNormalize`` (its ``obs_rms``, ``clip_obs``, ``epsilon``)."""
        return cls(
            mean=np.array(venv.obs_rms.mean),
            var=np.array(venv.obs_rms.var),
            clip_obs=float(venv.clip_obs),
            epsilon=float(venv.epsilon),
        )

    def normalize(self, obs: np.ndarray) -> np.ndarray:
        """Normalise one observation or a batch (``float32``, as ``VecNormalize`` returns)."""
        obs = np.asarray(obs, dtype=np.float64)
        if obs.shape[-self.mean.ndim :] != self.mean.shape:
            raise ValueError(
                f"observation of shape {obs.shape} does not end with the statistics' shape "
                f"{self.mean.shape}"
            )
        out = (obs - self.mean) / np.sqrt(self.var + self.epsilon)
        return np.clip(out, -self.clip_obs, self.clip_obs).astype(np.float32)

    def save(self, path: str | os.PathLike[str]) -> None:
        """Write the statistics as JSON."""
        data = {
            "mean": self.mean.tolist(),
            "var": self.var.tolist(),
            "clip_obs": self.clip_obs,
            "epsilon": self.epsilon,
        }
        Path(path).write_text(json.dumps(data, indent=1) + "\n", encoding="utf-8")

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> ObsNormalization:
        """Read statistics written by :meth:`save`.

        Raises:
            ValueError: if the file is not such JSON (the message names the file).
        """
        try:
            data = json.loads(Path(path).read_text(encoding="utf-8"))
            return cls(
                mean=np.asarray(data["mean"], dtype=np.float64),
                var=np.asarray(data["var"], dtype=np.float64),
                clip_obs=float(data["clip_obs"]),
                epsilon=float(data["epsilon"]),
            )
        except (ValueError, KeyError, TypeError) as exc:
            raise ValueError(f"{path} is not a teacher's observation statistics: {exc}") from exc


class ObsNormalizedTeacher:
    """A trained SB3 teacher that acts on raw observations, normalising them first.

    rl-zoo3's MuJoCo recipes train inside ``VecNormalize``: the policy only makes sense on
    normalised observations. This wrapper gives the environment's raw observations to the
    policy through the saved :class:`ObsNormalization`, so the teacher has the same
    ``predict`` interface as every other (collection, :func:`sail_sb3.evaluation.evaluate`,
    SB3's ``evaluate_policy``, imitation's rollouts).

    Args:
        model: the SB3 model trained on normalised observations.
        obs_normalization: the training statistics.

    Attributes:
        model: the wrapped model.
        obs_normalization: the statistics.
        observation_space: the model's observation space (raw observations).
        action_space: the model's action space.
    """

    def __init__(self, model: Any, obs_normalization: ObsNormalization) -> None:
        shape = tuple(model.observation_space.shape or ())
        if obs_normalization.mean.shape != shape:
            raise ValueError(
                f"observation statistics of shape {obs_normalization.mean.shape} for a model "
                f"whose observations have shape {shape}"
            )
        self.model = model
        self.obs_normalization = obs_normalization
        self.observation_space = model.observation_space
        self.action_space = model.action_space

    @property
    def policy(self) -> Any:
        """The wrapped model's policy (it expects normalised observations)."""
        return self.model.policy

    def predict(
        self,
        observation: np.ndarray,
        state: tuple[np.ndarray, ...] | None = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = False,
    ) -> tuple[np.ndarray, tuple[np.ndarray, ...] | None]:
        """SB3's ``predict`` on raw observations (one or a batch)."""
        obs = self.obs_normalization.normalize(observation)
        return self.model.predict(  # type: ignore[no-any-return]
            obs, state=state, episode_start=episode_start, deterministic=deterministic
        )

    def __call__(
        self,
        observations: np.ndarray,
        states: tuple[np.ndarray, ...] | None = None,
        episode_starts: np.ndarray | None = None,
    ) -> tuple[np.ndarray, tuple[np.ndarray, ...] | None]:
        """``imitation``'s policy-callable interface: greedy :meth:`predict`."""
        return self.predict(observations, states, episode_starts, deterministic=True)

    def __repr__(self) -> str:
        return f"ObsNormalizedTeacher({type(self.model).__name__})"


#: SB3 algorithm classes a teacher zip can be loaded with, by name.
SB3_ALGOS: tuple[str, ...] = ("A2C", "DDPG", "DQN", "PPO", "SAC", "TD3")

#: Module of the policy class each SB3 algorithm saves (``data["policy_class"]["__module__"]``
#: in its zip). A2C and PPO share ``common.policies``, DDPG uses TD3's policies: those zips
#: alone do not tell their algorithm apart.
_POLICY_MODULES: dict[str, str] = {
    "A2C": "stable_baselines3.common.policies",
    "PPO": "stable_baselines3.common.policies",
    "DQN": "stable_baselines3.dqn.policies",
    "SAC": "stable_baselines3.sac.policies",
    "TD3": "stable_baselines3.td3.policies",
    "DDPG": "stable_baselines3.td3.policies",
}


def _algo_class(algo: str) -> type[Any]:
    import stable_baselines3

    name = algo.upper()
    if name not in SB3_ALGOS:
        raise ValueError(f"unknown algorithm {algo!r}; expected one of {list(SB3_ALGOS)}")
    return getattr(stable_baselines3, name)  # type: ignore[no-any-return]


def _zip_policy_module(path: Path) -> str:
    """Module of the policy class recorded in an SB3 zip's ``data`` (``""`` if absent)."""
    import json
    import zipfile

    with zipfile.ZipFile(path) as archive:
        data = json.loads(archive.read("data").decode("utf-8"))
    return str(data.get("policy_class", {}).get("__module__", ""))


def zip_algorithms(path: str | os.PathLike[str]) -> list[str]:
    """The SB3 algorithms whose policy class matches the one recorded in a zip.

    Args:
        path: an SB3 zip.

    Returns:
        The matching names of :data:`SB3_ALGOS` (e.g. ``["SAC"]``, or ``["A2C", "PPO"]`` for
        an on-policy zip), empty when the policy class is not one of SB3's.
    """
    module = _zip_policy_module(Path(path))
    return [algo for algo in SB3_ALGOS if _POLICY_MODULES[algo] == module]


def teacher_algorithm(path: str | os.PathLike[str], env_id: str, algo: str | None = None) -> str:
    """The SB3 algorithm a teacher zip is loaded with.

    In order: ``algo`` when given; else the :data:`TEACHER_CONFIGS` recipe's ``algo`` when it
    matches the zip's policy class; else the only algorithm the zip's policy class belongs to;
    else ``"PPO"`` for an on-policy (A2C/PPO) zip without a recipe.

    Args:
        path: the zip.
        env_id: the environment the teacher acts in (selects the recipe).
        algo: explicit algorithm name (case-insensitive).

    Returns:
        One of :data:`SB3_ALGOS`.

    Raises:
        ValueError: if ``algo`` is unknown or contradicts the zip's policy class, or the zip's
            policy class is not one of SB3's and no ``algo`` is given.
    """
    candidates = zip_algorithms(path)
    if algo is not None:
        name = algo.upper()
        _algo_class(name)
        if candidates and name not in candidates:
            raise ValueError(
                f"{path} holds a {' / '.join(candidates)} policy, not {name}: pass the "
                "algorithm it was trained with"
            )
        return name
    canonical = canonical_env_name(resolve_env_id(env_id))
    recipe = TEACHER_CONFIGS.get(canonical)
    if recipe is not None and recipe.algo in candidates:
        return recipe.algo
    if len(candidates) == 1:
        return candidates[0]
    if "PPO" in candidates:
        return "PPO"
    if "TD3" in candidates:
        return "TD3"
    raise ValueError(
        f"cannot tell the SB3 algorithm of {path} (policy class from "
        f"{_zip_policy_module(Path(path))!r}): pass algo=one of {list(SB3_ALGOS)}"
    )


def _config(env_id: str) -> tuple[str, TeacherConfig]:
    name = canonical_env_name(resolve_env_id(env_id))
    if name not in TEACHER_CONFIGS:
        raise ValueError(
            f"no trained-teacher recipe for {env_id!r}; available: {sorted(TEACHER_CONFIGS)}"
        )
    return name, TEACHER_CONFIGS[name]


def teacher_cache_dir(cache_dir: str | os.PathLike[str] | None = None) -> Path:
    """Directory where trained teachers are saved and first looked up.

    Args:
        cache_dir: explicit directory; takes precedence over everything else.

    Returns:
        ``cache_dir`` if given, else the ``SAIL_SB3_TEACHER_DIR`` environment variable if set
        and non-empty, else ``~/.cache/sail_sb3/teachers``. The directory is not created.
    """
    if cache_dir is not None:
        return Path(cache_dir).expanduser()
    env = os.environ.get(TEACHER_DIR_ENV_VAR)
    if env:
        return Path(env).expanduser()
    return Path.home() / ".cache" / "sail_sb3" / "teachers"


#: The trained teachers shipped with the package (package data, in the wheel too).
SHIPPED_TEACHER_DIR = Path(__file__).resolve().parent.parent / "data" / "teachers"


def _shipped_entries() -> dict[str, dict[str, Any]]:
    """The ``trained`` entries of the shipped ``results.json`` that ship (those that reached
    their band, or a floor of :data:`~sail_sb3.teachers.recipes.BELOW_BAND_FLOORS`: their
    ``shipped`` field; older entries without it ship when they ``passed``)."""
    path = SHIPPED_TEACHER_DIR / "results.json"
    try:
        envs = json.loads(path.read_text(encoding="utf-8")).get("envs", {})
    except (OSError, ValueError):
        return {}
    shipped = {}
    for name, entry in envs.items():
        trained = entry.get("trained")
        if isinstance(trained, dict) and trained.get("shipped", trained.get("passed")):
            shipped[name] = trained
    return shipped


def shipped_trained_teachers() -> set[str]:
    """Canonical names of the envs whose trained teacher ships with the package (as the
    shipped ``results.json`` records: reached its band, or is shipped below it)."""
    return set(_shipped_entries())


def shipped_below_band_teachers() -> dict[str, float]:
    """The shipped trained teachers below their band: canonical name -> mean return on the
    held-out evaluation episodes (``results.json``)."""
    return {
        name: float(entry["mean_return"])
        for name, entry in _shipped_entries().items()
        if entry.get("below_band")
    }


def committed_teacher_dir() -> Path | None:
    """The directory of the trained teachers shipped with ``sail_sb3`` (``sail_sb3/data/teachers``).

    It is package data: an installed wheel has it as well as a checkout.

    Returns:
        :data:`SHIPPED_TEACHER_DIR`, or ``None`` if it is missing (a broken install).
    """
    return SHIPPED_TEACHER_DIR if SHIPPED_TEACHER_DIR.is_dir() else None


def teacher_path(env_id: str, cache_dir: str | os.PathLike[str] | None = None) -> Path:
    """Path of the trained teacher zip of ``env_id`` in the cache directory.

    Args:
        env_id: environment id or bare name.
        cache_dir: cache directory (see :func:`teacher_cache_dir`).

    Returns:
        ``<cache dir>/<canonical name>.zip``.
    """
    return teacher_cache_dir(cache_dir) / f"{canonical_env_name(resolve_env_id(env_id))}.zip"


def train_teacher(
    env_id: str,
    *,
    seed: int = 0,
    total_timesteps: int | None = None,
    cache_dir: str | os.PathLike[str] | None = None,
    verbose: int = 0,
    progress_bar: bool = False,
) -> Any:
    """Train the teacher of ``env_id`` with its :data:`TEACHER_CONFIGS` recipe and save it.

    Args:
        env_id: environment id or bare name.
        seed: seed of the algorithm and of the training environments (training seeds are far
            below :data:`sail_sb3.evaluation.EVAL_SEED`).
        total_timesteps: training steps; the recipe's ``n_timesteps`` when omitted. On-policy
            algorithms (PPO, A2C) round it up to whole rollouts of ``n_envs x n_steps``.
        cache_dir: where to save the zip (see :func:`teacher_cache_dir`).
        verbose: SB3 verbosity.
        progress_bar: show SB3's progress bar (needs ``tqdm`` and ``rich``).

    Returns:
        The trained Stable-Baselines3 model, saved to ``<cache dir>/<canonical name>.zip``.
        A recipe with ``normalize=True`` trains inside SB3's ``VecNormalize`` and saves the
        observation statistics beside the zip (:func:`obs_normalization_path`); it returns
        the model wrapped in :class:`ObsNormalizedTeacher`, as :func:`load_sb3_teacher` will.

    Raises:
        ValueError: if no recipe exists for ``env_id``.
    """
    from stable_baselines3.common.env_util import make_vec_env

    name, config = _config(env_id)
    algo_cls = _algo_class(config.algo)
    venv = make_vec_env(resolve_env_id(env_id), n_envs=config.n_envs, seed=seed)
    if config.normalize:
        from stable_baselines3.common.vec_env import VecNormalize

        # rl-zoo3's ``normalize: true``: observations and rewards, discounted like the agent.
        gamma = float(config.hyperparams.get("gamma", 0.99))
        venv = VecNormalize(venv, gamma=gamma)
    model = algo_cls("MlpPolicy", venv, seed=seed, verbose=verbose, **config.hyperparams)
    steps = config.n_timesteps if total_timesteps is None else int(total_timesteps)
    # On-policy algorithms collect whole rollouts of n_envs x n_steps: train for the budget
    # rounded up to them, so the progress bar ends at its own total (not 20,224 / 20,000).
    rollout = int(getattr(model, "n_steps", 0) or 0) * config.n_envs
    if rollout:
        steps = -(-steps // rollout) * rollout
    model.learn(total_timesteps=steps, progress_bar=progress_bar)
    path = teacher_path(name, cache_dir)
    path.parent.mkdir(parents=True, exist_ok=True)
    model.save(path)
    venv.close()
    if config.normalize:
        norm = ObsNormalization.from_vec_normalize(venv)
        norm.save(obs_normalization_path(path))
        return ObsNormalizedTeacher(model, norm)
    return model


def _load_custom_objects(env_id: str) -> dict[str, Any]:
    env = make_env(env_id)
    name = canonical_env_name(resolve_env_id(env_id))
    hyperparams = TEACHER_CONFIGS[name].hyperparams if name in TEACHER_CONFIGS else {}
    objects: dict[str, Any] = {
        "observation_space": env.observation_space,
        "action_space": env.action_space,
        # Schedules are rebuilt from the recipe (SB3's ``_setup_model`` derives
        # ``lr_schedule`` from ``learning_rate``), so no function pickled by another SB3
        # version is ever unpickled.
        "learning_rate": hyperparams.get("learning_rate", 1e-4),
        "lr_schedule": _constant(0.0),
        "clip_range": hyperparams.get("clip_range", 0.2),
        "clip_range_vf": None,
        "exploration_schedule": _constant(0.0),
        # Off-policy algorithms: the action noise (numpy arrays) is not needed to act, and
        # ``_setup_model`` picks SB3's own replay buffer class when it is None.
        "action_noise": None,
        "replay_buffer_class": None,
        # Rollout bookkeeping (numpy arrays, deques) may have been pickled by another numpy.
        "_last_obs": None,
        "_last_original_obs": None,
        "_last_episode_starts": None,
        "ep_info_buffer": None,
        "ep_success_buffer": None,
    }
    env.close()
    return objects


def load_sb3_teacher(
    path: str | os.PathLike[str],
    env_id: str,
    *,
    algo: str | None = None,
    device: str = "cpu",
) -> Any:
    """Load a Stable-Baselines3 teacher zip saved by either supported stack.

    The zip is loaded with the class of its algorithm (:func:`teacher_algorithm`: ``algo``,
    else the :data:`TEACHER_CONFIGS` recipe's, else the one the zip's policy class tells), so
    a SAC or TD3 zip loads as SAC or TD3. The pickled schedules are replaced by the recipe's
    ``learning_rate`` / ``clip_range`` (SB3 defaults for environments without a recipe), the
    spaces by those of a fresh environment, the action noise and replay-buffer class by
    SB3's defaults, and the rollout bookkeeping (last observation, episode-info buffers) is
    reset, as on a fresh model.

    Args:
        path: the zip file.
        env_id: the environment the teacher acts in (its spaces replace the pickled ones).
        algo: the SB3 algorithm name (``"PPO"``, ``"DQN"``, ``"SAC"``, ...); see
            :func:`teacher_algorithm` for the default.
        device: torch device of the loaded policy.

    A teacher trained on normalised observations (a recipe with ``normalize=True``) has its
    observation statistics in a file beside the zip (:func:`obs_normalization_path`): the
    model is then returned wrapped in :class:`ObsNormalizedTeacher`, which normalises the raw
    observations of the environment the way ``VecNormalize`` did in training.

    Returns:
        The loaded model, an instance of its algorithm's class, or an
        :class:`ObsNormalizedTeacher` around it.

    Raises:
        FileNotFoundError: if ``path`` does not exist.
        ValueError: if ``algo`` contradicts the zip or the algorithm cannot be told.
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"no teacher zip at {path}")
    algo_cls = _algo_class(teacher_algorithm(path, env_id, algo))
    with warnings.catch_warnings():
        # SB3 >= 2.4 loading a DQN saved by SB3 < 2.4 truncates the optimizer state (which
        # also covered the target network) and says so; harmless for a teacher.
        warnings.filterwarnings("ignore", message="You are probably loading a DQN model")
        model = algo_cls.load(path, device=device, custom_objects=_load_custom_objects(env_id))
    norm_path = obs_normalization_path(path)
    if norm_path.is_file():
        return ObsNormalizedTeacher(model, ObsNormalization.load(norm_path))
    return model


def _trained_candidates(name: str, cache_dir: str | os.PathLike[str] | None) -> list[Path]:
    """Where a trained teacher zip of ``name`` is looked for, in order."""
    candidates = [teacher_path(name, cache_dir)]
    committed = committed_teacher_dir()
    if committed is not None:
        candidates.append(committed / f"{name}.zip")
    return candidates
