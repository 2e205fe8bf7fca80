"""Aerogel structures: DLCA generation (warp kernels), the structure file, and its analysis."""

from .structure import Structure, load_structure

__all__ = ["Structure", "load_structure"]
