"""Benchmark the severity criteria: every criterion of a 10 kHz, 30-channel test, in-process.

The test is synthetic and held in memory (so file parsing, a reader's cost, is left out): 0.4 s at 10 kHz
(4,001 samples per channel) with a vehicle-CG X/Y/Z, left and right sill X and a yaw rate (6 vehicle channels), and
two dummies (driver, front passenger) each with head X/Y/Z, chest X/Y/Z, chest deflection, left and right femur and
upper-neck Fx, Fz, My (12 channels each), which is 30 channels. Timed: :func:`crashdash.severity.severity_for_record`
without the occupant model (offset, CFC filtering of all 30 channels, ASI both editions, THIV, PHD, OIV, ORA, OLC,
3 ms clips, HIC15/HIC36, deflection, femur, Nij), then with the occupant model held against both dummies.

Run: ``.venv/bin/python benchmarks/bench_severity.py [--repeat 15]``; prints the medians.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # run from a source checkout without installing

import numpy as np  # noqa: E402

from _timing import wall_and_cpu_medians  # noqa: E402

from crashdash.record import ChannelInfo, CrashRecord, Series, Signal, TestMetadata  # noqa: E402
from crashdash.filters import cfc_filter  # noqa: E402
from crashdash.severity import severity_for_record  # noqa: E402
from crashdash.severity.record import ChannelLoader, dummy_inputs, vehicle_inputs  # noqa: E402
from crashdash.units import G_MPS2  # noqa: E402

FS_HZ = 10_000.0


def synthetic_record(seed: int = 1) -> CrashRecord:
    """The 30-channel in-memory test described in the module notes."""
    rng = np.random.default_rng(seed)
    t = np.arange(-0.05, 0.35 + 0.5 / FS_HZ, 1.0 / FS_HZ)
    pulse = np.where((t > 0) & (t < 0.1), np.sin(np.pi * np.clip(t, 0, 0.1) / 0.1), 0.0)
    late = np.where((t > 0.05) & (t < 0.12), np.sin(np.pi * np.clip(t - 0.05, 0, 0.07) / 0.07), 0.0)
    chans: dict[str, tuple[ChannelInfo, np.ndarray]] = {}

    def add(name, values, **info):
        kind = info.get("quantity", "acceleration")
        unit = {"acceleration": "m/s^2", "force": "N", "moment": "N*m", "displacement": "m",
                "angular_velocity": "rad/s"}[kind]
        chans[name] = (ChannelInfo(name=name, description=name, unit=unit, is_acceleration=kind == "acceleration",
                                   **info), values + rng.normal(0, 1e-3 * max(1.0, np.abs(values).max()), t.size))

    for axis, scale in (("x", -30.0), ("y", 4.0), ("z", 2.0)):
        add(f"cg_{axis}", scale * G_MPS2 * pulse, body="vehicle", vehicle="1", part="vehicle_cg", axis=axis)
    for side in ("left", "right"):
        for axis, scale in (("x", -28.0),):
            add(f"sill_{side}_{axis}", scale * G_MPS2 * pulse, body="vehicle", vehicle="1", part=f"sill_{side}",
                axis=axis)
    add("yaw", 0.5 * pulse, quantity="angular_velocity", body="vehicle", vehicle="1", part="vehicle_cg", axis="z")
    for seat in ("driver", "front passenger"):
        common = dict(body="dummy", vehicle="1", position=seat)
        for axis, scale in (("x", -60.0), ("y", 5.0), ("z", 20.0)):
            add(f"{seat}_head_{axis}", scale * G_MPS2 * late, part="head", axis=axis, **common)
        for axis, scale in (("x", -45.0), ("y", 3.0), ("z", 8.0)):
            add(f"{seat}_chest_{axis}", scale * G_MPS2 * late, part="chest", axis=axis, **common)
        add(f"{seat}_deflection", -0.03 * late, quantity="displacement", part="chest_deflection", axis="x", **common)
        for side in ("left", "right"):
            add(f"{seat}_femur_{side}", -4000.0 * late, quantity="force", part=f"femur_{side}", axis="z", **common)
        add(f"{seat}_neck_fx", 500.0 * late, quantity="force", part="neck_upper", axis="x", **common)
        add(f"{seat}_neck_fz", 2000.0 * late, quantity="force", part="neck_upper", axis="z", **common)
        add(f"{seat}_neck_my", 40.0 * late, quantity="moment", part="neck_upper", axis="y", **common)
    assert len(chans) == 30, len(chans)

    def series(name: str) -> Series:
        info, values = chans[name]
        return Series(name=name, time_s=t, values=values, si_unit=info.si_unit, sample_rate_hz=FS_HZ,
                      unit_in_file=info.unit)

    def signal(name: str) -> Signal:
        return Signal(name=name, time_s=t, accel_mps2=chans[name][1], sample_rate_hz=FS_HZ, unit_in_file="m/s^2")

    infos = tuple(info for info, _ in chans.values())
    return CrashRecord(source="synthetic 30-channel test", format="memory", channels=infos, default_channel="cg_x",
                       metadata=TestMetadata(mass_kg=1500.0, impact_speed_mps=15.6, time_zero="contact"),
                       warnings=(), loader=signal, series_loader=series)


def median_s(fn, repeat: int) -> float:
    """Median wall time of ``fn`` [s]; its median CPU time of this process is appended to :data:`CPU` (on a loaded
    machine the CPU time is what the code costs, the wall time what a user waits)."""
    fn()  # warm-up (imports, first calls)
    wall, cpu = wall_and_cpu_medians(fn, repeat)
    CPU.append(cpu)
    return wall


CPU: list[float] = []


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=15)
    args = parser.parse_args()
    record = synthetic_record()
    print(f"load average before: {os.getloadavg()[0]:.2f}")
    criteria = median_s(lambda: severity_for_record(record, occupant=False), args.repeat)
    print(f"all criteria, 10 kHz x 30 channels (no occupant model): median {criteria * 1000:.1f} ms wall, "
          f"{CPU[-1] * 1000:.1f} ms CPU over {args.repeat} runs (target <= 200 ms)")

    def prepare() -> None:  # the channels alone: offset and the SAE J211 CFC filter of each (31 filter runs)
        loader = ChannelLoader(record, 0.0)
        vehicle_inputs(loader, "1")
        dummy_inputs(loader)

    prepared = median_s(prepare, args.repeat)
    one = median_s(lambda: cfc_filter(record.series("cg_x").values, fs_hz=FS_HZ, cfc=180), args.repeat * 4)
    print(f"  of which preparing the channels (offset + CFC filter): median {prepared * 1000:.1f} ms wall, "
          f"{CPU[-2] * 1000:.1f} ms CPU; one cfc_filter call on 4,001 samples: {one * 1000:.2f} ms wall, "
          f"{CPU[-1] * 1000:.2f} ms CPU")
    with_occ = median_s(lambda: severity_for_record(record, occupant=True), max(3, args.repeat // 5))
    print(f"with the occupant model against both dummies: median {with_occ * 1000:.0f} ms wall, "
          f"{CPU[-1] * 1000:.0f} ms CPU")
    print(f"load average after: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
