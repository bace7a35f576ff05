"""BCO: Behavioural Cloning from Observation."""

from sail_sb3.bco.bco import BCO

__all__ = ["BCO"]
