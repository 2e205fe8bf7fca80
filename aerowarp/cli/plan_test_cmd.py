"""``aerowarp plan-test``: which extra test would tell the diagnosis's ambiguous effects apart, simulated first."""

from __future__ import annotations

from pathlib import Path

from ..errors import InputError
from .fit_common import add_scene_arguments, import_plugins, read_diagnosis
from .sweep_cmd import add_executor_arguments, executor_from_args

DEFAULT_REPLICATES = 5
"""Specimens per planned test [1] where the diagnosis's dataset gives no replicate count."""


def register(subparsers) -> None:
    from ..fit.test_plan import PLANNED_DESIGNS
    parser = subparsers.add_parser(
        "plan-test", help="simulate which extra test would tell two ambiguous effects apart",
        description="For each ambiguous pair of DIAGNOSIS (or the two --effects), simulate every planned test design "
                    "for the base model and each effect at the strength the diagnosis fitted, on the model's structure "
                    "seeds, and report how far each test's data would tell them apart (t, best first). Writes "
                    "plan.json, plan.txt and a figure of each pair's best test.")
    parser.add_argument("scene", type=Path, help="the scene TOML file that was diagnosed")
    parser.add_argument("--diagnosis", type=Path, required=True, metavar="DIAGNOSIS_JSON",
                        help="the diagnosis.json written by 'aerowarp diagnose'")
    parser.add_argument("--out", type=Path, required=True, help="output folder: plan.json, plan.txt, plan_A_vs_B.png")
    add_scene_arguments(parser)
    parser.add_argument("--effects", default=None, metavar="A,B", help="the two effects to separate (default: every ambiguous pair); B = none asks which test would show A at all")
    parser.add_argument("--designs", default=",".join(PLANNED_DESIGNS), metavar="NAME,NAME",
                        help=f"planned test designs (default: all: {', '.join(PLANNED_DESIGNS)})")
    parser.add_argument("--replicates", type=int, default=None, metavar="N",
                        help=f"specimens per planned test (default: as many as the diagnosed tests had, else {DEFAULT_REPLICATES})")
    parser.add_argument("--model-seeds", type=int, default=None, metavar="K",
                        help="structure seeds of the model (default: the diagnosis's; at least 2)")
    parser.add_argument("--noise-rel", type=float, default=0.02, metavar="F",
                        help="stated measurement noise [1] as a fraction of each value (default 0.02)")
    parser.add_argument("--noise-corr-strain", type=float, default=0.03, metavar="L",
                        help="correlation length of that noise along a curve [1 strain] (default 0.03)")
    add_executor_arguments(parser)
    parser.set_defaults(func=run)


def run(args) -> int:
    from ..fit.test_plan import pairs_from_diagnosis, plan_tests, write_plan
    from ..outputs import atomic_dir
    from ..scene import load_scene, parse_set
    import_plugins(args)
    report = read_diagnosis(args.diagnosis)
    effects = [e.strip() for e in args.effects.split(",") if e.strip()] if args.effects else None
    pairs = pairs_from_diagnosis(report, str(args.diagnosis), effects)
    designs = [d.strip() for d in args.designs.split(",") if d.strip()]
    if not designs:
        raise InputError("--designs", None, "names no design", "name one or more, e.g. --designs flexure,cryogenic")
    replicates = args.replicates or max((len(t.get("replicates", [])) for t in report.get("tests", [])), default=0) or DEFAULT_REPLICATES
    model_seeds = args.model_seeds or len(report.get("model_seeds", [])) or 4
    scene = load_scene(args.scene, parse_set(args.set))
    with atomic_dir(args.out, args.overwrite) as tmp, executor_from_args(args) as executor:
        plan, observations = plan_tests(scene, pairs, executor, designs, model_seeds, replicates, args.noise_rel,
                                        args.noise_corr_strain)
        plan["diagnosis"] = str(args.diagnosis)
        text = write_plan(tmp, plan, observations)
    print(text)
    return 0
