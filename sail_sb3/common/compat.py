"""One place for what differs between the supported dependency stacks.

``sail_sb3`` runs on two stacks:

* **compat**: gymnasium 0.29, Stable-Baselines3 2.2, numpy < 2 (what ``imitation`` 1.0.1 pins);
* **latest**: gymnasium 1.x, Stable-Baselines3 2.9, numpy 2.

Environment ids whose version differs between them (LunarLander is ``v2`` on gymnasium
0.29 and ``v3`` on 1.x) are resolved here, and nowhere else.
"""

from __future__ import annotations

import platform
import sys
from importlib import metadata
from typing import Any

import gymnasium as gym

#: Environment names whose registered version depends on the gymnasium release.
_VERSIONED_IDS: dict[str, tuple[str, ...]] = {
    "LunarLander": ("LunarLander-v3", "LunarLander-v2"),
}


def gymnasium_major() -> int:
    """Major version of the installed gymnasium (0 or 1)."""
    return int(gym.__version__.split(".")[0])


def resolve_env_id(env_id: str) -> str:
    """Map a paper environment name to the id registered by the installed gymnasium.

    ``"LunarLander"``, ``"LunarLander-v2"`` and ``"LunarLander-v3"`` all resolve to the
    LunarLander id this gymnasium registers. Any other id is returned unchanged.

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
    return env_id


def canonical_env_name(env_id: str) -> str:
    """Stack-independent name of an environment (``"LunarLander-v3"`` -> ``"LunarLander"``).

    Used for file names of cached teachers and demonstrations, so the same file serves both
    stacks.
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
