"""The shelf of loaded tests of a session and the active one: reading (parse once), loading, switching, analysing.

Not a page. A session keeps several loaded tests (the shelf, drawn in the sidebar); one is active. Each test on the
shelf keeps its own settings, the :data:`pages._state.PER_TEST_KEYS` (channel, units, mass and speed, CFC, sign,
contact, the sliders of the model pages and the Model lab's history): switching the active test stores them with the
test it leaves and restores those of the test it goes to, so nothing of another test is lost or carried over. A test
is read once per (test, units) and analysed once per set of inputs in the memory-bounded cache
(:mod:`pages._memcache`); pages ask for :func:`active_record`, :func:`active_signal`, :func:`current_analysis` and
never call the readers themselves.

The shelf's API (for pages that work with several loaded tests, e.g. the Model lab's "validate on"):

* :func:`active_key` ``-> str | None``: the stable key of the active test (its id: the SHA-256 of an upload's files,
  ``sample:…`` or ``folder:…``); it stays the same for as long as the test is on the shelf and when it is loaded
  again. Key per-test page state (a lab session) by it.
* :func:`entries` ``-> tuple[ShelfEntry, ...]`` (``key``, ``label``, ``kind``, ``active``), in loading order;
  :func:`others` the same without the active test.
* :func:`settings_of` ``(key) -> Mapping``: a loaded test's own settings (:data:`pages._state.PER_TEST_KEYS`).
* :func:`analysis_of` ``(key) -> Analysis`` and :func:`processed_pulse` ``(key) -> ProcessedPulse``: a loaded test
  analysed with its own settings (cached; raises :class:`~crashdash.errors.CrashDataError`, e.g. while it has no
  mass or speed).
* :func:`switch_to` ``(key)`` and :func:`remove` ``(key)``: widget callbacks.

Memory is bounded: the shelf holds at most :data:`SHELF_LIMIT` tests (the oldest one that is not active leaves
first), an upload's bytes are held once (by its shelf entry: the uploader is emptied and Streamlit's copy released
as soon as the files are read, :func:`on_upload`), parsed records live only in the bounded cache, and when a session
disconnects its uploads' bytes move from its shelf into that cache (:func:`release_uploads`): a closed session keeps
no bytes outside ``CRASHDASH_APP_CACHE_MB``. After an upload is parsed and when a session's uploads are released the
C allocator is asked to return freed memory (:func:`pages._memcache.trim_allocator`).
"""

from __future__ import annotations

import hashlib
import os
from collections.abc import Hashable, Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol, runtime_checkable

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
from pages._memcache import ByteBudgetCache, app_cache, trim_allocator
from pages._text import SAMPLES_DIR, app_message, md_text, shown_name

DATA_DIR_ENV = datadir.DATA_DIR_ENV
"""Environment variable naming a server folder of test files to browse (the Docker image sets /data)."""

SHELF_LIMIT = 6
"""Tests a session keeps loaded at most (each upload's bytes are held by its entry)."""


# ---------------------------------------------------------------------------------------------------- reading


def files_digest(files: Mapping[str, bytes]) -> str:
    """A stable id for a set of uploaded files: SHA-256 over their sorted names and contents."""
    h = hashlib.sha256()
    for name in sorted(files):
        h.update(name.encode("utf-8", "replace") + b"\0")
        h.update(hashlib.sha256(files[name]).digest())
    return h.hexdigest()[:16]


def _unit(value: str | None) -> str | None:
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
        files = _upload_files(test)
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


def _upload_files(test: Mapping[str, Any]) -> Mapping[str, bytes]:
    """An upload's bytes: its shelf entry holds them while the session is connected; a session that was away finds
    them in the bounded cache (:func:`release_uploads`) and its entry takes them back (raises CrashDataError when the
    cache needed the room meanwhile)."""
    files = test.get("files")
    if files is None:
        def gone() -> Mapping[str, bytes]:
            raise CrashDataError(f"{test['label']} is no longer in the server's memory (the session was away and "
                                 "other tests needed the room); upload it again.")

        files = app_cache().get(("upload", test["id"]), gone)
        if isinstance(test, dict):
            test["files"] = files
    return files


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


# ---------------------------------------------------------------------------------------------------- the shelf


@dataclass(frozen=True)
class ShelfEntry:
    """One loaded test as the shelf lists it.

    Attributes
    ----------
    key : the test's stable key (:func:`active_key` of it while active)
    label : its name as shown (a file name, never a server path; shown as text)
    kind : ``"sample"``, ``"upload"`` or ``"folder"``
    active : whether it is the active test
    """

    key: str
    label: str
    kind: str
    active: bool


def _shelf() -> dict[str, dict[str, Any]]:
    return st.session_state["shelf"]


def active_key() -> str | None:
    """The stable key of the active test (its id), ``None`` when no test is loaded."""
    test = st.session_state.get("test")
    return None if test is None else str(test["id"])


def entries() -> tuple[ShelfEntry, ...]:
    """The loaded tests, in the order they were loaded."""
    active = active_key()
    return tuple(ShelfEntry(key=k, label=str(e["test"]["label"]), kind=str(e["test"]["kind"]), active=k == active)
                 for k, e in _shelf().items())


def others() -> tuple[ShelfEntry, ...]:
    """The loaded tests other than the active one."""
    return tuple(e for e in entries() if not e.active)


def settings_of(key: str) -> Mapping[str, Any]:
    """A loaded test's own settings (:data:`pages._state.PER_TEST_KEYS`); the live ones for the active test."""
    if key == active_key():
        return {k: st.session_state[k] for k in _state.PER_TEST_KEYS}
    try:
        return _shelf()[key]["state"]
    except KeyError:
        raise CrashDataError("That test is no longer loaded; load it again.") from None


def _stash() -> None:
    """Keep the active test's settings with its shelf entry (before another test becomes active)."""
    key = active_key()
    if key is not None and key in _shelf():
        _shelf()[key]["state"] = {k: st.session_state[k] for k in _state.PER_TEST_KEYS}


def _restore(key: str) -> None:
    entry = _shelf()[key]
    for k, v in entry["state"].items():
        st.session_state[k] = v
    st.session_state["test"] = entry["test"]
    st.session_state["load_error"] = None


def switch_to(key: str) -> None:
    """Make the loaded test ``key`` the active one, with its own settings (a widget callback)."""
    if key == active_key() or key not in _shelf():
        return
    _stash()
    _restore(key)


def remove(key: str) -> None:
    """Take a test off the shelf (its bytes go with it); removing the active test activates the latest other one."""
    if key not in _shelf():
        return
    if key == active_key():
        rest = [k for k in _shelf() if k != key]
        if not rest:
            return  # the only test stays: a session always has one once it had one
        switch_to(rest[-1])
    del _shelf()[key]


def _trim() -> None:
    shelf, active = _shelf(), active_key()
    while len(shelf) > SHELF_LIMIT:
        oldest = next(k for k in shelf if k != active)
        del shelf[oldest]


def _new_test_state(record: CrashRecord) -> dict[str, Any]:
    """The settings a newly loaded test starts with: the defaults, its channel, and its mass and speed from the file
    (none when the file does not state them or states a value out of range: never another test's)."""
    state = _state.defaults_of_a_test()
    try:  # the channel shown is the first of crashdash's pulse channels (the default channel without a L/R mean)
        state["channel"] = choose_vehicle_channels(record).channels[0]
    except CrashDataError:
        state["channel"] = record.default_channel
    meta, rejected = record.metadata, []
    (m_lo, m_hi), (v_lo, v_hi) = _state.MASS_RANGE_KG, _state.V0_RANGE_KMH
    mass = meta.mass_kg
    if mass is not None and m_lo <= mass <= m_hi:
        state["mass_kg"], state["mass_source"] = float(mass), "file"
    elif mass is not None:  # a unit slip in the metadata, most likely
        rejected.append(f"test mass {mass:g} kg")
    v0_kmh = None if meta.impact_speed_mps is None else float(meta.impact_speed_mps) * KMH_PER_MPS
    if v0_kmh is not None and v_lo <= v0_kmh <= v_hi:
        state["v0_kmh"], state["v0_source"] = v0_kmh, "file"  # unrounded: the analysis uses the file's value
    elif v0_kmh is not None:
        rejected.append(f"impact speed {v0_kmh:g} km/h")
    dropped = set(getattr(meta, "out_of_range", ()))  # the reader dropped them already, out of range
    if "mass_kg" in dropped and mass is None:
        rejected.append("a test mass")
    if "impact_speed_mps" in dropped and v0_kmh is None:
        rejected.append("an impact speed")
    state["rejected_inputs"] = tuple(rejected)
    return state


def _make_active(test: dict[str, Any], record: CrashRecord) -> None:
    """Put a read test on the shelf (or go back to it, with its settings, when it is loaded already) and activate
    it."""
    key = str(test["id"])
    _stash()
    if key not in _shelf():
        _shelf()[key] = {"test": test, "state": _new_test_state(record)}
    elif _shelf()[key]["test"].get("files") is None and test.get("files") is not None:
        _shelf()[key]["test"]["files"] = test["files"]  # uploaded again after its bytes left (release_uploads)
    _restore(key)
    _trim()


def _fail(label: str, exc: Exception) -> str:
    if isinstance(exc, CrashDataError):
        message = app_message(exc)
    else:  # a reader bug must not end the session either
        message = app_message(f"{label} could not be read ({type(exc).__name__}: {exc}). This is a crashdash bug; "
                              "please report it.")
    st.session_state["load_error"] = message
    return message


def _activate(test: dict[str, Any], label: str) -> str | None:
    try:
        record = _read_test(test, None, None)  # a new test is read with the units the file states
    except Exception as exc:  # noqa: BLE001 - shown to the user, session continues
        return _fail(label, exc)
    _make_active(test, record)
    return None


def activate_files(files: Mapping[str, bytes], *, label: str) -> str | None:
    """Parse uploaded files and make them the active test (added to the shelf).

    Returns ``None`` on success, else the one-line error (also kept in ``st.session_state["load_error"]``); the
    previous active test stays active on error.
    """
    files = {str(name): bytes(data) for name, data in files.items()}
    return _activate({"kind": "upload", "id": files_digest(files), "label": label, "files": files, "path": None},
                     label)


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
    except Exception as exc:  # noqa: BLE001
        return _fail(shown, exc)
    return _activate({"kind": "folder", "id": f"folder:{name}", "label": shown, "files": None, "path": path,
                      "entry": name}, shown)


def activate_path(path: Path, *, kind: str) -> str | None:
    """Read a bundled sample (or, with ``kind="folder"``, a data-folder entry) and make it the active test."""
    if kind == "folder":
        return activate_folder_entry(Path(path).name)
    return _activate({"kind": kind, "id": f"{kind}:{path}", "label": path.name, "files": None, "path": str(path)},
                     path.name)


def load_first_sample() -> None:
    """On a fresh session, make the first bundled sample that reads the active test."""
    if st.session_state["test"] is None and not st.session_state.get("samples_tried"):
        st.session_state["samples_tried"] = True
        for sample in list_samples():  # the first sample that reads
            if activate_path(sample, kind="sample") is None:
                break


# ---------------------------------------------------------------------------------------------------- uploads


@runtime_checkable
class UploadedLike(Protocol):
    name: str

    def getvalue(self) -> bytes: ...


def uploader_key() -> str:
    """The widget key of the Test data uploader: a fresh one after each upload, so the uploader is empty again and
    the files it held are released (the shelf keeps the test)."""
    return f"uploader:{st.session_state['uploader_n']}"


def handle_upload(uploaded: Iterable[UploadedLike] | UploadedLike | None) -> str | None:
    """What the uploader does with its files: read them together (one file, an EV5 set or a zip) and make them the
    active test, added to the shelf.

    Parameters
    ----------
    uploaded : the value of ``st.file_uploader(accept_multiple_files=True)`` (objects with ``name`` and
        ``getvalue()``)

    Returns
    -------
    ``None`` on success or when nothing was uploaded, else the one-line error message.
    """
    if uploaded is None:
        return None
    items: list[UploadedLike] = [uploaded] if isinstance(uploaded, UploadedLike) else list(uploaded)
    if not items:  # the uploader was cleared: its error no longer applies
        st.session_state["load_error"] = None
        return None
    files = {f.name: f.getvalue() for f in items}
    label = items[0].name if len(items) == 1 else f"{items[0].name} + {len(items) - 1} more"
    return activate_files(files, label=label)


def _release(uploaded: Iterable[UploadedLike] | UploadedLike | None) -> None:
    """Drop Streamlit's own copy of uploaded files (its in-memory upload store keeps a file until the browser removes
    it or the session ends; Streamlit's chat input releases its files the same way)."""
    from streamlit.runtime.memory_uploaded_file_manager import MemoryUploadedFileManager
    from streamlit.runtime.scriptrunner import get_script_run_ctx

    ctx = get_script_run_ctx()
    if uploaded is None or ctx is None or not isinstance(ctx.uploaded_file_mgr, MemoryUploadedFileManager):
        return
    for item in [uploaded] if isinstance(uploaded, UploadedLike) else list(uploaded):
        file_id: Hashable | None = getattr(item, "file_id", None)
        if isinstance(file_id, str):
            ctx.uploaded_file_mgr.remove_file(session_id=ctx.session_id, file_id=file_id)


def on_upload(key: str) -> None:
    """``on_change`` callback of the uploader ``key`` (runs before the script, so the sidebar sees the new test): read
    the files, release what the uploader holds, give the next run a fresh, empty uploader and hand the memory freed
    (the upload's parsing, the values the cache evicted) back to the system."""
    uploaded = st.session_state.get(key)
    handle_upload(uploaded)
    _release(uploaded)
    st.session_state.pop(key, None)
    st.session_state["uploader_n"] = int(st.session_state["uploader_n"]) + 1
    del uploaded
    trim_allocator()


# ---------------------------------------------------------------------------------------------------- a session's end


class SessionUploads:
    """What a session's disconnect releases: its shelf (the dict in its state) and the cache its uploads go to.

    Parameters
    ----------
    shelf : the session's ``st.session_state["shelf"]``
    cache : the app's cache (:func:`pages._memcache.app_cache`)
    """

    __slots__ = ("cache", "shelf")

    def __init__(self, shelf: dict[str, dict[str, Any]], cache: ByteBudgetCache) -> None:
        self.shelf = shelf
        self.cache = cache


def release_uploads(held: SessionUploads) -> None:
    """A session disconnected: move its uploads' bytes from its shelf into the bounded cache.

    Streamlit keeps a disconnected session's state for a reconnect (``server.disconnectedSessionTTL``, and in
    practice until a later disconnect reaps it), so bytes left on its shelf would be held outside every budget. In
    the cache they count in ``CRASHDASH_APP_CACHE_MB`` beside the parsed records; a session that comes back takes
    them back on its next read (:func:`_upload_files`), unless the cache needed the room meanwhile. Runs on
    Streamlit's server thread (the ``on_release`` of a session-scoped resource): it touches only the shelf it was
    given, never ``st.session_state``.
    """
    for entry in list(held.shelf.values()):
        test = entry.get("test")
        if isinstance(test, dict) and test.get("kind") == "upload" and test.get("files") is not None:
            held.cache.put(("upload", test["id"]), test["files"])
            test["files"] = None
    trim_allocator()


@st.cache_resource(scope="session", on_release=release_uploads, show_spinner=False)
def _session_uploads(shelf_id: int, _shelf: dict[str, dict[str, Any]]) -> SessionUploads:
    """This session's :class:`SessionUploads` (one per shelf dict, ``shelf_id`` its ``id``): Streamlit drops a session's
    resources when it disconnects and calls :func:`release_uploads` with it."""
    return SessionUploads(_shelf, app_cache())


def hold_session_uploads() -> None:
    """Have this session's disconnect release its uploads (:func:`release_uploads`); app.py calls it on every run."""
    from streamlit.runtime.scriptrunner import get_script_run_ctx

    if get_script_run_ctx(suppress_warning=True) is None:
        return  # no session: app.py run bare, e.g. as the __main__ a spawned worker process re-runs
    shelf = _shelf()
    _session_uploads(id(shelf), shelf)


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
        st.error(app_message(exc))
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
        st.error(app_message(exc))
        return None


def missing_inputs_message(label: str, state: Mapping[str, Any]) -> str:
    """The one line that asks for a test's missing mass or speed (``label`` as shown, already escaped for Markdown)."""
    missing = [what for what, key in (("test mass", "mass_kg"), ("impact speed", "v0_kmh")) if state[key] is None]
    rejected = tuple(state.get("rejected_inputs") or ())
    why = (f"states {' and '.join(rejected)} out of range (check the file's units)" if rejected
           else f"does not state its {' or '.join(missing)}")
    return (f"{label} {why}: enter this test's {' and '.join(missing)} in the sidebar. Nothing that needs "
            f"{'them' if len(missing) > 1 else 'it'} is computed until then.")


def _analysis(test: Mapping[str, Any], state: Mapping[str, Any]) -> Analysis:
    """``test`` analysed with the settings ``state`` (cached; raises CrashDataError, also while mass or speed is
    missing)."""
    mass_kg, v0 = _state.mass_kg(state), _state.v0_mps(state)
    if mass_kg is None or v0 is None:
        raise CrashDataError(missing_inputs_message(str(test["label"]), state))
    time_unit, accel_unit = state["time_unit"], state["accel_unit"]
    record = _read_test(test, _unit(time_unit), _unit(accel_unit))
    settings = _state.pulse_settings(state)
    slack_m, restraint_hz = float(state["slack_m"]), float(state["restraint_hz"])
    chosen = tuple(state.get("pulse_channels") or ()) or None  # None: crashdash.channels chooses (mean L/R)
    key = ("analysis", test["id"], time_unit, accel_unit, chosen, mass_kg, v0, repr(settings), slack_m,
           restraint_hz)
    return app_cache().get(key, lambda: analyze_record(record, channel=chosen, mass_kg=mass_kg, v0_mps=v0,
                                                       settings=settings, slack_m=slack_m,
                                                       restraint_hz=restraint_hz),
                           spinner="Processing the pulse and fitting the models…")


def analysis_of(key: str) -> Analysis:
    """The loaded test ``key`` analysed with its own settings (cached; raises CrashDataError)."""
    if key not in _shelf():
        raise CrashDataError("That test is no longer loaded; load it again.")
    return _analysis(_shelf()[key]["test"], settings_of(key))


def processed_pulse(key: str) -> ProcessedPulse:
    """The processed pulse of the loaded test ``key`` with its own settings (cached; raises CrashDataError)."""
    return analysis_of(key).pulse


def current_analysis() -> Analysis | None:
    """The full analysis of the active test with the current settings (cached), or ``None`` after saying why not
    (an error, or the test's mass or speed still to be entered)."""
    active = active_record()
    if active is None:
        return None
    state = settings_of(str(active.test["id"]))
    if _state.unstated_inputs():
        st.warning(missing_inputs_message(md_text(active.test["label"]), state), icon=":material/edit_note:")
        return None
    try:
        return _analysis(active.test, state)
    except CrashDataError as exc:
        st.error(app_message(exc))
        return None


def require_analysis() -> Analysis:
    """The current analysis, or stop the page (after the reason is shown)."""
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
