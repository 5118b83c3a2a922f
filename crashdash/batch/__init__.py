"""Batch processing: run the ``analyze`` pipeline over many crash tests, one results row per test.

INPUTS are files or folders. A folder holding an NHTSA EV5 metadata file (``*.EV5``) is one test; any other folder
contributes every crash-test file in it (and in its sub-folders, sorted by name). Test mass and impact speed come from
each file's metadata or from a manifest CSV (``file, mass_kg, v0_mps`` or ``v0_kmh``, optional ``channel``).

A test that fails gets a row whose ``error`` column holds the one-line reason; the batch goes on. Tests run in
parallel on local processes (:class:`concurrent.futures.ProcessPoolExecutor`) or, given a scheduler address, on an
existing Dask distributed cluster (Dask is imported only then). Rows come back in input order whatever the schedule, so
``jobs=1`` and ``jobs=2`` give identical results. Each Dask task (a test's files' bytes) and its result are released as
the result comes back; what a Dask worker's memory gains over a long batch is Dask's statistical profiler (one call tree
kept per second of work, up to 1,000 s), which the cluster's workers turn off with
``DASK_DISTRIBUTED__WORKER__PROFILE__ENABLED=False`` (``benchmarks/bench_batch.py`` measures both).

Given a journal file (the CLI keeps ``OUTPUT.rows.jsonl`` beside the results CSV), every finished row is appended to
it as its test finishes, one JSON line written in one call (a kill leaves at most one torn last line, which is
dropped); with ``resume=True`` the rows it holds for the same tests, run the same way, are kept and only the rest
run. The results CSV itself is written whole, through a temporary file renamed over it.

A row is :func:`crashdash.serialize.flatten` of the test's ``analyze --json`` object (plus ``diagnosis.*`` with
``--diagnose``): every key a result's ``to_dict()`` gains becomes a column here with no edit to this module. Every
cell of the CSV goes through :func:`crashdash.serialize.csv_cell` (a file or channel name cannot become a spreadsheet
formula).
"""

from __future__ import annotations

import os
import pickle
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from crashdash.compare import signals_csv, signals_filename  # noqa: F401  (re-exported)
from crashdash.errors import CrashDataError, require_positive
from crashdash.pulse import PulseSettings
from crashdash.serialize import csv_table
from crashdash.batch.jobs import (LEADING_COLUMNS, AnalyzeOne, ProgressCallback, _Job, _Outcome, one_line,
                                  read_test_files, report_filename, sha256_of)
from crashdash.batch.journal import JOURNAL_SUFFIX, _Journal, _read_journal, _test_key, _write_atomically, journal_path
from crashdash.batch.plan import DATA_SUFFIXES, BatchTest, ManifestEntry, discover_tests, plan_batch, read_manifest
from crashdash.batch.schedule import DASK_CONNECT_TIMEOUT_S, DASK_IN_FLIGHT, _run_dask, _run_local, _sink

__all__ = ["DASK_CONNECT_TIMEOUT_S", "DASK_IN_FLIGHT", "DATA_SUFFIXES", "JOURNAL_SUFFIX", "LEADING_COLUMNS", "AnalyzeOne",
           "BatchResult", "BatchTest", "ManifestEntry", "ProgressCallback", "discover_tests", "journal_path", "one_line",
           "plan_batch", "read_manifest", "read_test_files", "report_filename", "run_batch", "sha256_of", "signals_csv",
           "signals_filename"]

if TYPE_CHECKING:  # pragma: no cover
    import pandas as pd


@dataclass(frozen=True)
class BatchResult:
    """The results of a batch: one row per test, in input order.

    Attributes
    ----------
    columns : every column, leading columns first, then in first-seen order over the rows
    rows : one dict per test (missing values None); ``error`` is None for a test that ran
    reports : path of each test's HTML report (None when none was written), aligned with ``rows``
    warnings : batch-level warnings (unmatched manifest rows, empty folders), one line each
    n_kept : rows kept from the journal of an earlier run (``resume=True``) instead of being run again
    journal : the journal file the rows were appended to as they finished, or None
    """

    columns: tuple[str, ...]
    rows: tuple[dict[str, Any], ...]
    reports: tuple[str | None, ...] = ()
    warnings: tuple[str, ...] = ()
    n_kept: int = 0
    journal: str | None = None

    @property
    def n_ran(self) -> int:
        """Number of tests run by this call (the rest were kept from the journal)."""
        return len(self.rows) - self.n_kept

    @property
    def n_failed(self) -> int:
        """Number of tests whose row carries an error."""
        return sum(1 for r in self.rows if r.get("error"))

    @property
    def n_ok(self) -> int:
        """Number of tests that ran."""
        return len(self.rows) - self.n_failed

    def to_csv(self) -> str:
        """The results as CSV text (header row, floats at full precision, missing values empty, text that a
        spreadsheet would run as a formula prefixed with ``'``: :func:`crashdash.serialize.csv_cell`)."""
        return csv_table(self.columns, self.rows)

    def write_csv(self, path: str | os.PathLike[str]) -> None:
        """Write :meth:`to_csv` to ``path`` (UTF-8), whole or not at all: into a temporary file beside it, renamed
        over it."""
        _write_atomically(Path(path), self.to_csv())

    def to_frame(self) -> pd.DataFrame:
        """The results as a :class:`pandas.DataFrame` with :attr:`columns` in order."""
        import pandas as pd  # pandas costs ~0.4 s to import; only the app's table needs it

        return pd.DataFrame([[r.get(c) for c in self.columns] for r in self.rows], columns=list(self.columns))

    def to_dict(self) -> dict[str, Any]:
        """JSON-able summary: counts, columns, rows, report paths and warnings."""
        return {
            "n_tests": len(self.rows),
            "n_ok": self.n_ok,
            "n_failed": self.n_failed,
            "n_kept": self.n_kept,
            "n_ran": self.n_ran,
            "journal": self.journal,
            "columns": list(self.columns),
            "rows": [dict(r) for r in self.rows],
            "reports": list(self.reports),
            "warnings": list(self.warnings),
        }


def run_batch(
    inputs: Sequence[str | os.PathLike[str]],
    *,
    manifest: str | os.PathLike[str] | None = None,
    jobs: int = 1,
    scheduler: Any = None,
    reports_dir: str | os.PathLike[str] | None = None,
    diagnose: bool = False,
    progress: ProgressCallback | None = None,
    settings: Any = None,
    analyze_one: AnalyzeOne | None = None,
    exclude: Iterable[str | os.PathLike[str]] = (),
    time_unit: str | None = None,
    accel_unit: str | None = None,
    slack_m: float | None = None,
    restraint_hz: float | None = None,
    journal: str | os.PathLike[str] | None = None,
    resume: bool = False,
) -> BatchResult:
    """Analyse every test named by INPUTS; one row per test, in input order.

    Parameters
    ----------
    inputs : files and folders (an EV5 folder is one test); empty = the files the manifest lists
    manifest : CSV with ``file, mass_kg, v0_mps`` (or ``v0_kmh``) and optionally ``channel`` [kg, m/s, km/h]
    jobs : number of local worker processes (1 = run in this process)
    scheduler : Dask scheduler address (``tcp://host:8786``) or a ``distributed.Client``; None = local processes
    reports_dir : folder for one HTML report and one processed-signals CSV per test (created if needed); None = none
    diagnose : add the model lab's diagnosis columns (``diagnosis.*``)
    progress : ``progress(done, total, name)`` after each finished test
    settings : :class:`crashdash.pulse.PulseSettings` for every test (default: the defaults)
    analyze_one : replace the built-in per-test analysis by ``analyze_one(path, mass_kg, v0_mps, channel) -> dict``
        (must be picklable for ``jobs > 1``); reports and diagnosis need the built-in one
    exclude : files a folder scan must skip (e.g. the results CSV being written)
    time_unit : time unit for files that do not state it (``s``, ``ms``, ``us``; see the readers)
    accel_unit : acceleration unit for files that do not state it (``g``, ``m/s^2``, ``ft/s^2``)
    slack_m : occupant slack δ [m], > 0 (default: the analysis default, 0.3 m)
    restraint_hz : restraint natural frequency [Hz], > 0 (default: the analysis default, 7 Hz)
    journal : file to append each finished row to as its test finishes (JSON lines; :func:`journal_path` names the
        CLI's); None = none
    resume : keep the rows ``journal`` already holds for the same tests run the same way (same file size and
        modified time, manifest values and options) and run only the rest; ``progress`` then counts the rest

    Raises
    ------
    CrashDataError
        For an invalid manifest, ``jobs < 1``, no tests, or an unreachable scheduler. A failing test does not raise:
        its row carries the error.

    """
    if not isinstance(jobs, int) or jobs < 1:
        raise CrashDataError(f"jobs must be a whole number >= 1, got {jobs!r}.")
    if analyze_one is not None and (reports_dir is not None or diagnose):
        raise CrashDataError("Reports and diagnosis need the built-in analysis; drop analyze_one.")
    if analyze_one is not None and (jobs > 1 or scheduler is not None):
        try:
            pickle.dumps(analyze_one)
        except Exception:  # noqa: BLE001 - lambdas, closures, bound methods of unpicklable objects
            raise CrashDataError("analyze_one must be a module-level function to run on several processes or a "
                                 "cluster; define it at the top of a module, or use jobs=1.") from None
    tests, warnings = plan_batch(inputs, manifest=manifest, exclude=exclude)
    if settings is None and analyze_one is None:
        settings = PulseSettings()
    report = reports_dir is not None
    occupant = {k: v for k, v in (("slack_m", slack_m), ("restraint_hz", restraint_hz)) if v is not None}
    if occupant:
        require_positive(**occupant)
    jobs_list = [_Job(i, t, analyze_one, settings, report, diagnose, time_unit=time_unit, accel_unit=accel_unit,
                      occupant=occupant or None) for i, t in enumerate(tests)]
    out_dir = Path(reports_dir) if reports_dir is not None else None
    if out_dir is not None:
        out_dir.mkdir(parents=True, exist_ok=True)
    how = repr((settings, report, diagnose, time_unit, accel_unit, sorted(occupant.items()),
                None if analyze_one is None else f"{analyze_one.__module__}.{analyze_one.__qualname__}"))
    keys = [_test_key(t, how) for t in tests]
    found = _read_journal(Path(journal)) if journal is not None and resume else {}
    kept = {i: found[k] for i, k in enumerate(keys) if k in found}
    log = _Journal(Path(journal), {keys[i]: row for i, row in kept.items()}) if journal is not None else None
    sink = _sink(out_dir, log, keys)
    to_run = [job for job in jobs_list if job.index not in kept]
    try:
        if not to_run:
            outcomes = []
        elif scheduler is not None:
            outcomes = _run_dask(to_run, scheduler, progress, sink)
        else:
            outcomes = _run_local(to_run, jobs, progress, sink)
    finally:
        if log is not None:
            log.close()
    outcomes += [_Outcome(index=i, row=dict(row)) for i, row in kept.items()]
    outcomes.sort(key=lambda o: o.index)
    report_paths = [o.row.get("report") for o in outcomes]
    columns: dict[str, None] = dict.fromkeys(LEADING_COLUMNS)
    for outcome in outcomes:
        columns.update(dict.fromkeys(outcome.row))
    rows = tuple({c: o.row.get(c) for c in columns} for o in outcomes)
    return BatchResult(columns=tuple(columns), rows=rows, reports=tuple(report_paths), warnings=tuple(warnings),
                       n_kept=len(kept), journal=None if journal is None else os.fspath(journal))
