"""One fit result interface: the closed-form least-squares fit (ModelFit) and the model lab's fit (LabFit) are both a
crashdash.models.result.FitResult, and one consumer formats either without asking which fitter made it."""

from __future__ import annotations

import dataclasses
import json
import math

import pytest

from crashdash.lab import LabFit, fit_model
from crashdash.models.fit import ModelFit, fit_kelvin, fit_maxwell
from crashdash.models.kelvin import kelvin_properties
from crashdash.models.result import SUMMARY_KEYS, FitResult, fit_rows, fit_summary
from crashdash.pulse import PulseSettings, pulse_metrics

CFC60 = PulseSettings(cfc=60)


@pytest.fixture(scope="module")
def kelvin_fits(kelvin_daq_1200kg):
    """The bank's DAQ-like Kelvin test (ζ = 0.2, f = 5 Hz, 1200 kg, 15.6 m/s) fitted by both fitters."""
    pulse = kelvin_daq_1200kg.process(CFC60)
    return kelvin_daq_1200kg, pulse, fit_kelvin(pulse), fit_model(pulse)


def test_both_fit_types_satisfy_the_protocol(kelvin_fits):
    _, _, closed, lab = kelvin_fits
    assert isinstance(closed, ModelFit) and isinstance(lab, LabFit)
    assert isinstance(closed, FitResult) and isinstance(lab, FitResult)
    assert closed.n_evaluations == closed.nfev > 0 and lab.n_evaluations > 0
    assert set(closed.parameters) == {"k_n_per_m", "c_ns_per_m", "contact_shift_s"}
    assert set(closed.parameters) <= set(lab.parameters)
    # not every result is a fit: a member missing fails the structural check
    assert not isinstance(kelvin_properties(v0_mps=15.6, k_n_per_m=1e6, c_ns_per_m=1e4, mass_kg=1200.0), FitResult)


def test_the_two_fitters_read_through_the_interface_find_the_same_kelvin_model(kelvin_fits):
    # The truth is the Kelvin closed form the test was synthesised from; both fitters see it through the CFC 60
    # processing with 0.3 g noise and 2 g ringing, so each recovers it to well under 1 % (tests/test_fit.py holds
    # the closed-form fit to 2 %)
    truth, _, closed, lab = kelvin_fits
    props = kelvin_properties(v0_mps=truth.v0_mps, k_n_per_m=truth.k_n_per_m, c_ns_per_m=truth.c_ns_per_m,
                              mass_kg=truth.mass_kg)
    for fit in (closed, lab):
        p = fit.parameters
        assert p["k_n_per_m"] == pytest.approx(truth.k_n_per_m, rel=0.01), type(fit).__name__
        assert p["c_ns_per_m"] == pytest.approx(truth.c_ns_per_m, rel=0.02), type(fit).__name__
        assert fit.max_crush_m == pytest.approx(props.max_crush_m, rel=0.01)
        assert fit.time_of_max_crush_s == pytest.approx(props.time_of_max_crush_s, rel=0.01)
        assert fit.restitution == pytest.approx(props.restitution, rel=0.02)
        # the lab reads its separation on a 1 kHz grid: one grid step
        assert fit.separation_time_s == pytest.approx(props.separation_time_s, abs=1.5e-3)
        # both score over the one contact window with the one NRMSE: near the noise floor of this channel
        assert 0.0 < fit.nrmse < 0.01


def test_fit_summary_is_one_json_shape_for_either_fit(kelvin_fits):
    _, _, closed, lab = kelvin_fits
    for fit in (closed, lab):
        s = fit_summary(fit)
        assert tuple(s) == SUMMARY_KEYS
        assert s["model"] == "kelvin" and s["nrmse"] == fit.nrmse
        assert s["parameters"]["k_n_per_m"] == fit.parameters["k_n_per_m"]
        json.dumps(s, allow_nan=False)
        # the fitter's own JSON object is still its own (the analyze / fit --json keys are unchanged)
        assert isinstance(fit.to_dict(), dict)
    assert "nfev" not in closed.to_dict() and "parameters" not in closed.to_dict()
    assert "parameters" in lab.to_dict()


def test_a_never_reached_time_is_null_in_the_summary(kelvin_fits):
    # a Maxwell model at ζ ≥ 1 never peaks nor separates: ModelFit says inf, LabFit None; the summary says null
    _, _, closed, lab = kelvin_fits
    creeping = dataclasses.replace(closed, time_of_max_crush_s=math.inf, separation_time_s=math.inf)
    stopped = dataclasses.replace(lab, time_of_max_crush_s=None, separation_time_s=None, restitution=None)
    for fit in (creeping, stopped):
        s = fit_summary(fit)
        assert s["time_of_max_crush_s"] is None and s["separation_time_s"] is None
        rows = dict(fit_rows(fit, measured_tm_s=0.05))
        assert rows["model t_m"] == "—" and rows["model t_f"] == "—" and rows["t_m error"] == "—"


def test_one_consumer_formats_either_fit(kelvin_fits):
    _, pulse, closed, lab = kelvin_fits
    m = pulse_metrics(pulse)
    for fit in (closed, lab):
        rows = dict(fit_rows(fit, measured_crush_m=m.max_crush_m, measured_tm_s=m.time_of_max_crush_s))
        assert rows["model"] == "kelvin"
        assert rows["k_n_per_m"] == f"{fit.parameters['k_n_per_m']:.6g}"
        assert rows["NRMSE"] == f"{fit.nrmse:.2%}"
        assert rows["model C"] == f"{fit.max_crush_m:.4g} m"
        assert rows["model t_m"] == f"{fit.time_of_max_crush_s * 1e3:.1f} ms"
        assert rows["evaluations"] == str(fit.n_evaluations)
        # the errors against the measurement are the fits' own: ModelFit's crush_error / tm_error, same formula
        c_err = (fit.max_crush_m - m.max_crush_m) / m.max_crush_m
        assert rows["C error"] == f"{c_err:+.1%}"
    assert rows.keys() >= {"C error", "t_m error"}
    assert dict(fit_rows(closed, measured_crush_m=m.max_crush_m))["C error"] == f"{closed.crush_error:+.1%}"


def test_a_maxwell_fit_is_a_fit_result_too(maxwell_pole_11mps):
    fit = fit_maxwell(maxwell_pole_11mps.process())
    assert isinstance(fit, FitResult)
    assert fit.parameters["contact_shift_s"] == fit.contact_shift_s
    assert fit.parameters["k_n_per_m"] == pytest.approx(maxwell_pole_11mps.k_n_per_m, rel=0.01)
    assert dict(fit_rows(fit))["model"] == "maxwell"


def test_the_reports_model_lab_result_is_a_fit_result_of_the_same_fit(kelvin_fits):
    # the report keeps the lab's final fit as a ModelLabResult: the same interface, the same summary as the LabFit
    from crashdash.report import model_lab_result

    _, pulse, _, lab = kelvin_fits
    result = model_lab_result(pulse, "kelvin")
    assert isinstance(result, FitResult)
    assert fit_summary(result) == fit_summary(lab)
    assert fit_rows(result) == fit_rows(lab)
