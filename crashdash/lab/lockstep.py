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

    Each solve runs in its own thread but only ever waits for residuals; the calling thread collects one request
    from every solve still running, runs them as one batch (sorted by solve, so the batches are the same on every
    run) and hands the rows back. A batched simulation costs about as much as a single one, so k starts cost about
    as much as the longest of them instead of their sum; each solve gets the residuals it would get alone.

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
        self._cond = threading.Condition()
        self._pending: dict[int, NDArray[np.float64]] = {}
        self._results: dict[int, NDArray[np.float64] | BaseException] = {}
        self._live: set[int] = set()
        self._abort: BaseException | None = None  # set when the calling thread stops early (e.g. interrupted)

    def _request(self, i: int, rows: NDArray[np.float64]) -> NDArray[np.float64]:
        with self._cond:
            self._pending[i] = rows
            self._cond.notify_all()
            while i not in self._results and self._abort is None:
                self._cond.wait()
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
                with self._cond:
                    self._live.discard(i)
                    self._cond.notify_all()

        self._live = set(range(len(tasks)))
        threads = [threading.Thread(target=work, args=(i,), daemon=True) for i in range(len(tasks))]
        for t in threads:
            t.start()
        try:
            while True:
                with self._cond:
                    while self._live and len(self._pending) < len(self._live):
                        self._cond.wait()
                    if not self._live:
                        break
                    order = sorted(self._pending)
                    batch = [self._pending.pop(i) for i in order]
                try:
                    rows: NDArray[np.float64] | BaseException = self._run(np.vstack(batch))
                except Exception as exc:  # every waiting solve gets it; the calling thread raises it below
                    rows = exc
                parts: dict[int, NDArray[np.float64]] = {}
                if not isinstance(rows, BaseException):
                    first = 0
                    for i, part in zip(order, batch, strict=True):
                        parts[i] = rows[first : first + len(part)]
                        first += len(part)
                stop = self._judge(parts) if self._judge is not None and parts else set()
                with self._cond:
                    for i in order:
                        self._results[i] = rows if isinstance(rows, BaseException) else (
                            Stopped() if i in stop else parts[i])
                    self._cond.notify_all()
        except BaseException as exc:  # interrupted: release the waiting solves (they end with it), then re-raise
            with self._cond:
                self._abort = exc
                self._cond.notify_all()
            raise
        for t in threads:
            t.join()
        for error in errors:
            if error is not None:
                raise error
        return outcomes
