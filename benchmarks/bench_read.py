"""Reading cost on large and hostile inputs: wall-time medians and peak RSS, each read in a fresh process.

Cases (files generated in a temporary folder): a large CSV (default 200 MB: time + 3 channels at 20 kHz), the same
uploaded as bytes, a 5 MB file of numbers on one line, a zip whose member headers understate its size (100 MB
declared, 2.2 GB in the deflate stream), ``/dev/zero`` and a FIFO given as the file. ``--engines`` also times the
candidate parsers of a CSV body (pandas C engine in chunks into one array, as crashdash does; pandas in one go;
pyarrow; ``np.loadtxt``) on the large CSV, the benchmark the reader's design was picked by.

Usage: ``python benchmarks/bench_read.py [--size-mb 200] [--repeat 3] [--engines] [--tree DIR]``
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from tests.hostile_files import lying_zip  # noqa: E402

_READ = """
import resource, sys, time
t0 = time.perf_counter()
from crashdash.errors import CrashDataError
from crashdash.readers import read_crash_bytes, read_crash_file
path, mode = sys.argv[1], sys.argv[2]
t1 = time.perf_counter()
try:
    if mode == "bytes":
        with open(path, "rb") as fh:
            record = read_crash_bytes({path.rsplit("/", 1)[-1]: fh.read()})
    else:
        record = read_crash_file(path)
    outcome = "read: " + ", ".join(c.name for c in record.channels)
except CrashDataError as exc:
    outcome = "refused: " + str(exc)[:90]
print(f"{time.perf_counter() - t1:.3f} {resource.getrusage(resource.RUSAGE_SELF).ru_maxrss // 1024} {outcome}")
"""

_ENGINE = """
import resource, sys, time
import numpy as np, pandas as pd
path, engine = sys.argv[1], sys.argv[2]
data = open(path, "rb").read()
start = data.index(b"\\n", data.index(b"time_s")) + 1
view = memoryview(data)[start:]
base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
t0 = time.perf_counter()
if engine.startswith("pandas"):
    from crashdash.readers.delimited import _BytesReader, _parse_body
    if engine == "pandas-chunked":
        a = _parse_body(view, ",", ".", "x", 1, "utf-8", rows_bound=data.count(b"\\n", start) + 1)
    else:
        a = pd.read_csv(_BytesReader(view), sep=",", header=None, dtype=np.float64, engine="c",
                        comment="#").to_numpy(dtype=np.float64, copy=False)
elif engine == "pyarrow":
    import pyarrow as pa, pyarrow.csv as pc
    table = pc.read_csv(pa.BufferReader(pa.py_buffer(view)),
                        read_options=pc.ReadOptions(autogenerate_column_names=True))
    a = np.column_stack([c.to_numpy() for c in table.columns])
else:
    import io
    a = np.loadtxt(io.BytesIO(view), delimiter=",")
print(f"{time.perf_counter() - t0:.3f} {(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - base) // 1024}")
"""


def make_csv(path: Path, size_mb: float) -> None:
    rows = int(size_mb * 1e6 / 37)
    t = np.arange(rows) / 20_000.0
    rng = np.random.default_rng(1)
    with open(path, "w") as fh:
        fh.write("# mass_kg: 1500\n# impact_speed_kmh: 56\ntime_s,ax_g,ay_g,az_g\n")
        for s in range(0, rows, 200_000):
            e = min(rows, s + 200_000)
            np.savetxt(fh, np.column_stack([t[s:e], rng.normal(size=(e - s, 3))]),
                       fmt=["%.7f", "%.5f", "%.5f", "%.5f"], delimiter=",")


def make_one_line(path: Path) -> None:
    path.write_text(",".join(f"{x:.5f}" for x in np.random.default_rng(2).normal(size=600_000)))


def make_lying_zip(path: Path, real_bytes: int = 2_200_000_000, declared: int = 100_000_000) -> None:
    path.write_bytes(lying_zip(real_bytes, declared, piece_lines=100_000))


_MAX_BYTES = 6 << 30
_NEUTRAL_CWD = tempfile.mkdtemp(prefix="bench_read_")  # ``-c`` puts the working folder first on sys.path: no package


def _cap_memory() -> None:  # an unbounded reader (the old one on /dev/zero) must not take a shared machine down
    resource.setrlimit(resource.RLIMIT_AS, (_MAX_BYTES, _MAX_BYTES))


def _run(script: str, args: list[str], env: dict[str, str], timeout: float) -> list[str]:
    t0 = time.perf_counter()
    try:
        done = subprocess.run([sys.executable, "-c", script, *args], env=env, capture_output=True, text=True,
                              timeout=timeout, check=False, preexec_fn=_cap_memory, cwd=_NEUTRAL_CWD)
    except subprocess.TimeoutExpired:
        return [f"{time.perf_counter() - t0:.3f}", "?", f"TIMEOUT after {timeout:.0f} s"]
    if done.returncode != 0:
        last = (done.stderr.strip().splitlines() or ["killed"])[-1][:90]
        return [f"{time.perf_counter() - t0:.3f}", "?", f"crashed after {time.perf_counter() - t0:.0f} s "
                f"(address space capped at {_MAX_BYTES >> 30} GiB): {last}"]
    return done.stdout.strip().split(" ", 2)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--size-mb", type=float, default=200.0, help="size of the large CSV [MB] (default 200)")
    parser.add_argument("--repeat", type=int, default=3, help="runs per case (default 3)")
    parser.add_argument("--engines", action="store_true", help="also time the candidate CSV body parsers")
    parser.add_argument("--tree", type=Path, help="folder holding the crashdash package to time (default: this one)")
    parser.add_argument("--timeout", type=float, default=120.0, help="seconds before a run is stopped (default 120)")
    parser.add_argument("--max-gb", type=float, default=6.0, help="address-space cap of each run [GiB] (default 6)")
    args = parser.parse_args()
    global _MAX_BYTES
    _MAX_BYTES = int(args.max_gb * (1 << 30))
    env = dict(os.environ, PYTHONPATH=str((args.tree or ROOT).resolve()))
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        big = folder / "big.csv"
        make_csv(big, args.size_mb)
        make_one_line(folder / "oneline.csv")
        make_lying_zip(folder / "lying.zip")
        os.mkfifo(folder / "pipe.csv")
        cases = [(f"{big.stat().st_size / 1e6:.0f} MB CSV, path", str(big), "path"),
                 (f"{big.stat().st_size / 1e6:.0f} MB CSV, upload bytes", str(big), "bytes"),
                 ("5 MB of numbers on one line", str(folder / "oneline.csv"), "path"),
                 ("zip: 100 MB declared, 2.2 GB inside", str(folder / "lying.zip"), "path"),
                 ("/dev/zero", "/dev/zero", "path"),
                 ("FIFO", str(folder / "pipe.csv"), "path")]
        print(f"crashdash from {env['PYTHONPATH']}; load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} "
              f"cores; {args.repeat} runs each (read time in-process, after imports)")
        print(f"{'case':38s} {'median [s]':>10s} {'peak RSS [MB]':>13s}  outcome")
        for name, path, mode in cases:
            runs = [_run(_READ, [path, mode], env, args.timeout) for _ in range(args.repeat)]
            med = statistics.median(float(r[0]) for r in runs)
            peak = max((int(r[1]) for r in runs if r[1] != "?"), default=None)
            print(f"{name:38s} {med:10.2f} {peak if peak is not None else '?':>13}  {runs[-1][2]}")
        if args.engines:
            print(f"\nCSV body parsers on {big.stat().st_size / 1e6:.0f} MB (peak RSS above the file's bytes)")
            for engine in ("pandas-chunked", "pandas-whole", "pyarrow", "loadtxt"):
                runs = [_run(_ENGINE, [str(big), engine], env, args.timeout) for _ in range(args.repeat)]
                med = statistics.median(float(r[0]) for r in runs)
                print(f"  {engine:16s} {med:8.2f} s {max(int(r[1]) if r[1] != '?' else 0 for r in runs):8d} MB  "
                      f"{runs[-1][2] if len(runs[-1]) > 2 else ''}")


if __name__ == "__main__":
    main()
