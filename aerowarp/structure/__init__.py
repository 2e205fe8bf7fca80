"""Aerogel structures: DLCA generation (warp kernels), the structure file, and its analysis."""

from .structure import Structure, load_structure

__all__ = ["Structure", "load_structure"]
from .analysis import analyze_structure, coordination, porosity, radial_distribution
from .graph import DeadEnds, close_dead_ends, contact_graph, dead_ends, find_contacts, prune_dead_ends

__all__ += ["analyze_structure", "coordination", "porosity", "radial_distribution",
            "DeadEnds", "close_dead_ends", "contact_graph", "dead_ends", "find_contacts", "prune_dead_ends"]
from .dlca import generate_dlca
from .fractal import FractalFit, correlation_dimension, gyration_dimension

__all__ += ["generate_dlca", "FractalFit", "correlation_dimension", "gyration_dimension"]
