"""Parse-once and analysis caches of the crashdash app, and the active test (read, activated, analysed).

Not a page. A test is read once per (test id, units) and analysed once per set of inputs; pages ask for
:func:`active_record`, :func:`active_signal`, :func:`current_analysis` and never call the readers themselves.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import math
import os
import re
import threading
import types
from collections import OrderedDict
from collections.abc import Callable, Hashable, Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol, runtime_checkable

import numpy as np
import streamlit as st

from crashdash import datadir
from crashdash.analysis import Analysis, analyze_record
from crashdash.channels import choose_vehicle_channels
from crashdash.errors import CrashDataError
from crashdash.models.occupant import OccupantResponse, simulate_occupant
from crashdash.pulse import ProcessedPulse
from crashdash.readers import read_crash_bytes, read_crash_file
from crashdash.record import CrashRecord, Signal
from crashdash.units import KMH_PER_MPS
from pages import _state

ROOT = Path(__file__).resolve().parent.parent
SAMPLES_DIR = ROOT / "samples"
DATA_DIR_ENV = datadir.DATA_DIR_ENV
"""Environment variable naming a server folder of test files to browse (the Docker image sets /data)."""


# ---------------------------------------------------------------------------------------------------- the cache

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


@st.cache_resource
def app_cache() -> ByteBudgetCache:
    """The one cache of the server process (parsed records, signals, analyses, occupant responses)."""
    return ByteBudgetCache(cache_budget_bytes)


# ---------------------------------------------------------------------------------------------------- reading


def files_digest(files: Mapping[str, bytes]) -> str:
    """A stable id for a set of uploaded files: SHA-256 over their sorted names and contents."""
    h = hashlib.sha256()
    for name in sorted(files):
        h.update(name.encode("utf-8", "replace") + b"\0")
        h.update(hashlib.sha256(files[name]).digest())
    return h.hexdigest()[:16]


_CLI_HINTS = (
    (re.compile(r"pass --time-unit [^ ]+ \(time_unit= in Python\)"),
     "choose it under **Time unit if the file does not say** on Test data"),
    (re.compile(r"pass --accel-unit [^ ]+ \(accel_unit= in Python\)"),
     "choose it under **Acceleration unit if the file does not say** on Test data"),
    (re.compile(r"give it with --mass KG"), "enter it in the sidebar (Test mass)"),
    (re.compile(r"give it with --v0 M_S or --v0-kmh KMH"), "enter it in the sidebar (Impact speed)"),
)

_MARKDOWN_ACTIVE = re.compile(r"([\\`*_\[\]<>#|~$:&!{}])")
_BLOCK_START = re.compile(r"^(\s*)([-+=>]|\d+[.)])")


def md_text(text: object) -> str:
    """Any user- or file-supplied text (a file name, title, channel name, metadata value, message) for a Markdown
    element, shown literally: no HTML, no link or image, no emphasis, colour or icon directive, no LaTeX.

    Every character Streamlit's Markdown acts on is backslash-escaped and line breaks become spaces (so the text can
    never start a block of its own). Use it for every such string given to ``st.markdown``, ``st.caption``,
    ``st.error``/``st.warning``/``st.info``, widget labels and ``st.metric`` values.
    """
    flat = re.sub(r"\s+", " ", str(text))
    return _BLOCK_START.sub(lambda m: m.group(1) + "".join("\\" + ch if not ch.isdigit() else ch
                                                            for ch in m.group(2)),
                            _MARKDOWN_ACTIVE.sub(r"\\\1", flat))


def shown_name(path: str | os.PathLike[str]) -> str:
    """What the app shows of a server path: the file (or folder) name only, never where it is on the server."""
    return Path(path).name or str(path)


def _strip_server_paths(message: str) -> str:
    for root in (data_dir(), SAMPLES_DIR, ROOT):
        if root is not None:
            message = message.replace(str(root) + os.sep, "").replace(str(root), "the folder")
    return message


def app_message(message: str) -> str:
    """A crashdash message as safe Markdown, its command-line fix (``pass --accel-unit …``) replaced by the app's
    widget for it. The message text itself (which may quote file and channel names) is escaped with :func:`md_text`,
    and the server's own folders (data folder, samples, the app) are cut from paths in it: users see file names.
    """
    message = _strip_server_paths(message)
    spans: list[tuple[int, int, str]] = []
    for pattern, replacement in _CLI_HINTS:
        spans += [(m.start(), m.end(), replacement) for m in pattern.finditer(message)]
    out, at = [], 0
    for start, end, replacement in sorted(spans):
        if start < at:
            continue
        out += [md_text(message[at:start]), replacement]
        at = end
    out.append(md_text(message[at:]))
    return "".join(out)


def _unit(value: str) -> str | None:
    return None if value in (None, "auto") else value


_READING = "Reading the file…"


def _mtime(path: Path, *, max_entries: int = 20_000) -> float:
    """Latest modification time of a file, or of a test folder and its files two levels deep [s since the epoch].

    Links are not followed and the walk stops after ``max_entries``: a folder linking to a large tree costs nothing.
    """
    latest = path.stat().st_mtime
    if not path.is_dir():
        return latest
    stack, seen = [(path, 0)], 0
    while stack and seen < max_entries:
        folder, depth = stack.pop()
        try:
            with os.scandir(folder) as entries:
                for entry in entries:
                    seen += 1
                    info = entry.stat(follow_symlinks=False)
                    latest = max(latest, info.st_mtime)
                    if entry.is_dir(follow_symlinks=False) and depth < 2:
                        stack.append((Path(entry.path), depth + 1))
        except OSError:
            continue
    return latest


def _read_test(test: Mapping[str, Any], time_unit: str | None, accel_unit: str | None) -> CrashRecord:
    if test["kind"] == "upload":
        files = test["files"]
        return app_cache().get(("record", test["id"], time_unit, accel_unit),
                               lambda: read_crash_bytes(dict(files), time_unit=time_unit, accel_unit=accel_unit),
                               spinner=_READING)
    if test["kind"] == "folder":  # resolved inside the data folder on every read: a link swapped later is refused
        folder = data_dir()
        if folder is None:
            raise CrashDataError(f"The server's data folder ({DATA_DIR_ENV}) is gone; load another test.")
        entry = test["entry"]
        path = datadir.resolve_in_data_folder(folder, entry)
        return app_cache().get(("record", "folder", str(path), _mtime(path), time_unit, accel_unit),
                               lambda: datadir.read_data_entry(folder, entry, time_unit=time_unit,
                                                               accel_unit=accel_unit), spinner=_READING)
    path = Path(test["path"])
    return app_cache().get(("record", str(path), _mtime(path), time_unit, accel_unit),
                           lambda: read_crash_file(path, time_unit=time_unit, accel_unit=accel_unit), spinner=_READING)


def read_active(test: Mapping[str, Any]) -> CrashRecord:
    """The record of ``test`` with the session's unit choices (cached; raises CrashDataError)."""
    return _read_test(test, _unit(st.session_state["time_unit"]), _unit(st.session_state["accel_unit"]))


_NOT_SAMPLES = {".py", ".pyc", ".md", ".rst", ".toml"}


def list_samples() -> list[Path]:
    """The bundled samples (files and EV5 folders in ``samples/``), sorted by name."""
    if not SAMPLES_DIR.is_dir():
        return []
    return sorted((p for p in SAMPLES_DIR.iterdir()
                   if not p.name.startswith((".", "_")) and p.suffix.lower() not in _NOT_SAMPLES),
                  key=lambda p: (p.is_dir(), p.name))


def data_dir() -> Path | None:
    """The server folder of test files named by ``CRASHDASH_DATA_DIR`` (resolved), when it exists."""
    return datadir.data_folder()


def folder_entry_files(name: str) -> datadir.EntryFiles:
    """The bytes of a data-folder test by its name, every file confined to the folder
    (:func:`crashdash.datadir.data_entry_files`; links out of it and devices are refused with one line)."""
    folder = data_dir()
    if folder is None:
        raise CrashDataError(f"The server's data folder ({datadir.DATA_DIR_ENV}) is gone; load another test.")
    return datadir.data_entry_files(folder, name)


def list_data_dir() -> list[Path]:
    """The test files and folders the server data folder lets users read (one level, by name): links out of the
    folder and anything that is not a regular file or a folder are left out (:mod:`crashdash.datadir`)."""
    folder = data_dir()
    return [] if folder is None else datadir.list_data_folder(folder)


def load_first_sample() -> None:
    """On a fresh session, make the first bundled sample that reads the active test."""
    if st.session_state["test"] is None and not st.session_state.get("samples_tried"):
        st.session_state["samples_tried"] = True
        for sample in list_samples():  # the first sample that reads
            if activate_path(sample, kind="sample") is None:
                break


def _make_active(test: dict[str, Any], record: CrashRecord) -> None:
    st.session_state["test"] = test
    st.session_state["load_error"] = None
    st.session_state["pulse_channels"] = None  # a new test starts with crashdash's choice of pulse channels
    try:  # the channel shown is the first of that choice (the default channel where there is no left/right mean)
        st.session_state["channel"] = choose_vehicle_channels(record).channels[0]
    except CrashDataError:
        st.session_state["channel"] = record.default_channel
    meta = record.metadata
    # A file without them keeps the sidebar's values, which then belong to the previous test: say so (not silently).
    # A value outside the sidebar's limits (a unit slip in the metadata, most likely) is not taken either.
    rejected: list[str] = []
    mass_range, v0_range = _state.MASS_RANGE_KG, _state.V0_RANGE_KMH
    mass = meta.mass_kg
    if mass is not None and mass_range[0] <= mass <= mass_range[1]:
        st.session_state["mass_kg"] = float(mass)
        st.session_state["mass_source"] = "file"
    else:
        st.session_state["mass_source"] = "not_in_file"
        if mass is not None:
            rejected.append(f"test mass {mass:g} kg")
    v0_kmh = None if meta.impact_speed_mps is None else float(meta.impact_speed_mps) * KMH_PER_MPS
    if v0_kmh is not None and v0_range[0] <= v0_kmh <= v0_range[1]:
        st.session_state["v0_kmh"] = v0_kmh  # unrounded: the analysis must use the file's value, as the CLI does
        st.session_state["v0_source"] = "file"
    else:
        st.session_state["v0_source"] = "not_in_file"
        if v0_kmh is not None:
            rejected.append(f"impact speed {v0_kmh:g} km/h")
    st.session_state["rejected_inputs"] = rejected
    st.session_state["kelvin_for"] = None
    st.session_state["maxwell_for"] = None


def _fail(label: str, exc: Exception) -> str:
    if isinstance(exc, CrashDataError):
        message = app_message(str(exc))
    else:  # a reader bug must not end the session either
        message = app_message(f"{label} could not be read ({type(exc).__name__}: {exc}). This is a crashdash bug; "
                              "please report it.")
    st.session_state["load_error"] = message
    return message


def activate_files(files: Mapping[str, bytes], *, label: str) -> str | None:
    """Parse uploaded files and make them the active test.

    Returns ``None`` on success, else the one-line error (also kept in ``st.session_state["load_error"]``); the
    previous active test stays active on error.
    """
    files = {str(name): bytes(data) for name, data in files.items()}
    test = {"kind": "upload", "id": files_digest(files), "label": label, "files": files, "path": None}
    try:
        record = _read_test(test, None, None)
    except Exception as exc:  # noqa: BLE001 - shown to the user, session continues
        return _fail(label, exc)
    st.session_state["time_unit"] = "auto"
    st.session_state["accel_unit"] = "auto"
    _make_active(test, record)
    return None


def activate_folder_entry(name: str) -> str | None:
    """Read a test file or folder of the server's data folder by its name and make it the active test.

    The name is resolved inside the folder (:func:`crashdash.datadir.resolve_in_data_folder`) each time the test is
    read; users only ever see the name, never where the folder is on the server.
    """
    shown = shown_name(name)
    try:
        folder = data_dir()
        if folder is None:
            raise CrashDataError(f"The server's data folder ({DATA_DIR_ENV}) is gone; load another test.")
        # "path" (never shown) is where the report hashes the input files from
        path = str(datadir.resolve_in_data_folder(folder, name))
        test = {"kind": "folder", "id": f"folder:{name}", "label": shown, "files": None, "path": path, "entry": name}
        record = _read_test(test, None, None)
    except Exception as exc:  # noqa: BLE001
        return _fail(shown, exc)
    st.session_state["time_unit"] = "auto"
    st.session_state["accel_unit"] = "auto"
    _make_active(test, record)
    return None


def activate_path(path: Path, *, kind: str) -> str | None:
    """Read a bundled sample (or, with ``kind="folder"``, a data-folder entry) and make it the active test."""
    if kind == "folder":
        return activate_folder_entry(Path(path).name)
    test = {"kind": kind, "id": f"{kind}:{path}", "label": path.name, "files": None, "path": str(path)}
    try:
        record = _read_test(test, None, None)
    except Exception as exc:  # noqa: BLE001
        return _fail(path.name, exc)
    st.session_state["time_unit"] = "auto"
    st.session_state["accel_unit"] = "auto"
    _make_active(test, record)
    return None


@runtime_checkable
class UploadedLike(Protocol):
    name: str

    def getvalue(self) -> bytes: ...


def _upload_id(item: UploadedLike) -> Hashable:
    """Identity of one file in the uploader: Streamlit's ``file_id`` (each upload gets a new one), else name + hash."""
    file_id = getattr(item, "file_id", None)
    return file_id if file_id else (item.name, hashlib.sha256(item.getvalue()).hexdigest())


def handle_upload(uploaded: Iterable[UploadedLike] | UploadedLike | None) -> str | None:
    """What the uploader does with its files: read the *newly added* ones together and make them the active test.

    The uploader keeps every file the user added until they remove it. Only the files added since the last change
    are read (one file, an EV5 set or a zip selected together), so a new upload is the active test on its own even
    after a bad upload or a file that fails later; removing a file (×) changes nothing, and clearing the uploader
    clears its error. ``st.session_state["upload_seen"]`` holds the identities of the files already handled.

    Parameters
    ----------
    uploaded : the value of ``st.file_uploader(accept_multiple_files=True)`` (objects with ``name``, ``getvalue()``
        and, from Streamlit, ``file_id``)

    Returns
    -------
    ``None`` on success or when nothing new was uploaded, else the one-line error message.
    """
    if uploaded is None:
        return None
    items: list[UploadedLike] = ([uploaded] if isinstance(uploaded, UploadedLike)  # one file
                                 else list(uploaded))
    seen = set(st.session_state.get("upload_seen") or ())
    ids = [_upload_id(f) for f in items]
    st.session_state["upload_seen"] = tuple(ids)
    if not items:  # the uploader was cleared: its error no longer applies
        st.session_state["load_error"] = None
        return None
    new = [f for f, i in zip(items, ids, strict=True) if i not in seen]
    if not new:  # a file was removed: the active test stays
        return None
    files = {f.name: f.getvalue() for f in new}
    label = new[0].name if len(new) == 1 else f"{new[0].name} + {len(new) - 1} more"
    return activate_files(files, label=label)


def on_upload() -> None:
    """``on_change`` callback of the uploader (runs before the script, so the sidebar sees the new test)."""
    handle_upload(st.session_state.get("uploader"))


# ---------------------------------------------------------------------------------------------------- the active test


@dataclass(frozen=True)
class Active:
    """The active test as the pages see it."""

    test: Mapping[str, Any]
    record: CrashRecord
    channel: str


def active_record() -> Active | None:
    """The active record (parsed once, cached), or ``None`` after showing why there is none."""
    test = st.session_state.get("test")
    if test is None:
        st.info("No test loaded yet: open **Test data** and upload a file or pick a sample.")
        return None
    try:
        record = read_active(test)
    except CrashDataError as exc:
        st.error(app_message(str(exc)))
        return None
    channel = st.session_state.get("channel")
    if channel not in record.channel_names():
        channel = record.default_channel
        st.session_state["channel"] = channel
    return Active(test=test, record=record, channel=channel)


def signal_of(test: Mapping[str, Any], record: CrashRecord, channel: str) -> Signal:
    """The samples of ``channel`` of the active ``test`` (cached; raises CrashDataError)."""
    key = ("signal", test["id"], st.session_state["time_unit"], st.session_state["accel_unit"], channel)
    return app_cache().get(key, lambda: record.signal(channel))


def active_signal(active: Active) -> Signal | None:
    """The chosen channel's samples (SI), or ``None`` after showing the error."""
    try:
        return signal_of(active.test, active.record, active.channel)
    except CrashDataError as exc:
        st.error(app_message(str(exc)))
        return None


def current_analysis() -> Analysis | None:
    """The full analysis of the active test with the current settings (cached), or ``None`` after an error."""
    active = active_record()
    if active is None:
        return None
    try:
        s = st.session_state
        settings, mass_kg, v0 = _state.pulse_settings(), float(s["mass_kg"]), _state.v0_mps()
        slack_m, restraint_hz = float(s["slack_m"]), float(s["restraint_hz"])
        chosen = tuple(s.get("pulse_channels") or ()) or None  # None: crashdash.channels chooses (mean L/R)
        key = ("analysis", active.test["id"], s["time_unit"], s["accel_unit"], chosen, mass_kg, v0,
               repr(settings), slack_m, restraint_hz)
        record, channel = active.record, chosen
        return app_cache().get(key, lambda: analyze_record(record, channel=channel, mass_kg=mass_kg, v0_mps=v0,
                                                           settings=settings, slack_m=slack_m,
                                                           restraint_hz=restraint_hz),
                               spinner="Processing the pulse and fitting the models…")
    except CrashDataError as exc:
        st.error(app_message(str(exc)))
        return None


def require_analysis() -> Analysis:
    """The current analysis, or stop the page (after the error is shown)."""
    result = current_analysis()
    if result is None:
        st.stop()
    return result


def occupant_response(pulse: ProcessedPulse, *, slack_m: float, restraint_hz: float) -> OccupantResponse:
    """Time-domain occupant response to the current pulse from contact on (cached per analysis, δ and f)."""

    def simulate() -> OccupantResponse:
        after = pulse.time_s >= 0.0
        return simulate_occupant(pulse.time_s[after], pulse.accel_mps2[after], v0_mps=pulse.v0_mps, slack_m=slack_m,
                                 restraint_hz=restraint_hz)

    return app_cache().get(("occupant", _state.analysis_key(), slack_m, restraint_hz), simulate,
                           spinner="Simulating the occupant…")
