"""sail_sb3: learning from observation for Gymnasium and Stable-Baselines3.

Algorithms are imported on first use (``from sail_sb3 import SAIL``), so the command line and
the data utilities start without building torch models.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from sail_sb3.stack import check_installed_stack
from sail_sb3.version import __version__

check_installed_stack()  # a clear error for gymnasium 0.29 with numpy 2, before anything breaks

import sail_sb3.envs  # noqa: E402,F401  registers the image envs (PixelCartPole-v1, ...)

if TYPE_CHECKING:
    from sail_sb3.bco import BCO
    from sail_sb3.gaifo import GAIFO
    from sail_sb3.iupe import IUPE
    from sail_sb3.sail import SAIL

__all__ = ["BCO", "GAIFO", "IUPE", "SAIL", "__version__"]

_ALGORITHMS = {
    "SAIL": "sail_sb3.sail",
    "BCO": "sail_sb3.bco",
    "IUPE": "sail_sb3.iupe",
    "GAIFO": "sail_sb3.gaifo",
}


def __getattr__(name: str) -> Any:
    if name in _ALGORITHMS:
        import importlib

        return getattr(importlib.import_module(_ALGORITHMS[name]), name)
    raise AttributeError(f"module 'sail_sb3' has no attribute {name!r}")
