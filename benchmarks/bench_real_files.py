"""Median times of the real-file steps: reading a multi-channel set, choosing/averaging the vehicle channels,
summing barrier cells, and the whole ``analyze_record`` (no fits) on NHTSA 7292 and on synthetic EV5 sets.

Run: ``.venv/bin/python benchmarks/bench_real_files.py``.
"""

from __future__ import annotations

from pathlib import Path

from _timing import median_ms

from crashdash.analysis import analyze_record
from crashdash.channels import choose_vehicle_channels, process_record
from crashdash.pulse import PulseSettings, process_pulse
from crashdash.readers import read_crash_bytes, read_crash_file
from crashdash.synth_sets import ev5_set, set_truth

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    taurus = read_crash_file(ROOT / "samples" / "nhtsa-7292-taurus")
    print(f"7292 read                       {median_ms(lambda: read_crash_file(ROOT / 'samples' / 'nhtsa-7292-taurus'), 5):8.1f} ms")
    print(f"7292 one channel, process_pulse {median_ms(lambda: process_pulse(taurus.signal('145'), v0_mps=31.5), 5):8.1f} ms")
    print(f"7292 choose_vehicle_channels    {median_ms(lambda: choose_vehicle_channels(taurus), 5):8.1f} ms")
    print(f"7292 analyze_record, no fits    {median_ms(lambda: analyze_record(taurus, fit_models=False), 5):8.1f} ms")
    for cells in (16, 176):
        files = ev5_set(set_truth(n_cells=cells, n_dead_cells=2))
        rec = read_crash_bytes(files)
        print(f"EV5 {cells:3d} cells: read          {median_ms(lambda: read_crash_bytes(files), 3):8.1f} ms")
        print(f"EV5 {cells:3d} cells: process_record {median_ms(lambda: process_record(rec, v0_mps=15.56, mass_kg=1500.0, settings=PulseSettings()), 3):8.1f} ms")
        print(f"EV5 {cells:3d} cells: analyze, no fits {median_ms(lambda: analyze_record(rec, fit_models=False), 3):6.1f} ms")


if __name__ == "__main__":
    main()
