"""The ``aerowarp`` command. Thin: each sub-command lives in its own module and calls the API."""

from __future__ import annotations

import argparse
import importlib
import sys

from ..errors import InputError

# Each module defines register(subparsers) and sets ``func`` on its parser.
COMMAND_MODULES = (
    "render_cmd",
    "view_cmd",
    "structure_cmd",
    "run_cmd",
    "lab_cmd",
    "sweep_cmd",
    "calibrate_cmd",
    "compare_cmd",
    "diagnose_cmd",
    "add_effect_cmd",
    "plan_test_cmd",
    "selftest_cmd",
)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="aerowarp", description="Silica-aerogel mechanics in warp. All units SI.")
    subparsers = parser.add_subparsers(dest="command", required=True)
    for name in COMMAND_MODULES:
        importlib.import_module(f"{__name__}.{name}").register(subparsers)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except InputError as error:
        print(f"aerowarp {args.command}: error: {error}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
