"""The memory-bounded cache of the crashdash app: one process-wide least-recently-used store of parsed records,
signals, analyses and trials, bounded by the bytes its values hold (``CRASHDASH_APP_CACHE_MB``).

Not a page. Knows nothing about tests or sessions: :mod:`pages._shelf` keys what it stores.
"""

from __future__ import annotations

import ctypes
import dataclasses
import functools
import math
import os
import threading
import types
from collections import OrderedDict
from collections.abc import Callable, Hashable, Mapping
from typing import Any

import numpy as np
import streamlit as st

CACHE_MB_ENV = "CRASHDASH_APP_CACHE_MB"
"""Environment variable: memory budget of the app's process-wide cache [MiB] (parsed records, signals, analyses)."""

DEFAULT_CACHE_MB = 512.0
"""Default of :data:`CACHE_MB_ENV` [MiB]."""


def cache_budget_bytes() -> int:
    """The cache's memory budget [bytes]: ``CRASHDASH_APP_CACHE_MB`` (read on every call), default 512 MiB."""
    text = os.environ.get(CACHE_MB_ENV, "").strip()
    try:
        value = float(text) if text else DEFAULT_CACHE_MB
    except ValueError:
        value = DEFAULT_CACHE_MB
    return int((value if math.isfinite(value) and value >= 0 else DEFAULT_CACHE_MB) * 1024 * 1024)


def deep_nbytes(obj: object, *, max_objects: int = 200_000) -> int:
    """Memory held by ``obj`` and everything it references [bytes], counting each object once.

    NumPy arrays count their buffer (a view counts the array that owns it), bytes and strings their length; the walk
    follows containers, dataclass and instance attributes, and the closures of functions (a record's channel loader
    keeps the parsed table in its closure), but never classes, modules or a function's globals. A good estimate, not
    an exact figure: interpreter overhead of small objects is left out.
    """
    seen: set[int] = set()
    stack = [obj]
    total = 0
    while stack and len(seen) < max_objects:
        item = stack.pop()
        if id(item) in seen or item is None or isinstance(item, (type, types.ModuleType, bool, int, float, complex)):
            continue
        seen.add(id(item))
        if isinstance(item, np.ndarray):
            owner = item
            while isinstance(owner.base, np.ndarray):
                owner = owner.base
            if owner is not item:
                stack.append(owner)
            elif item.dtype.hasobject:
                stack.extend(item.ravel().tolist())
                total += item.nbytes
            else:
                total += item.nbytes
        elif isinstance(item, (bytes, bytearray, str)):
            total += len(item)
        elif isinstance(item, memoryview):
            total += item.nbytes
        elif isinstance(item, Mapping):
            stack.extend(item.keys())
            stack.extend(item.values())
        elif isinstance(item, (list, tuple, set, frozenset)):
            stack.extend(item)
        elif isinstance(item, types.FunctionType):
            stack.extend(cell.cell_contents for cell in (item.__closure__ or ()) if _cell_filled(cell))
            stack.extend(item.__defaults__ or ())
            stack.extend((item.__kwdefaults__ or {}).values())
        elif isinstance(item, types.MethodType):
            stack.extend((item.__self__, item.__func__))
        elif isinstance(item, functools.partial):
            stack.extend((item.func, item.args, item.keywords))
        else:
            if hasattr(item, "__dict__"):
                stack.extend(vars(item).values())
            for slot in getattr(type(item), "__slots__", ()):
                stack.append(getattr(item, slot, None))
            if dataclasses.is_dataclass(item):
                stack.extend(getattr(item, f.name, None) for f in dataclasses.fields(item))
    return total


def _cell_filled(cell: types.CellType) -> bool:
    try:
        cell.cell_contents  # noqa: B018 - an empty cell raises
    except ValueError:
        return False
    return True


class ByteBudgetCache:
    """A process-wide least-recently-used cache bounded by the memory its values hold, not by their number.

    Shared by every session (values are never mutated, as with ``st.cache_resource``). Each value is sized once with
    :func:`deep_nbytes` when it is stored; storing a value evicts the least recently used ones until the total is
    within the budget. The newest value is always kept, even alone over the budget (else a large file would be
    re-read on every rerun). Two sessions asking for the same missing key compute it once (a lock per key); different
    keys compute side by side. Exceptions are not cached.

    Parameters
    ----------
    budget_bytes : returns the budget [bytes] (read at every store, so a setting can change it)
    """

    def __init__(self, budget_bytes: Callable[[], int]) -> None:
        self._budget = budget_bytes
        self._items: OrderedDict[Hashable, tuple[Any, int]] = OrderedDict()
        self._lock = threading.Lock()
        self._key_locks: dict[Hashable, threading.Lock] = {}
        self._total = 0

    @property
    def total_bytes(self) -> int:
        """Memory held by the stored values [bytes]."""
        return self._total

    def __len__(self) -> int:
        return len(self._items)

    def __contains__(self, key: Hashable) -> bool:
        return key in self._items

    def _hit(self, key: Hashable) -> tuple[bool, Any]:
        with self._lock:
            if key in self._items:
                self._items.move_to_end(key)
                return True, self._items[key][0]
            return False, None

    def get(self, key: Hashable, compute: Callable[[], Any], *, spinner: str | None = None) -> Any:
        """The value for ``key``, computed by ``compute()`` (under ``spinner`` text, when given) on a miss."""
        found, value = self._hit(key)
        if found:
            return value
        with self._lock:
            key_lock = self._key_locks.setdefault(key, threading.Lock())
        with key_lock:
            found, value = self._hit(key)
            if found:
                return value
            try:
                if spinner:
                    with st.spinner(spinner):
                        value = compute()
                else:
                    value = compute()
            finally:
                with self._lock:
                    self._key_locks.pop(key, None)
            self.put(key, value)
            return value

    def put(self, key: Hashable, value: Any) -> None:
        """Store ``value`` under ``key`` and evict the least recently used values beyond the budget."""
        size = deep_nbytes(value)
        with self._lock:
            if key in self._items:
                self._total -= self._items.pop(key)[1]
            self._items[key] = (value, size)
            self._total += size
            budget = self._budget()
            while self._total > budget and len(self._items) > 1:
                _, (_, old) = self._items.popitem(last=False)
                self._total -= old

    def clear(self) -> None:
        """Forget every value."""
        with self._lock:
            self._items.clear()
            self._total = 0


@functools.cache
def _libc_malloc_trim() -> Callable[[int], int] | None:
    """glibc's ``malloc_trim``, or ``None`` on another C library (musl, macOS)."""
    try:  # the symbols the process has loaded: glibc's when it is the C library
        trim = ctypes.CDLL(None).malloc_trim
    except (OSError, AttributeError):
        return None
    trim.argtypes, trim.restype = [ctypes.c_size_t], ctypes.c_int
    return trim


def trim_allocator() -> bool:
    """Give the C allocator's free memory back to the system (glibc ``malloc_trim(0)``).

    Freed NumPy buffers and bytes of a parsed upload are free memory of the process, not of the system, until the
    allocator returns them; glibc keeps much of it in its arenas and returns it only when asked. A few milliseconds;
    called after an upload is parsed and when a session disconnects.

    Returns
    -------
    ``True`` when the allocator was asked (glibc), ``False`` when this C library has no ``malloc_trim``.
    """
    trim = _libc_malloc_trim()
    if trim is None:
        return False
    trim(0)
    return True


@st.cache_resource
def app_cache() -> ByteBudgetCache:
    """The one cache of the server process (parsed records, signals, analyses, occupant responses)."""
    return ByteBudgetCache(cache_budget_bytes)
