"""Run under xvfb-run: park the X pointer in the screen's corner (outside the viewer's window, which
the X server centres), then run the given command. Uses libX11 through ctypes (installed with xvfb)."""

from __future__ import annotations

import ctypes
import ctypes.util
import subprocess
import sys


def park_pointer() -> None:
    """Move the pointer to (0, 0) of the root window; does nothing where libX11 cannot be loaded."""
    name = ctypes.util.find_library("X11")
    if not name:
        return
    x11 = ctypes.CDLL(name)
    x11.XOpenDisplay.restype = ctypes.c_void_p
    x11.XDefaultRootWindow.restype = ctypes.c_ulong
    x11.XDefaultRootWindow.argtypes = [ctypes.c_void_p]
    x11.XWarpPointer.argtypes = [ctypes.c_void_p, ctypes.c_ulong, ctypes.c_ulong, ctypes.c_int, ctypes.c_int,
                                 ctypes.c_uint, ctypes.c_uint, ctypes.c_int, ctypes.c_int]
    x11.XCloseDisplay.argtypes = [ctypes.c_void_p]
    display = x11.XOpenDisplay(None)
    if not display:
        return
    x11.XWarpPointer(display, 0, x11.XDefaultRootWindow(display), 0, 0, 0, 0, 0, 0)
    x11.XCloseDisplay(display)


if __name__ == "__main__":
    command = sys.argv[1:]
    if command and command[0] == "--":
        command = command[1:]
    park_pointer()
    sys.exit(subprocess.call(command))
