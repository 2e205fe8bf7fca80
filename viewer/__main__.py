"""``python -m viewer FILE.rrd [--screenshot PNG] [--window-size WxH]``: the rerun viewer on a
recording, laid out by its blueprint; ``python -m viewer STRUCTURE.npz | RESULT_DIR``: the pyvista
browser with a strain slider."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from aerowarp.errors import InputError

from .rerun_viewer import DEFAULT_WINDOW_SIZE, ViewerUnavailable, open_recording, parse_window_size, screenshot_recording


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("source", type=Path, help="a recording FILE.rrd, a structure .npz, or a result folder with VTK frames")
    parser.add_argument("--screenshot", metavar="PNG", type=Path, default=None,
                        help="render the recording off-screen to PNG and exit (under Xvfb where there is no display)")
    parser.add_argument("--window-size", metavar="WxH", default=None,
                        help=f"viewer window in logical points (default {DEFAULT_WINDOW_SIZE[0]}x{DEFAULT_WINDOW_SIZE[1]})")
    parser.add_argument("--overwrite", action="store_true", help="replace an existing screenshot")


def run(args: argparse.Namespace) -> int:
    """Dispatch on the source: ``.rrd`` -> rerun viewer or screenshot; otherwise the pyvista browser.
    Raises InputError for bad input; prints ViewerUnavailable and returns 3."""
    size = parse_window_size(args.window_size) if args.window_size else None
    try:
        if args.source.suffix == ".rrd" or args.screenshot is not None:
            if args.screenshot is not None:
                png = screenshot_recording(args.source, args.screenshot, size or DEFAULT_WINDOW_SIZE, args.overwrite)
                print(f"wrote {png}")
                return 0
            return open_recording(args.source, size)
        from .browser import browse

        browse(args.source)
        return 0
    except ViewerUnavailable as error:
        print(f"viewer unavailable: {error}", file=sys.stderr)
        return 3


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m viewer", description=__doc__.split("\n\n")[0])
    add_arguments(parser)
    args = parser.parse_args(argv)
    try:
        return run(args)
    except InputError as error:
        print(f"viewer: error: {error}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
