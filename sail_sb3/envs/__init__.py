"""Image-observation environments of ``sail_sb3``, registered with gymnasium on import.

Every id here is a gymnasium env whose observations are ``uint8`` frames, channel-last
``(H, W, C)`` as rendered (SB3 transposes them for its CNNs, ``VecTransposeImage``):

* ``PixelCartPole-v1``, ``PixelMountainCar-v0``: the classic-control env's ``rgb_array`` render,
  resized, grayscale and frame-stacked (:mod:`sail_sb3.envs.pixels`);
* ``PixelMiniGrid-Empty-6x6-v0``, ``PixelMiniGrid-DoorKey-5x5-v0``: MiniGrid's fully observed
  RGB grid with the task's actions only (:mod:`sail_sb3.envs.minigrid`, ``minigrid`` extra);
* ``MovingDot-v0``: a few-pixel dot to steer onto a target, the smallest image task
  (:mod:`sail_sb3.envs.dot`).

Entry points are strings, so registering imports neither the renderers nor ``minigrid``.
"""

from __future__ import annotations

import gymnasium as gym

#: id -> (entry point, max_episode_steps or None when the factory's inner env sets it).
IMAGE_ENVS: dict[str, tuple[str, int | None]] = {
    "PixelCartPole-v1": ("sail_sb3.envs.pixels:make_pixel_cartpole", None),
    "PixelMountainCar-v0": ("sail_sb3.envs.pixels:make_pixel_mountain_car", None),
    "PixelMiniGrid-Empty-6x6-v0": ("sail_sb3.envs.minigrid:make_pixel_minigrid_empty", None),
    "PixelMiniGrid-DoorKey-5x5-v0": ("sail_sb3.envs.minigrid:make_pixel_minigrid_doorkey", None),
    "MovingDot-v0": ("sail_sb3.envs.dot:MovingDotEnv", 50),
}


def register_envs() -> None:
    """Register :data:`IMAGE_ENVS` with gymnasium (idempotent)."""
    for env_id, (entry_point, max_steps) in IMAGE_ENVS.items():
        if env_id not in gym.registry:
            gym.register(id=env_id, entry_point=entry_point, max_episode_steps=max_steps)


register_envs()
