"""One place for what differs between the supported dependency stacks.

``sail_sb3`` runs on two stacks:

* **compat**: gymnasium 0.29, Stable-Baselines3 2.2, numpy < 2 (what ``imitation`` 1.0.1 pins);
* **latest**: gymnasium 1.x, Stable-Baselines3 2.9, numpy 2.

Environment ids whose version differs between them (LunarLander and LunarLanderContinuous
are ``v2`` on gymnasium 0.29 and ``v3`` on 1.x; InvertedPendulum, Hopper and HalfCheetah are
``v4`` on 0.29 and ``v5`` on 1.x) are resolved here, and nowhere else.

Both gymnasium 0.29.1 and 1.x (checked on 1.4.0) register ``LunarLanderContinuous-v2`` /
``-v3``. Should a gymnasium offer continuous LunarLander only as
``gym.make("LunarLander-v3", continuous=True)``, :func:`resolve_env_id` registers the
``LunarLanderContinuous`` id itself (same entry point and limits as ``LunarLander``, with
``continuous=True``), so that ``gymnasium.make`` of the resolved id works everywhere.
"""

from __future__ import annotations

import platform
import sys
from importlib import metadata
from typing import Any

import gymnasium as gym

#: Environment names whose registered version depends on the gymnasium release.
#: The first of each name's ids that the installed gymnasium registers is used (the 1.x id
#: first, then the 0.29 one). MuJoCo ids resolve without MuJoCo installed (making them needs
#: it: the ``mujoco`` extra, see :func:`mujoco_available`).
_VERSIONED_IDS: dict[str, tuple[str, ...]] = {
    "LunarLander": ("LunarLander-v3", "LunarLander-v2"),
    "LunarLanderContinuous": ("LunarLanderContinuous-v3", "LunarLanderContinuous-v2"),
    "InvertedPendulum": ("InvertedPendulum-v5", "InvertedPendulum-v4"),
    "Hopper": ("Hopper-v5", "Hopper-v4"),
    "HalfCheetah": ("HalfCheetah-v5", "HalfCheetah-v4"),
}


#: Names gymnasium may expose only as keyword arguments of another id: ``name -> (base name,
#: kwargs)``. When no id of ``name`` is registered, :func:`resolve_env_id` registers
#: ``<name>-v<N>`` with the spec of the registered ``<base name>-v<N>`` plus ``kwargs``.
_KWARG_ALIASES: dict[str, tuple[str, dict[str, Any]]] = {
    "LunarLanderContinuous": ("LunarLander", {"continuous": True}),
}


def _register_alias(name: str) -> str | None:
    """Register ``name``'s id as its base id with extra kwargs (see :data:`_KWARG_ALIASES`)."""
    base, extra = _KWARG_ALIASES[name]
    base_id = resolve_env_id(base)
    spec = gym.envs.registry.get(base_id)
    if spec is None:
        return None
    env_id = f"{name}-v{base_id.rsplit('-v', 1)[1]}"
    gym.register(
        id=env_id,
        entry_point=spec.entry_point,
        kwargs={**spec.kwargs, **extra},
        max_episode_steps=spec.max_episode_steps,
        reward_threshold=spec.reward_threshold,
    )
    return env_id


def gymnasium_major() -> int:
    """Major version of the installed gymnasium (0 or 1)."""
    return int(gym.__version__.split(".")[0])


def resolve_env_id(env_id: str) -> str:
    """Map a paper environment name to the id registered by the installed gymnasium.

    ``"LunarLander"``, ``"LunarLander-v2"`` and ``"LunarLander-v3"`` all resolve to the
    LunarLander id this gymnasium registers; likewise ``LunarLanderContinuous`` (``v2`` /
    ``v3``) and the MuJoCo ``InvertedPendulum``, ``Hopper`` and ``HalfCheetah`` (``v4`` on
    gymnasium 0.29, ``v5`` on 1.x). Any other id (``Pendulum-v1``,
    ``MountainCarContinuous-v0``, ...) is returned unchanged.

    If no ``LunarLanderContinuous`` id is registered, one is registered here as
    ``LunarLander`` with ``continuous=True`` (see the module docstring).

    Args:
        env_id: an environment id, or a bare name such as ``"LunarLander"``.

    Returns:
        The id to pass to ``gymnasium.make``.

    Raises:
        ValueError: if ``env_id`` is not a non-empty string.
    """
    if not isinstance(env_id, str) or not env_id:
        raise ValueError(f"env_id must be a non-empty string, got {env_id!r}")
    name = env_id.split("-v")[0]
    candidates = _VERSIONED_IDS.get(name)
    if candidates is None:
        return env_id
    registry = gym.envs.registry
    for candidate in candidates:
        if candidate in registry:
            return candidate
    if name in _KWARG_ALIASES:
        return _register_alias(name) or env_id
    return env_id


def canonical_env_name(env_id: str) -> str:
    """Stack-independent name of an environment (``"LunarLander-v3"`` -> ``"LunarLander"``).

    The names of :func:`resolve_env_id`'s versioned environments lose their version
    (``"LunarLanderContinuous-v2"`` -> ``"LunarLanderContinuous"``, ``"Hopper-v5"`` ->
    ``"Hopper"``); every other id is kept (``"Pendulum-v1"``). Used for file names of cached
    teachers and demonstrations and as the key of per-environment tables, so the same file
    serves both stacks.
    """
    name = env_id.split("-v")[0]
    return name if name in _VERSIONED_IDS else env_id


def make_env(env_id: str, **kwargs: Any) -> gym.Env:
    """``gymnasium.make`` with :func:`resolve_env_id` applied to ``env_id``."""
    return gym.make(resolve_env_id(env_id), **kwargs)


def versions() -> dict[str, str]:
    """Versions of Python, the platform and every package that affects results."""
    out = {"python": sys.version.split()[0], "platform": platform.platform()}
    for dist in (
        "sail-sb3",
        "gymnasium",
        "stable-baselines3",
        "sb3-contrib",
        "torch",
        "numpy",
        "imitation",
        "mujoco",
    ):
        try:
            out[dist] = metadata.version(dist)
        except metadata.PackageNotFoundError:
            continue
    out["cpu"] = cpu_model()
    return out


def cpu_model() -> str:
    """The CPU model name, as ``/proc/cpuinfo`` reports it (or ``platform.processor()``)."""
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def imitation_available() -> bool:
    """Whether the optional ``imitation`` package can be imported."""
    try:
        import imitation  # noqa: F401
    except ImportError:
        return False
    return True


def mujoco_available() -> bool:
    """Whether the optional ``mujoco`` package (the ``mujoco`` extra) can be imported.

    Without it the MuJoCo ids still resolve (:func:`resolve_env_id`), but making the
    environments fails.
    """
    try:
        import mujoco  # noqa: F401
    except ImportError:
        return False
    return True
