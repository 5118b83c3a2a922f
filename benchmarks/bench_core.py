"""Benchmark the core pipeline on a synthetic 20 kHz × 0.35 s record (20 ms pre-trigger + 0.33 s, 7,001 samples):
read → process_pulse → pulse_metrics in process, and ``crashdash analyze --json`` end to end (a fresh Python process
each time).

Run: ``.venv/bin/python benchmarks/bench_core.py``; prints medians (goals: in process ≤ 20 ms, CLI ≤ 1.5 s).
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # run from a source checkout without installing

from crashdash.pulse import PulseSettings, process_pulse, pulse_metrics  # noqa: E402
from crashdash.readers import read_crash_file  # noqa: E402
from crashdash.synth import kelvin_test_file  # noqa: E402

from _timing import median_ms  # noqa: E402  (benchmarks/ is on sys.path when run as a script)


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "synthetic_kelvin_20khz.csv"
        path.write_text(kelvin_test_file(fs_hz=20_000.0, duration_s=0.33, pre_trigger_s=0.02), encoding="utf-8")
        record = read_crash_file(path)
        signal = record.signal()
        v0 = record.metadata.impact_speed_mps
        print(f"record: {signal.time_s.size} samples at {signal.sample_rate_hz:g} Hz ({path.stat().st_size} bytes)")

        def full() -> None:
            rec = read_crash_file(path)
            pulse = process_pulse(rec.signal(), v0_mps=v0, mass_kg=rec.metadata.mass_kg)
            pulse_metrics(pulse)

        def core() -> None:
            pulse_metrics(process_pulse(signal, v0_mps=v0))

        print(f"read + process_pulse + pulse_metrics (CFC 60): median {median_ms(full, 30):.2f} ms  (goal <= 20 ms)")
        print(f"process_pulse + pulse_metrics from a Signal (CFC 60): median {median_ms(core, 50):.2f} ms")
        gaussian = PulseSettings(route="gaussian", n_gaussians=3)
        ms = median_ms(lambda: pulse_metrics(process_pulse(signal, v0_mps=v0, settings=gaussian)), 20)
        print(f"process_pulse + pulse_metrics, Gaussian route (3 Gaussians): median {ms:.2f} ms")

        cmd = [sys.executable, "-m", "crashdash", "analyze", str(path), "--json"]
        check = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
        if check.returncode != 0:
            print(f"crashdash analyze --json: not available (exit {check.returncode}): {check.stderr.strip()[:200]}")
            return

        def cli() -> None:
            subprocess.run(cmd, cwd=ROOT, capture_output=True, check=True)

        print(f"crashdash analyze --json (subprocess): median {median_ms(cli, 20):.0f} ms  (goal <= 1500 ms)")


if __name__ == "__main__":
    main()
