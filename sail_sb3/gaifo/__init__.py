"""GAIfO (Torabi et al. 2019): imitation's GAIL with a state-only discriminator.

Importing this package never needs ``imitation``; constructing :class:`GAIfO` does.
"""

from sail_sb3.gaifo.gaifo import GAIFO, GAIfO, load_generator, placeholder_transitions
from sail_sb3.gaifo.rewards import REWARDS

__all__ = ["GAIFO", "REWARDS", "GAIfO", "load_generator", "placeholder_transitions"]
