"""IUPE: Imitating Unknown Policies via Exploration."""

from sail_sb3.iupe.goals import GOALS, goal_for
from sail_sb3.iupe.iupe import IUPE

__all__ = ["GOALS", "IUPE", "goal_for"]
