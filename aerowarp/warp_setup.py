"""Import warp quietly and check device names: every kernel module imports ``wp`` from here.

warp 1.19 prints its start-up banner and module-load lines on stdout at log level INFO, which
would corrupt the JSON that commands print; the level is set to WARNING before warp initialises.
``device=None`` everywhere means warp's default device: CUDA where present, else the CPU.
"""

from __future__ import annotations

import warp as wp

from .errors import InputError

wp.config.log_level = wp.LOG_WARNING


def check_device(name: str | None) -> str | None:
    """Return ``name`` if warp knows that device (None: the default device), else an InputError."""
    if name is None:
        return None
    try:
        wp.get_device(name)
    except Exception as error:  # warp raises RuntimeError or ValueError for an unknown device
        raise InputError("--device", None, f"{name!r} is not an available warp device ({error})",
                         "use cpu, or cuda:0 on a machine with a GPU") from error
    return name


__all__ = ["wp", "check_device"]
