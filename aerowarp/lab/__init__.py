"""Measured data: datasets with units, and the analyses the thesis makes of them (§4, §6.1, §6.2, App. A).

- :func:`load_dataset` reads a ``dataset.toml`` (format: ``aerowarp/lab/README.md``).
- :mod:`.compression`: ``initial_modulus``, ``strength``, ``failure_strain``, ``stress_at``.
- :mod:`.flexure`: ``flexural_stress`` (σ = M c / I), ``flexural_modulus_eq5`` (Eq. 5), ``bending_strain``.
- :mod:`.convert`: load–displacement to stress–strain with the machine-compliance correction.
- :mod:`.cyclic`: per-cycle hysteresis energy, recovered and permanent strain.
- :mod:`.statistics`: replicates, power law (σ ∝ ρ^α), specific strength, trends.
- :func:`analyse_dataset`, :mod:`.report`: everything recomputed, and the consistency report.
"""

from .analysis import Analysis, analyse_dataset, analyse_test
from .compression import failure_strain, initial_modulus, initial_modulus_fit, linear_region_end, strength, stress_at
from .dataset import Dataset, Feature, MeasuredTest, load_dataset

__all__ = ["Analysis", "Dataset", "Feature", "MeasuredTest", "analyse_dataset", "analyse_test", "failure_strain",
           "initial_modulus", "initial_modulus_fit", "linear_region_end", "load_dataset", "strength", "stress_at"]
