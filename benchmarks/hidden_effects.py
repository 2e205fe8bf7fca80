"""Hidden-effect benchmark: can the diagnosis name an effect it did not see switched on?

Usage:  python benchmarks/hidden_effects.py [--per-effect 3] [--null 4] [--outside 1] [--particles 800]
        [--executor local --workers 2] [--cache DIR] [--json out.json] [every option of aerowarp selftest-diagnosis]

This is ``aerowarp selftest-diagnosis`` (design in aerowarp/fit/selftest.py) at full size: 3 cases per
library effect and 4 null cases unless given. It prints each case and the summary: top-1 accuracy, median
error drop after add-effect, false-positive rate on null cases, and the outside-library effect's verdict
and regime. ``--cache DIR`` keeps the run cache between invocations (the model's runs are shared by every
case of a draw, and by every invocation with the same ``--seed``). ``--paired`` also diagnoses each effect case's specimens without the effect (a paired
null case, and the effect's trace: whether its data could show it); ``--densification`` adds a compression to 77 %,
where rolling resistance shows (benchmarks/README.md, Diagnosis, Latest); the ``--json`` of several draws (``--seed``:
each its own specimens and its own model seeds) pool into one summary with ``python benchmarks/pool_draws.py``.
"""

import sys

from aerowarp.cli import main

if __name__ == "__main__":
    sys.exit(main(["selftest-diagnosis", "--per-effect", "3", "--null", "4", *sys.argv[1:]]))
