"""Several least-squares solves run side by side, their model runs gathered into one batch (:class:`Lockstep`)."""

from __future__ import annotations

import threading
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

RowRunner = Callable[[NDArray[np.float64]], NDArray[np.float64]]
"""Residual rows of a batch of internal parameter vectors (B, p) → (B, n)."""
Judge = Callable[[dict[int, NDArray[np.float64]]], set[int]]
"""After each round: solve index → the rows it got; returns the solves to stop (they get :class:`Stopped`)."""


class Stopped(Exception):
    """Raised in a solve's request instead of handing it its rows: the judge stopped it (it cannot win)."""


class Lockstep:
    """Several least-squares solves (one per start) run side by side, their model runs gathered into one batch.

    Each solve runs in its own thread but only ever waits for residuals: a request waits until every solve still
    running has made one, and the last to ask runs the round for all of them (one batch, sorted by solve, so the
    batches are the same on every run) and wakes each of the others alone. A round thus costs one hand-over per
    solve, not a trip through a coordinating thread with every waiting thread woken at each request (on a loaded
    machine each wake-up waits for a core). A batched simulation costs about as much as a single one, so k starts
    cost about as much as the longest of them instead of their sum; each solve gets the residuals it would get alone.

    Parameters
    ----------
    run : residual rows of a batch of internal parameter vectors
    judge : optional; after every round it sees each running solve's rows and names the solves to stop, which then
        get :class:`Stopped` instead of their rows (decided on whole rounds only, so the outcome never depends on
        the order the threads run in)
    """

    def __init__(self, run: RowRunner, judge: Judge | None = None):
        self._run = run
        self._judge = judge
        self._lock = threading.Lock()
        self._wake: dict[int, threading.Condition] = {}
        self._pending: dict[int, NDArray[np.float64]] = {}
        self._results: dict[int, NDArray[np.float64] | BaseException] = {}
        self._live: set[int] = set()
        self._abort: BaseException | None = None  # set when the calling thread stops early (e.g. interrupted)

    def _take_round(self) -> tuple[list[int], list[NDArray[np.float64]]] | None:
        """With the lock held: the round's requests when every live solve has made one (they leave the queue)."""
        if not self._pending or len(self._pending) < len(self._live):
            return None
        order = sorted(self._pending)
        return order, [self._pending.pop(i) for i in order]

    def _run_round(self, order: list[int], batch: list[NDArray[np.float64]], caller: int | None) -> None:
        """Run one round's batch (lock not held), hand each solve its rows and wake the others."""
        parts: dict[int, NDArray[np.float64]] = {}
        stop: set[int] = set()
        try:
            rows = self._run(np.vstack(batch))
            first = 0
            for i, part in zip(order, batch, strict=True):
                parts[i] = rows[first : first + len(part)]
                first += len(part)
            if self._judge is not None:
                stop = self._judge(parts)
            outcome: BaseException | None = None
        except BaseException as exc:  # every waiting solve gets it; the calling thread raises it in the end
            outcome = exc
        with self._lock:
            for i in order:
                self._results[i] = outcome if outcome is not None else (Stopped() if i in stop else parts[i])
                if i != caller:
                    self._wake[i].notify()

    def _request(self, i: int, rows: NDArray[np.float64]) -> NDArray[np.float64]:
        with self._lock:
            if self._abort is not None:
                raise self._abort
            self._pending[i] = rows
            round_ = self._take_round()
            if round_ is None:
                while i not in self._results and self._abort is None:
                    self._wake[i].wait()
        if round_ is not None:  # the last to ask: run the round for all
            self._run_round(*round_, caller=i)
        with self._lock:
            out = self._results.pop(i) if i in self._results else self._abort
        assert out is not None
        if isinstance(out, BaseException):
            raise out
        return out

    def run(self, tasks: Sequence[Callable[[RowRunner], Any]]) -> list[Any]:
        """Run each task (given its residual runner) to its end; their results in task order."""
        outcomes: list[Any] = [None] * len(tasks)
        errors: list[BaseException | None] = [None] * len(tasks)

        def work(i: int) -> None:
            try:
                outcomes[i] = tasks[i](lambda rows: self._request(i, rows))
            except BaseException as exc:  # handed to the calling thread, raised there
                errors[i] = exc
            finally:
                with self._lock:
                    self._live.discard(i)
                    round_ = self._take_round()  # the others may all be waiting for this one to ask or end
                if round_ is not None:
                    self._run_round(*round_, caller=None)

        self._live = set(range(len(tasks)))
        self._wake = {i: threading.Condition(self._lock) for i in range(len(tasks))}
        threads = [threading.Thread(target=work, args=(i,), daemon=True) for i in range(len(tasks))]
        try:
            for t in threads:
                t.start()
            for t in threads:
                t.join()
        except BaseException as exc:  # interrupted: release the waiting solves (they end with it), then re-raise
            with self._lock:
                self._abort = exc
                for wake in self._wake.values():
                    wake.notify_all()
            raise
        for error in errors:
            if error is not None:
                raise error
        return outcomes
