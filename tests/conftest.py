"""The bank of named synthetic crash pulses the tests share (python-control's reference-system fixtures are the model).

One synthesis, :func:`synthesize_pulse`, makes a file-like acceleration channel from a closed-form model (or any
acceleration history): optional pre-trigger, white sensor noise, structural ringing after contact and a sign
convention, exactly as a DAQ channel would carry it. The fixtures below are its named instances; a test that needs
its own variant takes the ``make_pulse`` fixture (the same function) instead of writing a synthesis of its own.

Named pulses (SI inside; "pole" = the paper's rigid-pole set-up, the whole record is one test object):

- ``kelvin_pole_11mps``: Kelvin ζ = 0.2, f = 5 Hz, m = 873 kg, v0 = 11 m/s (the paper's Fiesta mass and speed,
  Pawlus et al. section 6.1), 10 kHz, 0.4 s, contact at t = 0, no noise. ``…_pulse``: processed raw (no filter, no
  offset removal, no contact detection) with its metrics.
- ``maxwell_pole_11mps``: Maxwell ζ = 0.3, f = 3 Hz, same mass, speed and sampling.
- ``kelvin_daq_1200kg``: Kelvin ζ = 0.2, f = 5 Hz, m = 1200 kg, v0 = 15.6 m/s, 10 kHz with 50 ms pre-trigger,
  0.3 g noise and 2 g ringing at 300 Hz (a realistic mid-size car channel); ``daq_1200kg(model, zeta, f_hz, …)``
  makes any model on that channel.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
from numpy.typing import NDArray

from crashdash.models.base import ClosedFormModel
from crashdash.models.registry import closed_form_model
from crashdash.pulse import ProcessedPulse, PulseMetrics, PulseSettings, process_pulse, pulse_metrics
from crashdash.record import Signal
from crashdash.units import G_MPS2

RAW = PulseSettings(cfc=None, remove_offset=False, detect_contact=False, sign="sae")
"""Processing that leaves a synthetic channel as it is (contact at t = 0 of the file)."""

AccelFn = Callable[[NDArray[np.float64]], NDArray[np.float64]]


@dataclass(frozen=True)
class SyntheticPulse:
    """A synthetic test: the channel as a file would carry it, and the truth it was made from.

    Attributes
    ----------
    name : bank name
    signal : the channel (file time base: contact at ``pre_trigger_s``)
    mass_kg, v0_mps : test mass [kg] and impact speed [m/s]
    pre_trigger_s : contact instant in the file's time base [s]
    truth : ``t since contact -> SAE acceleration`` of the noiseless pulse [s -> m/s²]
    model : the closed-form model of the truth, or None (square wave, half sine, …)
    zeta, f_hz, k_n_per_m, c_ns_per_m : its parameters [-, Hz, N/m, N·s/m] (None without a model)
    """

    name: str
    signal: Signal
    mass_kg: float
    v0_mps: float
    pre_trigger_s: float
    truth: AccelFn
    model: ClosedFormModel | None = None
    zeta: float | None = None
    f_hz: float | None = None
    k_n_per_m: float | None = None
    c_ns_per_m: float | None = None

    def process(self, settings: PulseSettings = RAW, *, mass_kg: float | None | str = "test") -> ProcessedPulse:
        """The processed pulse (``mass_kg=None`` drops the mass, as a file without it would)."""
        mass = self.mass_kg if mass_kg == "test" else mass_kg
        return process_pulse(self.signal, v0_mps=self.v0_mps, mass_kg=mass, settings=settings)  # type: ignore[arg-type]

    def processed(self, settings: PulseSettings = RAW) -> tuple[ProcessedPulse, PulseMetrics]:
        """The processed pulse and its metrics."""
        pulse = self.process(settings)
        return pulse, pulse_metrics(pulse)


def synthesize_pulse(
    model: str | ClosedFormModel | AccelFn = "kelvin",
    *,
    zeta: float | None = None,
    f_hz: float | None = None,
    mass_kg: float = 873.0,
    v0_mps: float = 11.0,
    fs_hz: float = 10_000.0,
    record_s: float = 0.4,
    pre_trigger_s: float = 0.0,
    noise_g: float = 0.0,
    ringing_g: float = 0.0,
    ringing_hz: float = 300.0,
    sign: float = 1.0,
    contact_shift_s: float = 0.0,
    seed: int = 3,
    name: str = "synthetic",
) -> SyntheticPulse:
    """A DAQ-like channel of a closed-form model (``model`` a name or model with ``zeta``, ``f_hz``) or of an
    acceleration history (``model`` a function of time since contact).

    Parameters
    ----------
    model : registered model name, a :class:`ClosedFormModel`, or ``t_s -> accel_mps2`` (SAE sign)
    zeta, f_hz : the model's damping ratio [-] and natural frequency [Hz] (models only)
    mass_kg : test mass [kg]
    v0_mps : impact speed [m/s]
    fs_hz : sample rate [Hz]
    record_s : record length including the pre-trigger [s]
    pre_trigger_s : file time of contact [s] (the file starts at t = 0)
    noise_g : white sensor noise RMS [g]
    ringing_g : amplitude of structural ringing while the pulse acts [g]
    ringing_hz : its frequency [Hz]
    sign : +1 for SAE sign (deceleration negative), −1 for a deceleration-positive file
    contact_shift_s : the truth starts this long after ``pre_trigger_s`` [s] (a late true contact)
    seed : noise seed
    name : bank name
    """
    spec: ClosedFormModel | None = None
    k = c = None
    if callable(model) and not isinstance(model, ClosedFormModel):
        truth: AccelFn = model
    else:
        spec = closed_form_model(model)
        if zeta is None or f_hz is None:
            raise ValueError("a model pulse needs zeta and f_hz")
        k, c = spec.parameters(zeta=zeta, f_hz=f_hz, mass_kg=mass_kg)
        fn = spec.response_fn(v0_mps=v0_mps, k_n_per_m=k, c_ns_per_m=c, mass_kg=mass_kg)
        truth = lambda t: fn(t).accel_mps2  # noqa: E731
    t_file = np.arange(0.0, record_s, 1.0 / fs_hz)
    t_rel = t_file - pre_trigger_s
    clean = truth(t_rel - contact_shift_s)
    rng = np.random.default_rng(seed)
    ring = np.where((t_rel > 0) & (clean != 0.0), ringing_g * G_MPS2 * np.sin(2 * math.pi * ringing_hz * t_rel), 0.0)
    accel = clean + noise_g * G_MPS2 * rng.standard_normal(t_file.size) + ring
    signal = Signal(name="X", time_s=t_file, accel_mps2=sign * accel, sample_rate_hz=fs_hz, unit_in_file="m/s^2")
    return SyntheticPulse(name=name, signal=signal, mass_kg=mass_kg, v0_mps=v0_mps, pre_trigger_s=pre_trigger_s,
                          truth=truth, model=spec, zeta=zeta, f_hz=f_hz, k_n_per_m=k, c_ns_per_m=c)


@pytest.fixture(scope="session")
def make_pulse() -> Callable[..., SyntheticPulse]:
    """:func:`synthesize_pulse`, for tests that need their own variant of a bank pulse."""
    return synthesize_pulse


@pytest.fixture(scope="session")
def kelvin_pole_11mps() -> SyntheticPulse:
    return synthesize_pulse("kelvin", zeta=0.2, f_hz=5.0, name="kelvin_pole_11mps")


@pytest.fixture(scope="session")
def kelvin_pole_11mps_pulse(kelvin_pole_11mps) -> tuple[ProcessedPulse, PulseMetrics]:
    return kelvin_pole_11mps.processed()


@pytest.fixture(scope="session")
def maxwell_pole_11mps() -> SyntheticPulse:
    return synthesize_pulse("maxwell", zeta=0.3, f_hz=3.0, name="maxwell_pole_11mps")


DAQ_1200KG: dict[str, float] = dict(mass_kg=1200.0, v0_mps=15.6, record_s=0.7, pre_trigger_s=0.05, noise_g=0.3,
                                    ringing_g=2.0)
"""The bank's realistic channel: a 1200 kg car at 15.6 m/s, 10 kHz, 50 ms pre-trigger, 0.3 g noise, 2 g ringing."""


@pytest.fixture(scope="session")
def daq_1200kg() -> Callable[..., SyntheticPulse]:
    """``daq_1200kg(model, zeta, f_hz, **overrides)``: a model pulse on the bank's realistic channel (:data:`DAQ_1200KG`)."""

    def make(model: str | ClosedFormModel, zeta: float, f_hz: float, **overrides: float) -> SyntheticPulse:
        kw = {**DAQ_1200KG, **overrides}
        return synthesize_pulse(model, zeta=zeta, f_hz=f_hz, name=f"{closed_form_model(model).name}_daq_1200kg", **kw)

    return make


@pytest.fixture(scope="session")
def kelvin_daq_1200kg(daq_1200kg) -> SyntheticPulse:
    return daq_1200kg("kelvin", 0.2, 5.0)


@pytest.fixture(scope="session")
def hidden_case_file(tmp_path_factory: pytest.TempPathFactory) -> Callable[[str], Path]:
    """The CSV file of one of :func:`crashdash.lab.hidden.standard_cases` by name, written once per session."""
    from crashdash.lab.hidden import case_file_text, standard_cases

    cases = {case.name: case for case in standard_cases()}
    root = tmp_path_factory.mktemp("hidden_cases")

    def path(name: str) -> Path:
        out = root / f"{name}.csv"
        if not out.exists():
            out.write_text(case_file_text(cases[name]))
        return out

    return path


@pytest.fixture(scope="session")
def hidden_case_pulse() -> Callable[[str], ProcessedPulse]:
    """One of :func:`crashdash.lab.hidden.standard_cases` by name, read from its CSV text and processed at CFC 60
    with its mass and speed given as a user would (``--mass``, ``--v0``), processed once per session."""
    from crashdash.lab.hidden import case_file_text, standard_cases
    from crashdash.readers import read_crash_bytes

    cases = {case.name: case for case in standard_cases()}
    done: dict[str, ProcessedPulse] = {}

    def pulse(name: str) -> ProcessedPulse:
        if name not in done:
            case = cases[name]
            record = read_crash_bytes({f"{name}.csv": case_file_text(case).encode()})
            done[name] = process_pulse(record.signal(), v0_mps=case.v0_mps, mass_kg=case.mass_kg,
                                       settings=PulseSettings(cfc=60))
        return done[name]

    return pulse
