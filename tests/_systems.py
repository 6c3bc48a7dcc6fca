"""Deprecated home of the random test systems: import them from ``helpers.systems``."""

from helpers.systems import random_orthogonal, random_skew, random_spd, random_system

__all__ = ["random_orthogonal", "random_skew", "random_spd", "random_system"]
