"""Import warp quietly and check device names: every kernel module imports ``wp`` from here.

warp 1.19 prints its start-up banner and module-load lines on stdout at log level INFO, which
would corrupt the JSON that commands print; the level is set to WARNING before warp initialises.
On a machine without an NVIDIA driver its native library also writes "Could not find or load the
NVIDIA CUDA driver" to stderr at start-up (once per process, every Dask worker included); warp is
initialised here with that one line filtered out, everything else it writes passes through.
``device=None`` everywhere means warp's default device: CUDA where present, else the CPU.
"""

from __future__ import annotations

import warp as wp

from .errors import InputError

wp.config.log_level = wp.LOG_WARNING
NO_DRIVER_NOTICE = "Could not find or load the NVIDIA CUDA driver"


def _init_without_driver_notice() -> None:
    """``wp.init()`` with the native library's stderr captured, and re-emitted without the no-driver line."""
    import os
    import sys
    import tempfile

    sys.stderr.flush()
    try:
        saved = os.dup(2)
    except OSError:   # no stderr to filter (a closed descriptor 2)
        wp.init()
        return
    with tempfile.TemporaryFile() as captured:
        os.dup2(captured.fileno(), 2)
        try:
            wp.init()
        finally:
            os.dup2(saved, 2)
            os.close(saved)
        captured.seek(0)
        text = captured.read().decode(errors="replace")
    sys.stderr.write("".join(line for line in text.splitlines(keepends=True) if NO_DRIVER_NOTICE not in line))


_init_without_driver_notice()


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
