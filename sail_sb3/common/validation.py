"""Argument checks shared by the LfO algorithms: each raises an error naming the argument."""

from __future__ import annotations

from typing import Any

import numpy as np
import torch as th


def check_positive_int(name: str, value: Any) -> int:
    """Return ``value`` if it is a positive integer, else raise a ``ValueError`` naming it."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value <= 0:
        raise ValueError(f"{name} must be a positive integer, got {value!r}")
    return int(value)


def check_probability(name: str, value: Any) -> float:
    """Return ``value`` if it is a number in [0, 1], else raise a ``ValueError`` naming it."""
    if (
        isinstance(value, bool)
        or not isinstance(value, (int, float, np.floating))
        or not (0.0 <= float(value) <= 1.0)
    ):
        raise ValueError(f"{name} must be a number in [0, 1], got {value!r}")
    return float(value)


def check_positive_number(name: str, value: Any, *, allow_zero: bool = False) -> float:
    """Return ``value`` if it is a finite number > 0 (>= 0 with ``allow_zero``), else raise a
    ``ValueError`` naming it."""
    ok = (
        not isinstance(value, bool)
        and isinstance(value, (int, float, np.integer, np.floating))
        and bool(np.isfinite(value))
        and (value >= 0 if allow_zero else value > 0)
    )
    if not ok:
        raise ValueError(
            f"{name} must be a finite number {'>=' if allow_zero else '>'} 0, got {value!r}"
        )
    return float(value)


def check_finite(model: str, iteration: int, **losses: th.Tensor | float) -> None:
    """Stop training if a loss is NaN or inf, naming the model and the iteration."""
    for name, value in losses.items():
        if not np.isfinite(float(value)):
            raise FloatingPointError(
                f"{name} of model {model} is {float(value)} at iteration {iteration}; "
                "training stopped before it corrupts the policy"
            )
