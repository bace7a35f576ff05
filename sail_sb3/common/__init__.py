"""Pieces shared by every algorithm of ``sail_sb3``."""
