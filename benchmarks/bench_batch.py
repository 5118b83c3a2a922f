"""Benchmark ``crashdash batch``: tests per second per worker with 1 and 2 workers, and each worker's peak memory.

Each test is a synthetic Kelvin pole file (crashdash.synth, mass and speed in its metadata; 20 kHz × 0.35 s by
default), with the damping ratio, frequency and speed varied so no two are alike; the full pipeline runs on each
(read, filter, integrate, metrics, method 1, Kelvin and Maxwell least-squares fits, occupant, severity).

Workers are Dask ``distributed`` workers in their own processes on loopback (``LocalCluster(processes=True)``, one
thread each; the files' bytes are shipped to them as to a remote cluster), or with ``--local`` the local process pool
of ``--jobs N``. Worker start-up is outside the measured time for Dask (a lab's cluster is already up) and inside it for
the local pool (as a user of ``--jobs`` sees it). Peak memory per worker is a Dask worker's own peak resident set
(``VmHWM``) after the batch. For the local pool it is the largest child's ``ru_maxrss``, an upper bound: a child
started by fork and exec reports there at least this process's resident set at the fork. The Dask workers' ``ru_maxrss``
is printed beside their own peak to show it: this benchmark's earlier 2-worker figure (556 MiB at 1,000 tests) was
``ru_maxrss``, started after the 1-worker run had grown this process (client and scheduler).

For Dask it also prints each worker's resident set at start (imports done, before any test) and after the batch, and
how many one-second profiles Dask's statistical profiler keeps (``distributed.worker.profile``): with the profiler on
(Dask's default) a worker keeps one call tree per second of work, up to ``distributed.admin.low-level-log-length``
(1,000) seconds, twice (all tasks, and by task name), so its memory grows with the batch's wall time, not with the
number of tests, and more per test the slower the machine. ``--no-profile`` turns the profiler off on the workers
(``DASK_DISTRIBUTED__WORKER__PROFILE__ENABLED=False`` on a cluster's workers), and their memory stays flat.

Run: ``.venv/bin/python benchmarks/bench_batch.py [--tests 1000] [--workers 1 2] [--repeat 1] [--local]
[--fs-hz 20000] [--no-profile]``; prints the median wall time, tests/s and tests/s per worker, and memory per worker
(median over the workers and runs: at start, after the batch, ``ru_maxrss``, peak), for each worker count, and the
machine's load average beside them.
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # run from a source checkout without installing

from crashdash.batch import run_batch  # noqa: E402
from crashdash.synth import kelvin_test_file  # noqa: E402


def write_series(folder: Path, n: int, fs_hz: float) -> None:
    """``n`` distinct synthetic Kelvin pole tests in ``folder``, sampled at ``fs_hz`` [Hz]."""
    for i in range(n):
        text = kelvin_test_file(zeta=0.05 + 0.4 * (i % 9) / 8, f_hz=3.0 + 4.0 * (i % 7) / 6,
                                impact_speed_kmh=25.0 + 30.0 * (i % 5) / 4, mass_kg=800.0 + 10.0 * (i % 11),
                                seed=i, fs_hz=fs_hz)
        (folder / f"test_{i:04d}.csv").write_text(text, encoding="utf-8")


def _peak_rss_mib() -> float:
    """This process's peak resident set [MiB] (Linux reports ru_maxrss in KiB)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def _status_mib(field: str) -> float:
    """A memory field of this process's ``/proc/self/status`` (Linux: ``VmRSS`` now, ``VmHWM`` peak) [MiB]."""
    with open("/proc/self/status", encoding="ascii") as fh:
        kib = next(line.split()[1] for line in fh if line.startswith(field + ":"))
    return int(kib) / 1024


def _worker_memory(dask_worker) -> dict[str, float]:
    """A Dask worker's resident set now and at its peak [MiB], and the profiles its statistical profiler keeps.

    The peak is ``VmHWM``, not ``ru_maxrss``: a process started by fork and exec (``multiprocessing`` spawn, as a
    nanny starts its worker) reports in ``ru_maxrss`` at least its parent's resident set at the fork.
    """
    return {"rss_mib": _status_mib("VmRSS"), "peak_mib": _status_mib("VmHWM"), "maxrss_mib": _peak_rss_mib(),
            "profiles": len(dask_worker.profile_history)}


def _check(result, reference):
    assert result.n_failed == 0, [row["error"] for row in result.rows if row["error"]][:3]
    rows = [{k: v for k, v in row.items() if k != "report"} for row in result.rows]
    assert reference is None or rows == reference, "results differ between runs"
    return rows


def run_dask(folder: Path, workers: int, repeat: int, reference, profile: bool = True):
    """Median wall time [s], the workers' memory ([MiB] at start, after the batch, peak; profiles kept) and the rows,
    on ``workers`` Dask worker processes (a new cluster for each run, so every run starts from fresh workers)."""
    import dask
    from distributed import Client, LocalCluster

    times, start, after = [], [], []
    for _ in range(repeat):
        with dask.config.set({"distributed.worker.profile.enabled": profile}), \
                LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, host="127.0.0.1",
                             dashboard_address=None, silence_logs=40) as cluster, Client(cluster) as client:
            client.wait_for_workers(workers)
            start += client.run(_worker_memory).values()
            t0 = time.perf_counter()
            result = run_batch([folder], scheduler=client)
            times.append(time.perf_counter() - t0)
            reference = _check(result, reference)
            after += client.run(_worker_memory).values()
    memory = {"start_mib": statistics.median(m["rss_mib"] for m in start),
              "after_mib": statistics.median(m["rss_mib"] for m in after),
              "peak_mib": statistics.median(m["peak_mib"] for m in after),
              "maxrss_mib": statistics.median(m["maxrss_mib"] for m in after),
              "profiles": statistics.median(m["profiles"] for m in after)}
    return statistics.median(times), memory, reference


def run_local(folder: Path, workers: int, repeat: int, reference):
    """As :func:`run_dask` on the local process pool (``jobs=workers``; 1 = in this process): the peak only (the
    largest child's, over every run so far)."""
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        result = run_batch([folder], jobs=workers)
        times.append(time.perf_counter() - t0)
        reference = _check(result, reference)
    who = resource.RUSAGE_SELF if workers == 1 else resource.RUSAGE_CHILDREN
    return statistics.median(times), {"peak_mib": resource.getrusage(who).ru_maxrss / 1024}, reference


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tests", type=int, default=1000)
    parser.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--repeat", type=int, default=1)
    parser.add_argument("--fs-hz", type=float, default=20_000.0, help="sample rate of the synthetic tests [Hz]")
    parser.add_argument("--local", action="store_true", help="the local process pool (--jobs) instead of Dask")
    parser.add_argument("--no-profile", dest="profile", action="store_false",
                        help="turn Dask's statistical profiler off on the workers")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp) / "series"
        folder.mkdir()
        write_series(folder, args.tests, args.fs_hz)
        kind = ("local process pool (--jobs)" if args.local else
                f"Dask LocalCluster(processes=True) on 127.0.0.1, profiler {'on' if args.profile else 'off'}")
        print(f"{args.tests} synthetic tests ({args.fs_hz / 1000:g} kHz, 0.35 s), full analyze pipeline, on a {kind}; "
              f"{os.cpu_count()} CPUs, load average {' '.join(f'{x:.1f}' for x in os.getloadavg())}")
        reference = None
        for workers in args.workers:
            if args.local:
                median, memory, reference = run_local(folder, workers, args.repeat, reference)
            else:
                median, memory, reference = run_dask(folder, workers, args.repeat, reference, args.profile)
            rate = args.tests / median
            where = ("" if args.local else f"at start {memory['start_mib']:.0f} MiB, after the batch "
                     f"{memory['after_mib']:.0f} MiB ({memory['profiles']:.0f} one-second profiles kept), "
                     f"ru_maxrss {memory['maxrss_mib']:.0f} MiB (this process's peak now {_peak_rss_mib():.0f} MiB), ")
            print(f"{workers} worker(s): median {median:.1f} s over {args.repeat} run(s) -> {rate:.2f} tests/s, "
                  f"{rate / workers:.2f} tests/s per worker; memory per worker (median): {where}"
                  f"peak {memory['peak_mib']:.0f} MiB; load average now "
                  f"{' '.join(f'{x:.1f}' for x in os.getloadavg())}")


if __name__ == "__main__":
    main()
