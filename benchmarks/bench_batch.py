"""Benchmark ``crashdash batch``: tests per second over 200 synthetic tests with 1 and 2 local worker processes.

Each test is a synthetic 20 kHz × 0.35 s Kelvin pole file (crashdash.synth, mass and speed in its metadata), with the
damping ratio, frequency and speed varied so no two are alike; the full pipeline runs on each (read, filter,
integrate, metrics, method 1, Kelvin and Maxwell least-squares fits, occupant). Worker start-up (spawn + imports) is
inside the measured time, as a user sees it.

Run: ``.venv/bin/python benchmarks/bench_batch.py [--tests 200] [--repeat 3] [--jobs 1 2] [--reports]``;
prints the median wall time and tests/s for each --jobs value.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # run from a source checkout without installing

from crashdash.batch import run_batch  # noqa: E402
from crashdash.synth import kelvin_test_file  # noqa: E402


def write_series(folder: Path, n: int) -> None:
    """``n`` distinct synthetic Kelvin pole tests in ``folder``."""
    for i in range(n):
        text = kelvin_test_file(zeta=0.05 + 0.4 * (i % 9) / 8, f_hz=3.0 + 4.0 * (i % 7) / 6,
                                impact_speed_kmh=25.0 + 30.0 * (i % 5) / 4, mass_kg=800.0 + 10.0 * (i % 11),
                                seed=i)
        (folder / f"test_{i:04d}.csv").write_text(text, encoding="utf-8")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tests", type=int, default=200)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--jobs", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--reports", action="store_true", help="also write one HTML report per test")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp) / "series"
        folder.mkdir()
        write_series(folder, args.tests)
        print(f"{args.tests} synthetic tests (20 kHz, 0.35 s), full analyze pipeline"
              + (" + HTML report" if args.reports else ""))
        reference = None
        for jobs in args.jobs:
            times = []
            for r in range(args.repeat):
                reports = Path(tmp) / f"reports_{jobs}_{r}" if args.reports else None
                t0 = time.perf_counter()
                result = run_batch([folder], jobs=jobs, reports_dir=reports)
                times.append(time.perf_counter() - t0)
                assert result.n_failed == 0, [row["error"] for row in result.rows if row["error"]][:3]
                rows = [{k: v for k, v in row.items() if k != "report"} for row in result.rows]
                if reference is None:
                    reference = rows
                assert rows == reference, "results differ between runs"
            median = statistics.median(times)
            print(f"--jobs {jobs}: median {median:.2f} s over {args.repeat} run(s) "
                  f"(min {min(times):.2f} s) -> {args.tests / median:.1f} tests/s")


if __name__ == "__main__":
    main()
