"""Peak memory of whole runs: each case in a fresh process, its peak resident set (getrusage maxrss of the
child), median of repeats. Cases: importing the package (warp initialised), and ``aerowarp run`` of the
small and the full thesis scene (DLCA structure, DEM to 77 %, surface area, no recording).

    python benchmarks/bench_memory.py [--repeats 3]
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
RUN = [sys.executable, "-m", "aerowarp", "run"]
CASES = {
    "import aerowarp (warp initialised)": [sys.executable, "-c", "import aerowarp.api"],
    "thesis_compression_small (300 balls)": RUN + ["scenes/thesis_compression_small.toml"],
    "thesis_compression (2400 balls)": RUN + ["scenes/thesis_compression.toml"],
}
"""Case -> command; an ``aerowarp run`` gets a temporary --out folder."""


def peak_of(command: list[str]) -> tuple[float, float]:
    """(peak resident set [MiB], wall time [s]) of ``command`` run alone in a child process."""
    started = time.perf_counter()
    with tempfile.TemporaryDirectory() as folder:
        out = ["--out", str(Path(folder) / "run")] if command[:len(RUN)] == RUN else []
        child = subprocess.Popen(command + out, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        _, status, usage = os.wait4(child.pid, 0)
    if status != 0:
        raise SystemExit(f"{' '.join(command)} failed with status {status}")
    return usage.ru_maxrss / 1024.0, time.perf_counter() - started   # Linux: ru_maxrss in KiB


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    print("| case | peak resident [MiB] (median) | repeats | wall [s] (median) |\n|---|---|---|---|")
    for name, command in CASES.items():
        runs = [peak_of(command) for _ in range(args.repeats)]
        peaks, walls = [p for p, _ in runs], [w for _, w in runs]
        print(f"| {name} | {statistics.median(peaks):.0f} | {', '.join(f'{p:.0f}' for p in peaks)} | "
              f"{statistics.median(walls):.1f} |", flush=True)


if __name__ == "__main__":
    main()
