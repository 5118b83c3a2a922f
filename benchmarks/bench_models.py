"""Benchmark the models: one Kelvin closed-form evaluation of 7,000 samples and one full (k, c) fit.

Run: ``.venv/bin/python benchmarks/bench_models.py``; prints medians (goal: fit ≤ 50 ms).
"""

from __future__ import annotations

import math

import numpy as np

from crashdash.filters import cfc_filter
from crashdash.models.fit import fit_model_to_pulse
from crashdash.models.kelvin import kelvin_parameters, kelvin_properties, kelvin_response
from crashdash.models.maxwell import maxwell_response
from crashdash.units import G_MPS2

from _timing import median_ms  # benchmarks/ is on sys.path when run as a script

G = G_MPS2


def main() -> None:
    m, v0, fs = 1200.0, 15.6, 10_000.0
    k, c = kelvin_parameters(zeta=0.25, f_hz=4.5, mass_kg=m)
    t = np.arange(-0.05, 0.65, 1.0 / fs)  # 7,000 samples
    truth = kelvin_response(t, v0_mps=v0, k_n_per_m=k, c_ns_per_m=c, mass_kg=m).accel_mps2
    rng = np.random.default_rng(1)
    raw = truth + 0.3 * G * rng.standard_normal(t.size) + np.where(t > 0, 2 * G * np.sin(2 * math.pi * 300 * t), 0)
    a = cfc_filter(raw, fs_hz=fs, cfc=60)
    p = kelvin_properties(v0_mps=v0, k_n_per_m=k, c_ns_per_m=c, mass_kg=m)
    common = dict(v0_mps=v0, mass_kg=m, separation_s=p.separation_time_s, tm_s=p.time_of_max_crush_s,
                  crush_m=p.max_crush_m, cfc=60, sample_rate_hz=fs)

    print(f"samples: {t.size}")
    print(f"kelvin_response (7,000 samples): median {median_ms(lambda: kelvin_response(t, v0_mps=v0, k_n_per_m=k, c_ns_per_m=c, mass_kg=m), 200):.3f} ms")  # noqa: E501
    print(f"maxwell_response (7,000 samples): median {median_ms(lambda: maxwell_response(t, v0_mps=v0, k_n_per_m=k, c_ns_per_m=c / 5, mass_kg=m), 200):.3f} ms")  # noqa: E501
    for model in ("kelvin", "maxwell"):
        ms = median_ms(lambda: fit_model_to_pulse(t, a, model=model, **common), 30)
        print(f"fit {model} (k, c), CFC 60 model filtering: median {ms:.2f} ms")
    ms = median_ms(lambda: fit_model_to_pulse(t, a, model="kelvin", **(common | dict(tm_s=None, crush_m=None))), 30)
    print(f"fit kelvin without a method-1 start (grid only): median {ms:.2f} ms")

    # the pulse-level wrappers on a synthetic DAQ file (20 kHz, 0.35 s after contact: 7,401 samples)
    from crashdash.models.fit import compare_models, fit_kelvin, fit_maxwell
    from crashdash.pulse import PulseSettings, process_pulse
    from crashdash.readers import read_crash_bytes
    from crashdash.synth import kelvin_test_file

    record = read_crash_bytes({"synthetic.csv": kelvin_test_file().encode()})
    pulse = process_pulse(record.signal(), v0_mps=35.0 / 3.6, mass_kg=873.0, settings=PulseSettings(cfc=60))
    print(f"pulse samples: {pulse.time_s.size}")
    print(f"fit_kelvin(pulse): median {median_ms(lambda: fit_kelvin(pulse), 30):.2f} ms")
    print(f"fit_maxwell(pulse): median {median_ms(lambda: fit_maxwell(pulse), 30):.2f} ms")
    print(f"compare_models(pulse): median {median_ms(lambda: compare_models(pulse), 10):.2f} ms")


if __name__ == "__main__":
    main()
