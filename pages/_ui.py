"""Shared Streamlit pieces of the crashdash app: session state, parse-once caching, the active test, the sidebar.

Not a page (``app.py`` lists the pages explicitly with ``st.navigation``). The session-state keys are documented in
``app.py``; :data:`STATE_DEFAULTS` below is their one definition. Everything numeric comes from ``crashdash``; this
module only reads widgets, keeps state and shows messages.
"""

from __future__ import annotations

import hashlib
import math
import os
import re
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

import streamlit as st

from crashdash.analysis import DEFAULT_RESTRAINT_HZ, DEFAULT_SLACK_M, Analysis, analyze_record
from crashdash.errors import CrashDataError
from crashdash.models.occupant import OccupantResponse, simulate_occupant
from crashdash.pulse import ProcessedPulse, PulseSettings
from crashdash.readers import read_crash_bytes, read_crash_file
from crashdash.record import CrashRecord, Signal
from crashdash.units import G_MPS2, KMH_PER_MPS

ROOT = Path(__file__).resolve().parent.parent
SAMPLES_DIR = ROOT / "samples"
DATA_DIR_ENV = "CRASHDASH_DATA_DIR"
"""Environment variable naming a server folder of test files to browse (the Docker image sets /data)."""

TIME_UNITS = ("auto", "s", "ms", "us")
ACCEL_UNITS = ("auto", "g", "m/s2", "ft/s2")
CFC_OPTIONS = ("60", "180", "600", "1000", "none")
SIGN_OPTIONS = ("auto", "sae", "decel_positive")
MASS_RANGE_KG = (1.0, 100_000.0)
"""Bounds of every test-mass input [kg] (sidebar, Model lab what-if)."""
V0_RANGE_KMH = (0.1, 400.0)
"""Bounds of every impact-speed input [km/h] (sidebar, Model lab what-if)."""
SIGN_LABELS = {"auto": "detect", "sae": "as in file (SAE: deceleration negative)",
               "decel_positive": "flip (file has deceleration positive)"}

# Every session-state key of the app and its default (see app.py for what each means).
STATE_DEFAULTS: dict[str, Any] = {
    "test": None,
    "samples_tried": False,
    "load_error": None,
    "channel": None,
    "time_unit": "auto",
    "accel_unit": "auto",
    "mass_kg": 1000.0,
    "v0_kmh": 50.0,
    "mass_source": "default",
    "v0_source": "default",
    "rejected_inputs": (),
    "cfc": "60",
    "remove_offset": True,
    "detect_contact": True,
    "manual_contact": False,
    "contact_time_ms": 0.0,
    "sign": "auto",
    "route": "cfc",
    "n_gaussians": 3,
    "slack_m": DEFAULT_SLACK_M,
    "restraint_hz": DEFAULT_RESTRAINT_HZ,
    "allowable_a0_g": 40.0,
    "t_star_method": "ridedown",
    "surface_kind": "contour",
    "kelvin_zeta": 0.1,
    "kelvin_f_hz": 2.0,
    "kelvin_for": None,
    "maxwell_zeta": 0.5,
    "maxwell_f_hz": 2.0,
    "maxwell_shift_ms": 0.0,
    "maxwell_for": None,
}
"""Session-state keys and defaults. Widgets bind to them with :func:`bind`, so values survive page switches."""


def init_state() -> None:
    """Create missing keys and load the first sample that reads on a fresh session."""
    for key, default in STATE_DEFAULTS.items():
        if key not in st.session_state:
            st.session_state[key] = default
    if st.session_state["test"] is None and not st.session_state.get("samples_tried"):
        st.session_state["samples_tried"] = True
        for sample in list_samples():  # the first sample that reads
            if activate_path(sample, kind="sample") is None:
                break


def widget_key(name: str) -> str:
    """The widget key bound to the persistent session-state key ``name`` (see :func:`bind`)."""
    return f"w:{name}"


_SOURCE_OF = {"mass_kg": "mass_source", "v0_kmh": "v0_source"}


def _store(name: str) -> None:
    st.session_state[name] = st.session_state[widget_key(name)]
    if name in _SOURCE_OF:  # the user typed the test mass / impact speed in
        st.session_state[_SOURCE_OF[name]] = "user"


def bind(name: str) -> dict[str, Any]:
    """Keyword arguments that bind a widget to the persistent key ``name``: ``st.slider(..., **bind("kelvin_zeta"))``.

    Streamlit forgets a widget's state when a run does not draw it (another page, or a fragment-only rerun in between),
    so the value lives in the plain key ``name`` and the widget (key ``"w:" + name``) is seeded from it each time it
    is drawn and copies changes back in its ``on_change``. Callbacks (snap buttons, a new test) write ``name``.
    """
    st.session_state[widget_key(name)] = st.session_state[name]
    return {"key": widget_key(name), "on_change": _store, "args": (name,)}


# ---------------------------------------------------------------------------------------------------- parsing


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


def _make_active(test: dict[str, Any], record: CrashRecord) -> None:
    st.session_state["test"] = test
    st.session_state["load_error"] = None
    st.session_state["channel"] = record.default_channel
    meta = record.metadata
    # A file without them keeps the sidebar's values, which then belong to the previous test: say so (not silently).
    # A value outside the sidebar's limits (a unit slip in the metadata, most likely) is not taken either.
    rejected: list[str] = []
    mass = meta.mass_kg
    if mass is not None and MASS_RANGE_KG[0] <= mass <= MASS_RANGE_KG[1]:
        st.session_state["mass_kg"] = float(mass)
        st.session_state["mass_source"] = "file"
    else:
        st.session_state["mass_source"] = "not_in_file"
        if mass is not None:
            rejected.append(f"test mass {mass:g} kg")
    v0_kmh = None if meta.impact_speed_mps is None else float(meta.impact_speed_mps) * KMH_PER_MPS
    if v0_kmh is not None and V0_RANGE_KMH[0] <= v0_kmh <= V0_RANGE_KMH[1]:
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
        record = _read_test(test, _unit(st.session_state["time_unit"]), _unit(st.session_state["accel_unit"]))
    except CrashDataError as exc:
        st.error(app_message(str(exc)))
        return None
    channel = st.session_state.get("channel")
    if channel not in record.channel_names():
        channel = record.default_channel
        st.session_state["channel"] = channel
    return Active(test=test, record=record, channel=channel)


def active_signal(active: Active) -> Signal | None:
    """The chosen channel's samples (SI), or ``None`` after showing the error."""
    try:
        return _signal(active.test["id"], st.session_state["time_unit"], st.session_state["accel_unit"],
                       active.channel, _record=active.record)
    except CrashDataError as exc:
        st.error(app_message(str(exc)))
        return None


@st.cache_resource(max_entries=32, show_spinner=False)
def _signal(test_id: str, time_unit: str, accel_unit: str, channel: str, *, _record: CrashRecord) -> Signal:
    return _record.signal(channel)


def pulse_settings() -> PulseSettings:
    """The processing choices from the widgets (sidebar CFC, Test data sign/contact, Pulse offset/route)."""
    cfc = st.session_state["cfc"]
    return PulseSettings(
        cfc=None if cfc == "none" else int(cfc),
        remove_offset=bool(st.session_state["remove_offset"]),
        detect_contact=bool(st.session_state["detect_contact"]),
        contact_time_s=(float(st.session_state["contact_time_ms"]) / 1000.0
                        if st.session_state["manual_contact"] else None),
        sign=st.session_state["sign"],
        route=st.session_state["route"],
        n_gaussians=int(st.session_state["n_gaussians"]),
    )


def v0_mps() -> float:
    """Impact speed from the sidebar [m/s] (entered in km/h)."""
    return float(st.session_state["v0_kmh"]) / KMH_PER_MPS


@st.cache_resource(max_entries=32, show_spinner="Processing the pulse and fitting the models…")
def _analysis(test_id: str, time_unit: str, accel_unit: str, channel: str, mass_kg: float, v0: float,
              settings_key: str, slack_m: float, restraint_hz: float, *, _record: CrashRecord,
              _settings: PulseSettings) -> Analysis:
    return analyze_record(_record, channel=channel, mass_kg=mass_kg, v0_mps=v0, settings=_settings, slack_m=slack_m,
                          restraint_hz=restraint_hz)


def analysis_key() -> str:
    """Identity of the current analysis inputs (pages use it to re-seed their sliders when it changes)."""
    s = st.session_state
    test_id = s["test"]["id"] if s["test"] else ""
    parts = [test_id] + [str(s[k]) for k in ("time_unit", "accel_unit", "channel", "mass_kg", "v0_kmh")]
    return "|".join(parts) + "|" + repr(pulse_settings())


def test_key() -> str:
    """Identity of the active test and channel (pages re-seed their sliders when it changes, not on settings)."""
    s = st.session_state
    return f"{s['test']['id'] if s['test'] else ''}|{s['channel']}"


def current_analysis() -> Analysis | None:
    """The full analysis of the active test with the current settings (cached), or ``None`` after an error."""
    active = active_record()
    if active is None:
        return None
    try:
        settings = pulse_settings()
        return _analysis(active.test["id"], st.session_state["time_unit"], st.session_state["accel_unit"],
                         active.channel, float(st.session_state["mass_kg"]), v0_mps(), repr(settings),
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
    return _occupant_response(analysis_key(), slack_m, restraint_hz, _pulse=pulse)


def pulse_view_range(pulse: ProcessedPulse, metrics) -> tuple[float, float]:
    """Time span worth showing [s]: a little before contact to 1.5 × t_f (the whole record without a separation)."""
    start = max(float(pulse.time_s[0]), -0.02)
    if metrics.separation_time_s is None:
        return start, float(pulse.time_s[-1])
    return start, min(float(pulse.time_s[-1]), 1.5 * metrics.separation_time_s)


def show_warnings(warnings: Iterable[str]) -> None:
    """Each warning in its own ``st.warning`` box (command-line fixes replaced by the app's widgets)."""
    for line in warnings:
        st.warning(app_message(line))


def unstated_inputs() -> list[str]:
    """The test mass / impact speed the active file does not state (the sidebar holds an earlier or default value)."""
    s = st.session_state
    missing = []
    if s.get("mass_source") in ("not_in_file", "default"):
        missing.append(f"test mass ({float(s['mass_kg']):g} kg)")
    if s.get("v0_source") in ("not_in_file", "default"):
        missing.append(f"impact speed ({float(s['v0_kmh']):g} km/h)")
    return missing


def confirm_inputs() -> None:
    """The user says the sidebar's test mass and impact speed are right for the active test."""
    st.session_state["mass_source"] = "user"
    st.session_state["v0_source"] = "user"


def warn_unstated_inputs(*, key: str) -> None:
    """An ``st.warning`` (and a confirm button, widget key ``key``) when the file does not give the mass or speed."""
    missing = unstated_inputs()
    if missing and st.session_state.get("test") is not None:
        label = st.session_state["test"]["label"]
        rejected = st.session_state.get("rejected_inputs") or ()
        if rejected:
            head = (f"{label} states {' and '.join(rejected)}, outside {MASS_RANGE_KG[0]:g}–{MASS_RANGE_KG[1]:g} kg / "
                    f"{V0_RANGE_KMH[0]:g}–{V0_RANGE_KMH[1]:g} km/h (check the file's units), so for its "
                    f"{' and '.join(missing)}")
        else:
            head = f"{label} does not state its {' or '.join(missing)}"
        st.warning(f"{head}: the sidebar still holds that value, from the previous test or the default. Enter this "
                   "test's value in the sidebar; every figure depends on it.", icon=":material/edit_note:")
        st.button("The sidebar values are right for this test", key=key, on_click=confirm_inputs)


# ---------------------------------------------------------------------------------------------------- the sidebar


def sidebar() -> None:
    """The shared sidebar: active test summary, test mass and impact speed, CFC class."""
    with st.sidebar:
        st.markdown("#### Active test")
        test = st.session_state.get("test")
        if test is None:
            st.caption("none — load one on **Test data**")
        else:
            st.markdown(f"**{test['label']}**  \n<small>{test['kind']}</small>", unsafe_allow_html=True)
            try:
                record = _read_test(test, _unit(st.session_state["time_unit"]), _unit(st.session_state["accel_unit"]))
                signal = _signal(test["id"], st.session_state["time_unit"], st.session_state["accel_unit"],
                                 st.session_state["channel"] or record.default_channel, _record=record)
                duration_ms = (signal.time_s[-1] - signal.time_s[0]) * 1000.0
                st.caption(f"{record.format} · channel {signal.name} · {signal.sample_rate_hz / 1000:.3g} kHz · "
                           f"{duration_ms:.0f} ms")
            except CrashDataError as exc:
                st.caption(f"cannot read: {app_message(str(exc))}")
        st.number_input("Test mass [kg]", min_value=MASS_RANGE_KG[0], max_value=MASS_RANGE_KG[1], step=10.0,
                        **bind("mass_kg"),
                        help="Vehicle test mass (with dummies and instrumentation); prefilled from the file.")
        st.number_input("Impact speed v0 [km/h]", min_value=V0_RANGE_KMH[0], max_value=V0_RANGE_KMH[1], step=1.0,
                        **bind("v0_kmh"),
                        help="Prefilled from the file. Used as the initial velocity of the integration.")
        st.caption(f"v0 = {v0_mps():.3f} m/s")
        if test is not None and unstated_inputs():
            st.caption(":orange[Not in the file: " + ", ".join(unstated_inputs()) + " — check it.]")
        st.selectbox("Filter (SAE J211 CFC)", CFC_OPTIONS, **bind("cfc"),
                     format_func=lambda v: "no filter" if v == "none" else f"CFC {v}",
                     help="CFC 60 for whole-vehicle comparison and model fitting, CFC 180 for integration (J211).")


def clip(value: float, bounds: tuple[float, float]) -> float:
    """``value`` limited to ``bounds`` (a widget's default must lie within its own limits)."""
    return float(min(max(value, bounds[0]), bounds[1]))


def fmt(value: float | None, unit: str = "", *, digits: int = 3, scale: float = 1.0) -> str:
    """A number with its unit for tables; an em dash for a missing figure."""
    if value is None:
        return "—"
    return f"{value * scale:.{digits}g} {unit}".strip()


def trial_metrics(trial: Any, *, c_help: str | None = None) -> None:
    """The live-slider metric row of a model trial (Kelvin or Maxwell page): k, c and the error figures."""
    e = trial.errors
    cols = st.columns(6)
    cols[0].metric("k [kN/m]", f"{trial.k_n_per_m / 1000:.4g}")
    cols[1].metric("c [kN·s/m]", f"{trial.c_ns_per_m / 1000:.4g}", help=c_help)
    cols[2].metric("NRMSE acceleration", f"{e.nrmse_accel * 100:.2f} %")
    cols[3].metric("NRMSE crush", f"{e.nrmse_crush * 100:.2f} %")
    cols[4].metric("C error", pct(e.crush_error), help=f"model C = {e.model_crush_m:.3f} m")
    cols[5].metric("t_m error", pct(e.tm_error),
                   help="infinite at or beyond the transition damping" if not math.isfinite(e.model_tm_s)
                   else f"model t_m = {e.model_tm_s * 1000:.1f} ms")


def pct(fraction: float | None, *, signed: bool = True) -> str:
    """A fraction as a percentage with one decimal (``+3.5 %``); an em dash when missing."""
    if fraction is None:
        return "—"
    return f"{fraction * 100:+.1f} %" if signed else f"{fraction * 100:.1f} %"


def g(value_mps2: float | None) -> str:
    """An acceleration in g for display."""
    return fmt(None if value_mps2 is None else value_mps2 / G_MPS2, "g", digits=3)


def kmh(value_mps: float | None) -> str:
    """A speed in km/h for display."""
    return fmt(None if value_mps is None else value_mps * KMH_PER_MPS, "km/h", digits=4)
