"""Teachers (experts) for the paper's environments and for continuous-action ones.

Two kinds of teacher are available:

* **scripted**: hand-written controllers (:class:`ScriptedTeacher`), deterministic and
  instantaneous to build. Only controllers that reach their environment's band
  (:data:`TEACHER_BANDS`) on 100 held-out evaluation episodes are shipped. The discrete ones
  (CartPole, MountainCar, Acrobot, LunarLander) return integer actions; those of the
  continuous (``Box``) environments (Pendulum, MountainCarContinuous, LunarLanderContinuous,
  and MuJoCo's InvertedPendulum with the ``mujoco`` extra) return ``float32`` arrays of the
  action space's shape.
* **trained**: Stable-Baselines3 agents trained with rl-zoo3's published hyper-parameters
  (:data:`TEACHER_CONFIGS`, :func:`train_teacher`; PPO, DQN or SAC). Trained zips are looked
  up in the cache directory (:func:`teacher_cache_dir`) and then among the teachers shipped
  with the package (``sail_sb3/data/teachers``, package data: in the wheel too), and loaded
  with the class of their own algorithm (:func:`teacher_algorithm`). A trained teacher ships
  when it reached its band, or, for the envs of :data:`BELOW_BAND_FLOORS` (Hopper), a lower
  floor: :func:`load_teacher` then warns that it is below the band
  (:func:`shipped_below_band_teachers`).

Saved zips load on both supported stacks (gymnasium 0.29 / SB3 2.2 and gymnasium 1.x / SB3
2.9) whichever stack saved them: :func:`load_sb3_teacher` replaces every pickled object that
differs between the stacks (schedules, spaces, action noise, rollout bookkeeping) with fresh
ones.

Modules: :mod:`~sail_sb3.teachers.scripted` (the controllers),
:mod:`~sail_sb3.teachers.recipes` (bands and training recipes),
:mod:`~sail_sb3.teachers.trained` (finding, training and loading SB3 zips); this module picks
between them (:func:`load_teacher`).
"""

from __future__ import annotations

import os
import warnings
from typing import Any, Literal

from sail_sb3.common.compat import canonical_env_name, resolve_env_id
from sail_sb3.common.zoo import LinearSchedule
from sail_sb3.envs.pixels import PIXEL_STATE_ENVS, StateTeacher
from sail_sb3.teachers.recipes import (
    BELOW_BAND_FLOORS,
    TEACHER_BANDS,
    TEACHER_CONFIGS,
    TeacherConfig,
    ships_below_band,
)
from sail_sb3.teachers.scripted import (
    _SCRIPTED,
    MINIGRID_PREFIX,
    ScriptedTeacher,
    available_scripted_teachers,
    scripted_teacher,
)
from sail_sb3.teachers.trained import (
    OBS_NORMALIZATION_SUFFIX,
    SB3_ALGOS,
    SHIPPED_TEACHER_DIR,
    TEACHER_DIR_ENV_VAR,
    ObsNormalization,
    ObsNormalizedTeacher,
    _trained_candidates,
    committed_teacher_dir,
    load_sb3_teacher,
    obs_normalization_path,
    shipped_below_band_teachers,
    shipped_trained_teachers,
    teacher_algorithm,
    teacher_cache_dir,
    teacher_path,
    train_teacher,
    zip_algorithms,
)

__all__ = [
    "BELOW_BAND_FLOORS",
    "OBS_NORMALIZATION_SUFFIX",
    "SB3_ALGOS",
    "SHIPPED_TEACHER_DIR",
    "TEACHER_BANDS",
    "TEACHER_CONFIGS",
    "TEACHER_DIR_ENV_VAR",
    "LinearSchedule",
    "ObsNormalization",
    "ObsNormalizedTeacher",
    "ScriptedTeacher",
    "TeacherConfig",
    "auto_teacher_kind",
    "available_scripted_teachers",
    "committed_teacher_dir",
    "load_sb3_teacher",
    "load_teacher",
    "obs_normalization_path",
    "scripted_teacher",
    "shipped_below_band_teachers",
    "shipped_trained_teachers",
    "ships_below_band",
    "teacher_algorithm",
    "teacher_cache_dir",
    "teacher_path",
    "train_teacher",
    "zip_algorithms",
]


def auto_teacher_kind(
    env_id: str, cache_dir: str | os.PathLike[str] | None = None
) -> Literal["trained", "scripted"]:
    """The kind ``load_teacher(env_id, kind="auto")`` returns: trained if a zip is found.

    Args:
        env_id: environment id or bare name.
        cache_dir: cache directory (see :func:`teacher_cache_dir`).

    Returns:
        ``"trained"`` when a trained teacher zip exists (cache, then committed), else
        ``"scripted"``.

    Raises:
        FileNotFoundError: when there is neither a trained zip nor a scripted teacher.
    """
    if env_id in PIXEL_STATE_ENVS or env_id.startswith(MINIGRID_PREFIX):
        return "scripted"  # see load_teacher
    name = canonical_env_name(resolve_env_id(env_id))
    if any(c.is_file() for c in _trained_candidates(name, cache_dir)):
        return "trained"
    if name in _SCRIPTED:
        return "scripted"
    how = (
        f": train one with `sail-sb3 teacher --env {name} --kind trained --train`"
        if name in TEACHER_CONFIGS
        else ""
    )
    raise FileNotFoundError(f"no trained or scripted teacher for {env_id!r}{how}")


def load_teacher(
    env_id: str,
    *,
    kind: Literal["auto", "trained", "scripted"] = "auto",
    cache_dir: str | os.PathLike[str] | None = None,
    train_if_missing: bool = False,
) -> Any:
    """The teacher of ``env_id``: a trained SB3 model or a :class:`ScriptedTeacher`.

    Args:
        env_id: environment id or bare name.
        kind: ``"trained"`` looks for ``<canonical name>.zip`` in the cache directory, then
            among the teachers shipped with the package (``sail_sb3/data/teachers``);
            ``"scripted"`` returns :func:`scripted_teacher`; ``"auto"`` returns the trained
            teacher if found, else the scripted one with a warning (P is then measured against
            another teacher).
        cache_dir: cache directory (see :func:`teacher_cache_dir`).
        train_if_missing: with ``kind="trained"`` or ``"auto"``, train (and cache) the teacher
            when no zip is found instead of failing / falling back.

    Pixel env ids (``PixelCartPole-v1``, ``PixelMountainCar-v0``: the keys of
    :data:`sail_sb3.envs.pixels.PIXEL_STATE_ENVS`) get the teacher of the state env they render
    wrapped in an unbound :class:`~sail_sb3.envs.pixels.StateTeacher`, a privileged teacher
    acting on the env's hidden state: :func:`sail_sb3.demos.collect_trajectories` binds it to
    the env it rolls out (it cannot act on an env it is not bound to, so it cannot be passed
    to :func:`sail_sb3.evaluation.evaluate`). For them ``"auto"`` means ``"scripted"``: the
    trained teachers act every step, and lose at the pixel envs' action repeat (the shipped
    CartPole PPO: 486 mean return at ``frame_skip=2``, 85 at 4, where the scripted one scores
    500; see :mod:`sail_sb3.envs.pixels`); ``"trained"`` still gives the state env's trained
    teacher.

    ``PixelMiniGrid-*`` ids get the shortest-path teacher, unbound
    (:class:`~sail_sb3.envs.minigrid.UnboundMiniGridTeacher`), bound the same way.

    Returns:
        Something with SB3's ``predict``: an SB3 model, a :class:`ScriptedTeacher`, or for a
        pixel env id an unbound :class:`~sail_sb3.envs.pixels.StateTeacher` /
        :class:`~sail_sb3.envs.minigrid.UnboundMiniGridTeacher`.

    Raises:
        ValueError: on an unknown ``kind``, or ``kind="scripted"`` without a scripted teacher.
        FileNotFoundError: with ``kind="trained"`` (or ``"auto"`` without a scripted teacher)
            when no zip is found and ``train_if_missing`` is false; the message names the
            paths searched and the command that trains the teacher.
    """
    if kind not in ("auto", "trained", "scripted"):
        raise ValueError(f"kind must be 'auto', 'trained' or 'scripted', got {kind!r}")
    if env_id.startswith(MINIGRID_PREFIX):
        if kind == "trained":
            raise ValueError(f"no trained teacher for {env_id!r}: use kind='scripted'")
        from sail_sb3.envs.minigrid import UnboundMiniGridTeacher

        return UnboundMiniGridTeacher()
    if env_id in PIXEL_STATE_ENVS:
        state_env = PIXEL_STATE_ENVS[env_id]
        inner_kind: Literal["trained", "scripted"] = "trained" if kind == "trained" else "scripted"
        inner = load_teacher(
            state_env, kind=inner_kind, cache_dir=cache_dir, train_if_missing=train_if_missing
        )
        described = f"scripted ({inner.name})" if isinstance(inner, ScriptedTeacher) else "trained"
        return StateTeacher(inner, name=f"{state_env} {described}, on the hidden state")
    if kind == "scripted":
        return scripted_teacher(env_id)
    name = canonical_env_name(resolve_env_id(env_id))
    candidates = _trained_candidates(name, cache_dir)
    for candidate in candidates:
        if candidate.is_file():
            shipped = candidate.parent.resolve() == SHIPPED_TEACHER_DIR.resolve()
            below = shipped_below_band_teachers() if shipped else {}
            if name in below:
                warnings.warn(
                    f"the shipped {name} teacher is below its band: mean return "
                    f"{below[name]:,.0f} on the held-out episodes against the band "
                    f"{TEACHER_BANDS[name]:,.0f} (rl-zoo3's agents); P is measured against this "
                    "teacher (benchmarks/teachers/README.md)",
                    UserWarning,
                    stacklevel=2,
                )
            return load_sb3_teacher(candidate, env_id)
    if train_if_missing and name in TEACHER_CONFIGS:
        return train_teacher(env_id, cache_dir=cache_dir)
    if kind == "auto" and name in _SCRIPTED:
        if name in shipped_trained_teachers():  # one should be here: say what happens instead
            warnings.warn(
                f"no trained teacher for {env_id!r} (searched: "
                f"{', '.join(str(c) for c in candidates)}): using the scripted one. Pass "
                "kind='scripted' to ask for it, or train one with `sail-sb3 teacher --env "
                f"{name} --kind trained --train`",
                UserWarning,
                stacklevel=2,
            )
        return scripted_teacher(env_id)
    searched = ", ".join(str(c) for c in candidates)
    how = (
        f"train one with `sail-sb3 teacher --env {name} --kind trained --train` (or "
        f"load_teacher({name!r}, train_if_missing=True))"
        if name in TEACHER_CONFIGS
        else "no training recipe ships for it: pass kind='scripted' if there is a scripted one"
    )
    raise FileNotFoundError(f"no trained teacher for {env_id!r}; searched: {searched}; {how}")
