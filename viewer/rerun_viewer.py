"""Open a recording in the native rerun viewer, or take a screenshot of it and exit.

The recording carries its blueprint (``aerowarp.record.blueprint``), so the viewer opens laid out.
Screenshots use rerun's own ``--screenshot-to`` and ``--window-size``. Without a display they run
under ``xvfb-run`` with Vulkan on Mesa's lavapipe (Debian packages ``xvfb``, ``xauth``,
``mesa-vulkan-drivers``); the pointer is parked outside the window first, so no hover tooltip
appears in the picture, and rerun's log notifications are silenced (``RUST_LOG=error``).
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

from aerowarp.errors import InputError
from aerowarp.outputs import refuse_overwrite

DEFAULT_WINDOW_SIZE = (1200, 700)  # [logical points]
SCREENSHOT_TIMEOUT_S = 180.0
VIEWER_PACKAGES = ("xvfb", "xauth", "mesa-vulkan-drivers")


class ViewerUnavailable(RuntimeError):
    """The machine cannot show or screenshot the viewer (no display, no Xvfb, no rerun binary)."""


def check_recording(path: Path) -> Path:
    """A readable ``.rrd`` file, or ``InputError``."""
    path = Path(path)
    if not path.is_file():
        raise InputError(str(path), None, "recording not found", "give the .rrd written by 'aerowarp run ... --record FILE.rrd'")
    if path.suffix != ".rrd":
        raise InputError(str(path), None, "is not a .rrd recording", "give a rerun recording FILE.rrd")
    return path


def parse_window_size(text: str) -> tuple[int, int]:
    """``"1200x700"`` -> (1200, 700) [logical points]."""
    try:
        width, height = (int(v) for v in str(text).lower().split("x"))
    except ValueError:
        raise InputError("--window-size", None, f"'{text}' is not WIDTHxHEIGHT", "write it like 1200x700") from None
    if not (100 <= width <= 8000 and 100 <= height <= 8000):
        raise InputError("--window-size", None, f"{width}x{height} is outside 100..8000", "write it like 1200x700")
    return width, height


def rerun_executable() -> str:
    """The ``rerun`` viewer binary that ships with rerun-sdk."""
    found = shutil.which("rerun")
    if found:
        return found
    try:
        import rerun_cli

        candidate = Path(rerun_cli.__file__).parent / "rerun"
        if candidate.is_file():
            return str(candidate)
    except ImportError:
        pass
    raise ViewerUnavailable("the rerun viewer binary is not installed: pip install rerun-sdk")


def has_display() -> bool:
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def open_recording(path: Path, window_size: tuple[int, int] | None = None) -> int:
    """Open the recording in the native viewer (blocks until it is closed); returns its exit code."""
    path = check_recording(path)
    if not has_display():
        raise ViewerUnavailable("no display to open the viewer on: use --screenshot PNG to render off-screen, "
                                "or copy the .rrd to a machine with a display and run 'rerun FILE.rrd'")
    command = [rerun_executable(), str(path)]
    if window_size:
        command += ["--window-size", f"{window_size[0]}x{window_size[1]}"]
    return subprocess.call(command)


def _check_png_target(png: Path, overwrite: bool) -> Path:
    png = Path(png)
    if png.suffix.lower() != ".png":
        raise InputError("--screenshot", None, f"{png} does not end in .png", "name the screenshot FILE.png")
    parent = png.parent if str(png.parent) else Path(".")
    if not parent.is_dir():
        raise InputError("--screenshot", None, f"folder {parent} does not exist", "create it first or choose another path")
    if not os.access(parent, os.W_OK):
        raise InputError("--screenshot", None, f"folder {parent} is not writable", "choose a writable path")
    refuse_overwrite(png, overwrite, "screenshot")
    return png


def screenshot_command(path: Path, png: Path, window_size: tuple[int, int]) -> list[str]:
    """The command that takes the screenshot: rerun itself where a display exists, else rerun
    under ``xvfb-run`` (through :mod:`viewer._xvfb_shot`, which parks the pointer first)."""
    size = f"{window_size[0]}x{window_size[1]}"
    rerun = [rerun_executable(), str(path), "--screenshot-to", str(png), "--window-size", size]
    if has_display():
        return rerun
    xvfb = shutil.which("xvfb-run")
    if xvfb is None:
        raise ViewerUnavailable("no display and no xvfb-run: install the Debian packages "
                                f"{' '.join(VIEWER_PACKAGES)} (apt-get install -y {' '.join(VIEWER_PACKAGES)})")
    screen = f"{2 * window_size[0] + 400}x{2 * window_size[1] + 400}x24"
    return [xvfb, "-a", "-s", f"-screen 0 {screen}", sys.executable, "-m", "viewer._xvfb_shot", "--",
            *rerun, "--renderer", "vulkan"]


def screenshot_recording(path: Path, png: Path, window_size: tuple[int, int] = DEFAULT_WINDOW_SIZE,
                         overwrite: bool = False, timeout_s: float = SCREENSHOT_TIMEOUT_S) -> Path:
    """Open ``path`` in the rerun viewer, save a screenshot to ``png`` and exit. The PNG is written
    to a temporary name and moved into place only when the viewer succeeded."""
    path = check_recording(path)
    png = _check_png_target(png, overwrite)
    fd, tmp = tempfile.mkstemp(dir=png.parent if str(png.parent) else ".", prefix=f".{png.stem}.", suffix=".png")
    os.close(fd)
    os.remove(tmp)
    env = dict(os.environ, RUST_LOG="error")
    try:
        done = subprocess.run(screenshot_command(path, Path(tmp), window_size), env=env, capture_output=True,
                              text=True, timeout=timeout_s)
        if done.returncode != 0 or not Path(tmp).is_file() or Path(tmp).stat().st_size == 0:
            raise ViewerUnavailable(f"the rerun viewer did not write a screenshot (exit {done.returncode}): "
                                    f"{(done.stderr or done.stdout).strip()[-800:]}")
        os.replace(tmp, png)
    except subprocess.TimeoutExpired as error:
        raise ViewerUnavailable(f"the rerun viewer took more than {timeout_s:.0f} s for a screenshot") from error
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)
    return png
