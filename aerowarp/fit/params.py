"""The ``[sweep]`` section of a scene: a study stored with the scene it varies."""

from __future__ import annotations

import dataclasses

from ..config import param


@dataclasses.dataclass(frozen=True)
class SweepParams:
    """What ``aerowarp sweep SCENE`` varies when no ``--vary`` is given (see ``aerowarp.fit.sweep``)."""

    vary: tuple[str, ...] = param((), unit="-", doc="parameter specs 'name=a:b:step' or 'name=v1,v2,...' "
                                  "(values in the parameter's SI unit)")
    grid: bool = param(False, unit="-", doc="true: every combination of the values; false: one parameter at a time")
    seeds: int = param(1, unit="1", doc="structure seeds per point (seed, seed+1, ...)", ge=1)
    sobol: int = param(0, unit="1", doc="above 0: instead of the sweep, Sobol indices from this many base samples (a "
                       "power of two) over the box [min, max] of each vary (as --sobol)", ge=0)
    title: str = param("", unit="-", doc="title of the figures, e.g. the thesis figure the study reproduces")
