"""SAIL: Self-Supervised Adversarial Imitation Learning."""

from sail_sb3.common.policies import LfOPolicy as MlpPolicy
from sail_sb3.sail.sail import SAIL

__all__ = ["SAIL", "MlpPolicy"]
