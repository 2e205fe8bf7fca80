"""Safe output: never a half-written file, never an overwrite the user did not ask for."""

from __future__ import annotations

import contextlib
import os
import shutil
import tempfile
from pathlib import Path

from .errors import InputError


def refuse_overwrite(path: Path, overwrite: bool, what: str = "output") -> None:
    """Raise if ``path`` exists and the user did not pass ``--overwrite``."""
    path = Path(path)
    if path.exists() and not overwrite:
        raise InputError(str(path), None, f"{what} already exists",
                         "choose another path, or pass --overwrite to replace it")


@contextlib.contextmanager
def atomic_file(path: Path, overwrite: bool = False, suffix: str | None = None):
    """Yield a temporary path next to ``path``; move it into place only if the block succeeds."""
    path = Path(path)
    refuse_overwrite(path, overwrite, "output file")
    parent = path.parent if str(path.parent) else Path(".")
    if not parent.exists():
        raise InputError(str(path), None, f"folder {parent} does not exist", "create it first or choose another path")
    fd, tmp = tempfile.mkstemp(dir=parent, prefix=f".{path.name}.", suffix=suffix or path.suffix)
    os.close(fd)
    try:
        yield Path(tmp)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.remove(tmp)
        raise


@contextlib.contextmanager
def atomic_dir(path: Path, overwrite: bool = False):
    """Yield a temporary folder; it becomes ``path`` only if the block succeeds, else it is removed."""
    path = Path(path)
    refuse_overwrite(path, overwrite, "result folder")
    parent = path.parent if str(path.parent) else Path(".")
    try:
        parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(dir=parent, prefix=f".{path.name}.partial."))
    except OSError as error:
        raise InputError(str(path), None, f"cannot create the output folder ({error.strerror})",
                         "choose a writable path") from error
    try:
        yield tmp
        if path.exists():
            shutil.rmtree(path)
        os.replace(tmp, path)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
