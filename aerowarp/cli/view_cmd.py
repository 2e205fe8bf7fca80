"""``aerowarp view FILE.rrd [--screenshot PNG]``: the rerun viewer on a recording (or the pyvista
browser on a structure or a result folder); the same as ``python -m viewer``."""

from __future__ import annotations


def register(subparsers) -> None:
    from viewer.__main__ import add_arguments

    parser = subparsers.add_parser("view", help="open a recording in the rerun viewer, or screenshot it")
    add_arguments(parser)
    parser.set_defaults(func=_run)


def _run(args) -> int:
    from viewer.__main__ import run

    return run(args)
