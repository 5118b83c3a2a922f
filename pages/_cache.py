"""Parse-once and analysis caches of the crashdash app, and the active test (read, activated, analysed).

Not a page. A test is read once per (test id, units) and analysed once per set of inputs; pages ask for
:func:`active_record`, :func:`active_signal`, :func:`current_analysis` and never call the readers themselves.
"""

from __future__ import annotations

import hashlib
import os
import re
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

import streamlit as st

from crashdash.analysis import Analysis, analyze_record
from crashdash.errors import CrashDataError
from crashdash.models.occupant import OccupantResponse, simulate_occupant
from crashdash.pulse import ProcessedPulse, PulseSettings
from crashdash.readers import read_crash_bytes, read_crash_file
from crashdash.record import CrashRecord, Signal
from crashdash.units import KMH_PER_MPS
from pages import _state

ROOT = Path(__file__).resolve().parent.parent
SAMPLES_DIR = ROOT / "samples"
DATA_DIR_ENV = "CRASHDASH_DATA_DIR"
"""Environment variable naming a server folder of test files to browse (the Docker image sets /data)."""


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


def app_message(message: str) -> str:
    """A crashdash message with its command-line fix (``pass --accel-unit …``) replaced by the app's widget for it."""
    for pattern, replacement in _CLI_HINTS:
        message = pattern.sub(replacement, message)
    return message


def _unit(value: str) -> str | None:
    return None if value in (None, "auto") else value


@st.cache_resource(max_entries=16, show_spinner="Reading the file…")
def _read_bytes(digest: str, time_unit: str | None, accel_unit: str | None, *,
                _files: Mapping[str, bytes]) -> CrashRecord:
    return read_crash_bytes(dict(_files), time_unit=time_unit, accel_unit=accel_unit)


@st.cache_resource(max_entries=16, show_spinner="Reading the file…")
def _read_path(path: str, mtime: float, time_unit: str | None, accel_unit: str | None) -> CrashRecord:
    return read_crash_file(path, time_unit=time_unit, accel_unit=accel_unit)


def _mtime(path: Path) -> float:
    if path.is_dir():
        return max((p.stat().st_mtime for p in path.rglob("*") if p.is_file()), default=path.stat().st_mtime)
    return path.stat().st_mtime


def _read_test(test: Mapping[str, Any], time_unit: str | None, accel_unit: str | None) -> CrashRecord:
    if test["kind"] == "upload":
        return _read_bytes(test["id"], time_unit, accel_unit, _files=test["files"])
    path = Path(test["path"])
    return _read_path(str(path), _mtime(path), time_unit, accel_unit)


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
    """The server folder of test files named by ``CRASHDASH_DATA_DIR``, when it exists."""
    value = os.environ.get(DATA_DIR_ENV, "").strip()
    if not value:
        return None
    path = Path(value).expanduser()
    return path if path.is_dir() else None


def list_data_dir() -> list[Path]:
    """Files and folders in the server data folder (one level), sorted by name."""
    folder = data_dir()
    if folder is None:
        return []
    return sorted(p for p in folder.iterdir() if not p.name.startswith("."))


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
        message = f"{label} could not be read ({type(exc).__name__}: {exc}). This is a crashdash bug; please report it."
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


def activate_path(path: Path, *, kind: str) -> str | None:
    """Read a bundled sample or a server file/folder and make it the active test (``None`` on success)."""
    test = {"kind": kind, "id": f"{kind}:{path}", "label": path.name, "files": None, "path": str(path)}
    try:
        record = _read_test(test, None, None)
    except Exception as exc:  # noqa: BLE001
        return _fail(path.name, exc)
    st.session_state["time_unit"] = "auto"
    st.session_state["accel_unit"] = "auto"
    _make_active(test, record)
    return None


class UploadedLike(Protocol):
    name: str

    def getvalue(self) -> bytes: ...


def handle_upload(uploaded: Iterable[UploadedLike] | UploadedLike | None) -> str | None:
    """What the uploader does with its files: read them together (one file, an EV5 set, or a zip) and activate.

    Parameters
    ----------
    uploaded : the value of ``st.file_uploader(accept_multiple_files=True)`` (objects with ``name``, ``getvalue()``)

    Returns
    -------
    ``None`` on success or when nothing was uploaded, else the one-line error message.
    """
    if uploaded is None:
        return None
    items = [uploaded] if hasattr(uploaded, "getvalue") else list(uploaded)
    if not items:  # the uploader was cleared: its error no longer applies
        st.session_state["load_error"] = None
        return None
    files = {f.name: f.getvalue() for f in items}
    label = items[0].name if len(items) == 1 else f"{items[0].name} + {len(items) - 1} more"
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
    return _signal(test["id"], st.session_state["time_unit"], st.session_state["accel_unit"], channel, _record=record)


def active_signal(active: Active) -> Signal | None:
    """The chosen channel's samples (SI), or ``None`` after showing the error."""
    try:
        return signal_of(active.test, active.record, active.channel)
    except CrashDataError as exc:
        st.error(app_message(str(exc)))
        return None


@st.cache_resource(max_entries=32, show_spinner=False)
def _signal(test_id: str, time_unit: str, accel_unit: str, channel: str, *, _record: CrashRecord) -> Signal:
    return _record.signal(channel)


@st.cache_resource(max_entries=32, show_spinner="Processing the pulse and fitting the models…")
def _analysis(test_id: str, time_unit: str, accel_unit: str, channel: str, mass_kg: float, v0: float,
              settings_key: str, slack_m: float, restraint_hz: float, *, _record: CrashRecord,
              _settings: PulseSettings) -> Analysis:
    return analyze_record(_record, channel=channel, mass_kg=mass_kg, v0_mps=v0, settings=_settings, slack_m=slack_m,
                          restraint_hz=restraint_hz)


def current_analysis() -> Analysis | None:
    """The full analysis of the active test with the current settings (cached), or ``None`` after an error."""
    active = active_record()
    if active is None:
        return None
    try:
        settings = _state.pulse_settings()
        return _analysis(active.test["id"], st.session_state["time_unit"], st.session_state["accel_unit"],
                         active.channel, float(st.session_state["mass_kg"]), _state.v0_mps(), repr(settings),
                         float(st.session_state["slack_m"]), float(st.session_state["restraint_hz"]),
                         _record=active.record, _settings=settings)
    except CrashDataError as exc:
        st.error(app_message(str(exc)))
        return None


def require_analysis() -> Analysis:
    """The current analysis, or stop the page (after the error is shown)."""
    result = current_analysis()
    if result is None:
        st.stop()
    return result


@st.cache_resource(max_entries=32, show_spinner="Simulating the occupant…")
def _occupant_response(key: str, slack_m: float, restraint_hz: float, *, _pulse: ProcessedPulse) -> OccupantResponse:
    after = _pulse.time_s >= 0.0
    return simulate_occupant(_pulse.time_s[after], _pulse.accel_mps2[after], v0_mps=_pulse.v0_mps, slack_m=slack_m,
                             restraint_hz=restraint_hz)


def occupant_response(pulse: ProcessedPulse, *, slack_m: float, restraint_hz: float) -> OccupantResponse:
    """Time-domain occupant response to the current pulse from contact on (cached per analysis, δ and f)."""
    return _occupant_response(_state.analysis_key(), slack_m, restraint_hz, _pulse=pulse)
