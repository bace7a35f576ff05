"""Shared test configuration: one torch thread (CI machines have 2 cores), imitation marker."""

from __future__ import annotations

import pytest
import torch

from sail_sb3.common.compat import imitation_available

torch.set_num_threads(1)

#: Mark a test as needing the optional ``imitation`` package (compat stack only).
requires_imitation = pytest.mark.skipif(
    not imitation_available(),
    reason="needs the optional 'imitation' package, installed on the compat stack only",
)
