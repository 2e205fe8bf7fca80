"""Import warp quietly and resolve the device: every kernel module imports ``wp`` from here.

warp 1.19 prints its start-up banner on stdout at log level INFO, which would corrupt the JSON
that commands print; the level is set to WARNING before warp initialises.
"""

from __future__ import annotations

import warp as wp

wp.config.log_level = wp.LOG_WARNING


def resolve_device(device: str | None = None) -> str:
    """The warp device to run on: the one asked for, else CUDA where present, else the CPU."""
    wp.init()
    if device:
        return str(wp.get_device(device))
    return "cuda:0" if wp.is_cuda_available() else "cpu"


__all__ = ["wp", "resolve_device"]
