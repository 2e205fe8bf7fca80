"""Aerogel structures: DLCA generation (warp kernels), the structure file, and its analysis."""

from .analysis import analyze_structure, coordination, porosity, radial_distribution
from .dlca import generate_dlca
from .fractal import FractalFit, correlation_dimension, gyration_dimension
from .graph import DeadEnds, close_dead_ends, contact_graph, dead_ends, find_contacts, prune_dead_ends
from .structure import Structure, load_structure

__all__ = [
    "Structure", "load_structure", "generate_dlca",
    "analyze_structure", "coordination", "porosity", "radial_distribution",
    "FractalFit", "correlation_dimension", "gyration_dimension",
    "DeadEnds", "close_dead_ends", "contact_graph", "dead_ends", "find_contacts", "prune_dead_ends",
]
