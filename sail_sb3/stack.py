"""Refuse, at import, a dependency stack known to be broken, with what to install instead.

gymnasium 0.29 (what ``imitation`` 1.0.1 pins) uses ``np.float_``, removed in numpy 2: with
numpy >= 2 it fails deep inside an environment (Acrobot, imitation's rollouts) with an
``AttributeError``. Only package metadata is read (nothing is imported), so the check is free.
"""

from __future__ import annotations

from importlib import metadata


class BrokenStackError(ImportError):
    """The installed versions are known not to work together."""


def _major(version: str) -> int:
    head = version.split(".")[0]
    return int(head) if head.isdigit() else 0


def check_stack(gymnasium_version: str | None, numpy_version: str | None) -> None:
    """Raise :class:`BrokenStackError` for gymnasium < 1.0 with numpy >= 2.

    Args:
        gymnasium_version: the installed gymnasium version (``None``: not installed).
        numpy_version: the installed numpy version (``None``: not installed).
    """
    if gymnasium_version is None or numpy_version is None:
        return
    if _major(gymnasium_version) < 1 and _major(numpy_version) >= 2:
        raise BrokenStackError(
            f"gymnasium {gymnasium_version} does not work with numpy {numpy_version} (it uses "
            "np.float_, removed in numpy 2). Either install numpy < 2 (`pip install "
            '"numpy<2"`, the imitation stack: `pip install "sail-sb3[imitation]"` pins it) '
            'or upgrade gymnasium (`pip install "gymnasium>=1"`, without imitation)'
        )


def _installed(dist: str) -> str | None:
    try:
        return metadata.version(dist)
    except metadata.PackageNotFoundError:
        return None


def check_installed_stack() -> None:
    """:func:`check_stack` on the installed gymnasium and numpy."""
    check_stack(_installed("gymnasium"), _installed("numpy"))
