"""Benchmark the report: building the HTML of a test in-process, and printing it to PDF through Chromium.

Tests: the real NHTSA 7292 set (30 files, 12.5 kHz, severity with a dummy) and the synthetic 20 kHz pole test, both
shipped in ``samples/``. Timed: :func:`crashdash.report.build_report` (the analysis is done once beforehand, so the
time is the report's own: figures, tables, embedding), then :func:`crashdash.report.write_pdf` (Chromium start, page
load, figures drawn, print) when Playwright and Chromium are present.

Run: ``.venv/bin/python benchmarks/bench_report.py [--repeat 5] [--pdf-repeat 2]``; prints the medians and the load
average before and after (the machine is shared).
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # run from a source checkout without installing
sys.path.insert(0, str(Path(__file__).resolve().parent))

from _timing import median_ms  # noqa: E402

from crashdash.analysis import analyze_record  # noqa: E402
from crashdash.batch import read_test_files  # noqa: E402
from crashdash.readers import read_crash_file  # noqa: E402
from crashdash.report import build_report, pdf_unavailable_reason, write_pdf, write_report  # noqa: E402

SAMPLES = (ROOT / "samples" / "nhtsa-7292-taurus", ROOT / "samples" / "synthetic_kelvin_pole_35kmh.csv")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5, help="build_report calls per test (default 5)")
    parser.add_argument("--pdf-repeat", type=int, default=2, help="write_pdf calls per test (default 2; 0: skip)")
    args = parser.parse_args()
    print(f"load average before: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    no_pdf = pdf_unavailable_reason()
    with tempfile.TemporaryDirectory() as tmp:
        for sample in SAMPLES:
            record = read_crash_file(sample)
            analysis = analyze_record(record)
            files = read_test_files(sample)
            build_ms = median_ms(lambda: build_report(analysis, record=record, files=files), args.repeat)
            html = Path(tmp) / f"{sample.stem}.report.html"
            write_report(html, analysis, record=record, files=files)
            line = f"{sample.name}: build_report median {build_ms:.0f} ms ({html.stat().st_size / 1e6:.1f} MB)"
            if args.pdf_repeat > 0 and no_pdf is None:
                pdf = html.with_suffix(".pdf")
                pdf_ms = median_ms(lambda: write_pdf(html, pdf), args.pdf_repeat)
                line += f"; write_pdf median {pdf_ms / 1e3:.1f} s ({pdf.stat().st_size / 1e6:.2f} MB)"
            elif args.pdf_repeat > 0:
                line += f"; write_pdf skipped: {no_pdf}"
            print(line)
    print(f"load average after: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")


if __name__ == "__main__":
    main()
