"""``crashdash batch`` on a real Dask ``distributed`` cluster of separate worker processes on loopback.

The scheduler runs in this process, each worker in its own process under a nanny (``LocalCluster(processes=True)``),
every address on 127.0.0.1. Workers are killed with SIGKILL mid-batch: no test may be lost (its task is run again
elsewhere, or its row says why it could not be).
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import signal
import time
from pathlib import Path

import pytest

from crashdash.batch import run_batch
from crashdash.cli import main
from crashdash.synth import kelvin_test_file

distributed = pytest.importorskip("distributed")
dask = pytest.importorskip("dask")

ALLOWED_FAILURES = 1
"""The scheduler's ``allowed-failures``: a task whose worker died is run again once; a second death fails it."""


@pytest.fixture(scope="module")
def client():
    with dask.config.set({"distributed.scheduler.allowed-failures": ALLOWED_FAILURES}):
        with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                                      dashboard_address=None, silence_logs=50) as cluster:
            with distributed.Client(cluster, set_as_default=False) as c:
                yield c


def _worker_pids(client) -> dict[str, int]:
    client.wait_for_workers(2, timeout=120)
    return client.run(os.getpid)


# Stand-in analyses, module level so the workers can unpickle them.
def slow_analyze(path: str, mass_kg: float | None, v0_mps: float | None, channel: str | None) -> dict:
    time.sleep(0.25)
    return {"value": float(Path(path).read_text().split()[0]), "pid": os.getpid()}


def poison_analyze(path: str, mass_kg: float | None, v0_mps: float | None, channel: str | None) -> dict:
    if "POISON" in Path(path).read_text():
        os._exit(1)  # the worker process dies: what an out-of-memory kill or a crash in C looks like
    return {"value": float(Path(path).read_text().split()[0])}


def test_the_workers_are_separate_processes_on_loopback_and_the_real_pipeline_matches(client, tmp_path: Path):
    pids = _worker_pids(client)
    assert len(set(pids.values())) == 2 and os.getpid() not in pids.values()
    assert all(addr.startswith("tcp://127.0.0.1:") for addr in pids)
    assert client.scheduler.address.startswith("tcp://127.0.0.1:")
    folder = tmp_path / "series"
    folder.mkdir()
    for i in range(4):
        (folder / f"t{i}.csv").write_text(kelvin_test_file(zeta=0.1 + 0.1 * i, f_hz=4.0 + i, seed=i, fs_hz=5000.0,
                                                           duration_s=0.2))
    local = run_batch([folder])
    out = tmp_path / "dask.csv"
    stdout = io.StringIO()
    with contextlib.redirect_stdout(stdout):
        code = main(["batch", str(folder), "-o", str(out), "--scheduler", client.scheduler.address, "--json"])
    assert code == 0
    data = json.loads(stdout.getvalue())
    assert data["n_ok"] == 4 and data["n_ran"] == 4
    assert out.read_text() == local.to_csv()  # the workers got the files' bytes and computed the same numbers


def test_a_worker_killed_mid_batch_loses_no_test(client, tmp_path: Path):
    pids = _worker_pids(client)
    folder = tmp_path / "many"
    folder.mkdir()
    n = 30
    for i in range(n):
        (folder / f"t{i:02d}.csv").write_text(f"{i}.5\n")
    killed: list[int] = []

    def progress(done: int, total: int, name: str) -> None:
        if done == 5 and not killed:
            busy = [addr for addr, keys in client.processing().items() if keys and addr in pids]
            assert busy, "no worker was running a test"
            killed.append(pids[busy[0]])
            os.kill(pids[busy[0]], signal.SIGKILL)

    result = run_batch([folder], analyze_one=slow_analyze, scheduler=client, progress=progress)
    assert killed
    with pytest.raises(ProcessLookupError):
        os.kill(killed[0], 0)  # it is dead
    assert [Path(r["file"]).name for r in result.rows] == [f"t{i:02d}.csv" for i in range(n)]
    # a test whose worker died ran again on another worker: every row is there and none failed
    assert result.n_failed == 0, [r["error"] for r in result.rows if r["error"]]
    assert [r["value"] for r in result.rows] == [i + 0.5 for i in range(n)]


def test_a_test_that_kills_every_worker_it_runs_on_gets_its_reason(client, tmp_path: Path):
    _worker_pids(client)
    folder = tmp_path / "poison"
    folder.mkdir()
    for i in range(6):
        (folder / f"t{i}.csv").write_text("POISON\n" if i == 2 else f"{i}.5\n")
    journal = tmp_path / "r.csv.rows.jsonl"
    result = run_batch([folder], analyze_one=poison_analyze, scheduler=client, journal=journal)
    assert len(result.rows) == 6
    reason = "every Dask worker that ran this test died (out of memory, or a crash); rerun this test alone to see why"
    errors = {Path(r["file"]).name: r["error"] for r in result.rows}
    assert errors.pop("t2.csv") == reason
    # A test that was running or queued on a worker when the poison killed it counts that death too: the scheduler
    # may give up on it as well (seen about one run in three). It is then reported with the same reason, never lost.
    assert set(errors.values()) <= {None, reason}
    lost = 1 + sum(1 for e in errors.values() if e)
    assert [r["value"] for r in result.rows if not r["error"]] == [
        i + 0.5 for i in range(6) if i != 2 and errors[f"t{i}.csv"] is None]
    # the lost tests are not journaled: a resume runs them again (and only them)
    assert journal.read_text().count("\n") == 6 - lost
    (folder / "t2.csv").write_text("2.5\n")
    again = run_batch([folder], analyze_one=poison_analyze, scheduler=client, journal=journal, resume=True)
    assert (again.n_kept, again.n_ran, again.n_failed) == (6 - lost, lost, 0)
    assert [r["value"] for r in again.rows] == [i + 0.5 for i in range(6)]


def _left_on_cluster(dask_scheduler) -> dict[str, int]:
    """What the scheduler still holds: the tasks it knows, and the results it knows to be in a worker's memory."""
    return {"tasks": len(dask_scheduler.tasks),
            "results": sum(len(ws.has_what) for ws in dask_scheduler.workers.values())}


def _left(client) -> dict[str, int]:
    """What the cluster still holds of earlier batches, as the scheduler and the workers see it."""
    return {**client.run_on_scheduler(_left_on_cluster),
            "in worker memory": sum(client.run(lambda dask_worker: len(dask_worker.data)).values())}


def test_a_batch_leaves_no_task_or_result_on_the_cluster(client, tmp_path: Path):
    # A worker's memory over a long batch is Dask's own (its statistical profiler keeps a call tree per second of
    # work: benchmarks/bench_batch.py); what the batch owns, each test's task with its files' bytes and its result,
    # is released as the result comes back, so nothing of it is left once the batch returns.
    client.wait_for_workers(1, timeout=120)  # one is enough here (the nanny may still be restarting a killed one)
    folder = tmp_path / "released"
    folder.mkdir()
    for i in range(6):
        (folder / f"t{i}.csv").write_text(kelvin_test_file(zeta=0.1 + 0.05 * i, f_hz=4.0 + i, seed=i, fs_hz=5000.0,
                                                           duration_s=0.2))
    result = run_batch([folder], scheduler=client)
    assert result.n_ok == 6
    deadline = time.monotonic() + 20.0
    left = _left(client)
    while left != {"tasks": 0, "results": 0, "in worker memory": 0} and time.monotonic() < deadline:
        time.sleep(0.1)  # the client's releases reach the scheduler and the workers asynchronously
        left = _left(client)
    assert left == {"tasks": 0, "results": 0, "in worker memory": 0}
