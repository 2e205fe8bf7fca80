"""Pool several hidden-effect benchmark draws into one summary.

Usage:  python benchmarks/pool_draws.py seed11.json seed12.json ... [--out pooled.json]

Each file is the ``--json`` of one ``benchmarks/hidden_effects.py`` (``aerowarp selftest-diagnosis``) run. The
library-effect and null cases of every draw are summarised together (``aerowarp.fit.selftest.summarize``: top-1
accuracy, false-positive rate and, for ``--paired`` runs, the accuracy over the cases the data show, the detection
limits and the top-1 accuracy the design's power allows); each draw's outside-library outcomes, judged against its
own signatures, are listed as they were. It prints one line per draw and the pooled summary.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from aerowarp.fit.selftest import OUTSIDE_MECHANISMS, summarize


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("runs", type=Path, nargs="+", help="--json outputs of benchmarks/hidden_effects.py")
    parser.add_argument("--out", type=Path, default=None, help="write the pooled summary here (refused if it exists)")
    args = parser.parse_args()
    if args.out is not None and args.out.exists():
        parser.error(f"--out {args.out} exists: name a new file")
    cases, outside = [], []
    for path in args.runs:
        run = json.loads(path.read_text())
        draw = [c for c in run["cases"] if c["hidden"] not in OUTSIDE_MECHANISMS]
        effects = [c for c in draw if c["hidden"] is not None]
        print(f"{path.name}: {sum(c['correct'] for c in effects)}/{len(effects)} named, "
              f"{sum(c['verdict'] != 'none' for c in draw if c['hidden'] is None)}/{len(draw) - len(effects)} null datasets with a verdict")
        cases += draw
        outside += run["summary"].get("outside", [])
    pooled = summarize(cases) | {"outside": outside, "draws": [str(p) for p in args.runs]}
    text = json.dumps(pooled, indent=2, default=str)
    print(text)
    if args.out is not None:
        args.out.write_text(text + "\n")


if __name__ == "__main__":
    main()
