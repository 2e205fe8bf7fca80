"""Flags shared by compare, diagnose and add-effect: the scene, the dataset, the noise model, plug-ins."""

from __future__ import annotations

import argparse
from pathlib import Path

from ..scene import load_scene
from ..scene import parse_set
from .sweep_cmd import add_executor_arguments, executor_from_args


def add_scene_arguments(parser: argparse.ArgumentParser) -> None:
    """--overwrite (of --out), --set (scene overrides) and --plugin (custom effects): see :func:`import_plugins`."""
    parser.add_argument("--overwrite", action="store_true", help="replace --out if it exists")
    parser.add_argument("--set", action="append", metavar="section.key=VALUE", help="override a scene value (repeatable)")
    parser.add_argument("--plugin", action="append", metavar="MODULE_OR_FILE.py", help="import a module that registers custom effects (repeatable)")


def import_plugins(args: argparse.Namespace) -> None:
    """Import every --plugin, so that the scene may name the effects they register."""
    from ..effects.base import load_plugin
    for plugin in args.plugin or []:
        load_plugin(plugin)


def add_common_arguments(parser: argparse.ArgumentParser, out_help: str) -> None:
    parser.add_argument("scene", type=Path, help="scene TOML file (its [effects.*] tables included)")
    parser.add_argument("--data", type=Path, required=True, metavar="DATASET", help="measured dataset.toml")
    parser.add_argument("--out", type=Path, required=True, help=out_help)
    add_scene_arguments(parser)
    parser.add_argument("--tests", default=None, metavar="ID,ID", help="compare only these tests (default: every simulatable test of the dataset's material)")
    noise = parser.add_argument_group("noise where the dataset gives no replicates")
    noise.add_argument("--noise-rel", type=float, default=0.05, metavar="F", help="stated noise [1] as a fraction of the stress scale or feature value (default 0.05)")
    noise.add_argument("--noise-corr-strain", type=float, default=0.05, metavar="L", help="correlation length of the noise along the curve [1 strain] (default 0.05)")
    noise.add_argument("--model-noise", type=float, default=1.0, metavar="F", help="the model's structure-seed scatter, in units of one specimen's variance (default 1)")
    add_executor_arguments(parser)


def load_inputs(args: argparse.Namespace):
    """(scene, targets) from the flags; plug-ins are imported first so the scene may name their effects."""
    from ..errors import InputError
    from ..fit.compare import load_targets
    from ..fit.targets import NoiseModel
    import_plugins(args)
    if args.noise_rel <= 0 or args.noise_corr_strain < 0 or args.model_noise < 0:
        raise InputError("--noise-rel", None, "noise settings must be positive", "give --noise-rel > 0, --noise-corr-strain >= 0, --model-noise >= 0")
    scene = load_scene(args.scene, parse_set(args.set))
    tests = [t.strip() for t in args.tests.split(",") if t.strip()] if args.tests else None
    targets = load_targets(args.data, NoiseModel(args.noise_rel, args.noise_corr_strain, args.model_noise), tests)
    return scene, targets


def read_diagnosis(path: Path) -> dict:
    """The diagnosis report at ``path`` (an InputError naming the file where it is not one)."""
    import json
    from ..errors import InputError
    try:
        report = json.loads(Path(path).read_text())
    except (OSError, ValueError) as error:
        raise InputError(str(path), None, f"cannot be read as a diagnosis report ({error})",
                         "give the diagnosis.json written by 'aerowarp diagnose'") from None
    if not isinstance(report, dict):
        raise InputError(str(path), None, "is no diagnosis report", "give the diagnosis.json written by 'aerowarp diagnose'")
    return report


__all__ = ["add_common_arguments", "executor_from_args", "load_inputs", "read_diagnosis"]
