"""``aerowarp diagnose``: where the model fails, and which candidate effect would fix it."""

from __future__ import annotations


from ..outputs import atomic_dir
from .fit_common import add_common_arguments, executor_from_args, load_inputs


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "diagnose", help="name the missing physical effect, ranked by the error each candidate would remove",
        description="Compare SCENE with DATASET (the model on K structure seeds), compute each candidate effect's "
                    "signature (effect on and off on K further seeds), project out what re-tuning the base parameters "
                    "could absorb, and test the expected error drop against the measured noise. Writes diagnosis.json "
                    "and diagnosis.txt.")
    add_common_arguments(parser, "output folder: diagnosis.json and diagnosis.txt")
    parser.add_argument("--candidates", default=None, metavar="NAME,NAME", help="candidate effects (default: every registered effect)")
    parser.add_argument("--base", default=None, metavar="PATH,PATH",
                        help="base parameters a re-tuning may move (default: material.bond_stiffness_scale,"
                             "material.bond_strength_scale,material.kn_n_per_m)")
    parser.add_argument("--alpha", type=float, default=None,
                        help="family-wise level [1] at which a candidate effect is named, min-P over the candidates (default 0.025)")
    parser.add_argument("--guard-alpha", type=float, default=None,
                        help="level [1] of the residual-segment tests (an unexplained residual) and of a noisy signature's "
                             "alignment (default 0.01)")
    parser.add_argument("--model-seeds", type=int, default=4, metavar="K",
                        help="structure seeds of the model (default 4): their scatter is measured and enters the noise; 1 assumes "
                             "the model scatters like one more specimen")
    parser.add_argument("--signature-seeds", type=int, default=None, metavar="S",
                        help="further structure seeds on which the base sensitivities and the candidates' signatures run "
                             "(default: K). With many replicates the model's scatter is most of the noise: raise K before S")
    parser.add_argument("--extra-signature-seeds", type=int, default=None, metavar="N",
                        help="at most this many further seeds on which a candidate whose signature is noisy (reliability "
                             "below 4) is measured again, as many as should take it to 4 (default: 5 S; 0: none)")
    parser.set_defaults(func=run)


def run(args) -> int:
    from ..jsonable import dumps
    from ..fit.diagnose import DEFAULT_BASE_PARAMETERS, diagnose, format_report
    levels = {name: level for name, level in (("alpha", args.alpha), ("guard_alpha", args.guard_alpha)) if level is not None}
    scene, targets = load_inputs(args)
    candidates = [c.strip() for c in args.candidates.split(",")] if args.candidates else None
    base = [b.strip() for b in args.base.split(",")] if args.base else DEFAULT_BASE_PARAMETERS
    with atomic_dir(args.out, args.overwrite) as tmp, executor_from_args(args) as executor:
        report = diagnose(scene, targets, candidates, base, executor, model_seeds=args.model_seeds,
                          signature_seeds=args.signature_seeds, extra_signature_seeds=args.extra_signature_seeds, **levels)
        text = format_report(report)
        (tmp / "diagnosis.json").write_text(dumps(report, indent=2) + "\n")
        (tmp / "diagnosis.txt").write_text(text + "\n")
    print(text)
    return 0
