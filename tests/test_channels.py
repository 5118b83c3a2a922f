"""Real-file processing on synthetic EV5 and ISO-MME sets with a closed-form truth (crashdash.synth_sets).

The truth (module notes of crashdash.synth_sets): contact at the file's t = 0, the rear body decelerates from
``onset_s`` on as a half-sine, so t_m, C, ΔV are closed forms; left/right rear-seat sensors read a·(1 ± ε); the
barrier cells sum to F = −m·a, whose work to t_m is ½·m·v0² and whose impulse to separation is m·ΔV exactly.
Acceptance of issue 9: default settings give C and t_m within 1 % and both balances within 2 %.
"""

from __future__ import annotations

import json
import re

import numpy as np
import pytest

from crashdash.analysis import analyze_record
from crashdash.channels import (barrier_cells, choose_vehicle_channels, engine_channel, mean_signal,
                                parse_channel_list, process_record)
from crashdash.errors import CrashDataError
from crashdash.pulse import PulseSettings, pulse_metrics
from crashdash.readers import read_crash_bytes, read_crash_file
from crashdash.synth_sets import ev5_set, isomme_set, scaled_stop, set_truth, write_set, zip_set
from crashdash.units import G_MPS2

TRUTH = set_truth()
MAKERS = {"ev5": ev5_set, "iso-mme": isomme_set}


@pytest.fixture(scope="module", params=sorted(MAKERS))
def analysis(request):
    record = read_crash_bytes(MAKERS[request.param]())
    return record, analyze_record(record, fit_models=False)


def test_default_settings_recover_crush_and_time_of_max_crush(analysis):
    _, result = analysis
    d = result.to_dict()
    assert d["contact_source"] == "file" and d["contact_time_s"] == 0.0
    assert d["max_crush_m"] == pytest.approx(TRUTH.max_crush_m, rel=0.01)
    assert d["time_of_max_crush_s"] == pytest.approx(TRUTH.time_of_max_crush_s, rel=0.01)
    assert d["delta_v_mps"] == pytest.approx(TRUTH.delta_v_mps, rel=0.01)


def test_barrier_sum_and_balances(analysis):
    _, result = analysis
    d = result.to_dict()
    assert d["barrier_peak_force_n"] == pytest.approx(TRUTH.barrier_peak_force_n, rel=0.01)
    assert d["barrier_energy_ratio"] == pytest.approx(1.0, abs=0.02)
    assert d["impulse_ratio"] == pytest.approx(1.0, abs=0.02)
    assert not any("balance" in w for w in d["warnings"])
    force = result.pulse.barrier_force_n
    assert force is not None and force.shape == result.pulse.time_s.shape
    # the cell sum is the barrier force F = −m·a of the truth: compare on the filtered body pulse's scale
    post = result.pulse.time_s > 0.01
    np.testing.assert_allclose(force[post], -TRUTH.mass_kg * result.pulse.accel_mps2[post],
                               atol=0.02 * TRUTH.barrier_peak_force_n)
    assert any(f"sum of {TRUTH.n_cells - TRUTH.n_dead_cells} X load cells" in s for s in result.pulse.steps)


def test_mean_of_the_rear_seat_pair_and_its_spread(analysis):
    record, result = analysis
    d = result.to_dict()
    left = record.find(part="rear_seat_left")[0].name
    right = record.find(part="rear_seat_right")[0].name
    assert d["channels_used"] == [left, right]
    assert "rear-seat" in result.pulse.steps[0]
    # a·(1 ± ε): the peaks differ by 2ε·A; C by the closed forms of the two scaled pulses
    assert d["channel_spread"]["peak_decel_g"] == pytest.approx(2 * TRUTH.epsilon * TRUTH.peak_decel_g, rel=0.03)
    c_left = scaled_stop(TRUTH, 1 + TRUTH.epsilon)[1]
    c_right = scaled_stop(TRUTH, 1 - TRUTH.epsilon)[1]
    assert d["channel_spread"]["max_crush_m"] == pytest.approx(c_right - c_left, rel=0.03)
    assert not any("disagree" in w for w in d["warnings"])  # 5 % apart: within the warning bands


def test_onset_and_engine(analysis):
    record, result = analysis
    d = result.to_dict()
    assert d["onset_time_s"] == pytest.approx(TRUTH.onset_s, abs=0.0006)
    assert d["engine_channel"] == record.find(part="engine")[0].name
    engine = result.pulse.engine_accel_mps2
    assert engine is not None
    # the engine strike (35 g half-sine from 20 to 35 ms) rides on the body pulse
    assert -engine.min() / G_MPS2 > d["peak_decel_g"] + 20
    assert any("onset of deceleration detected" in s.lower() and "mm of crush" in s for s in result.pulse.steps)


def test_detection_option_loses_the_crush_before_the_onset():
    record = read_crash_bytes(ev5_set())
    result = analyze_record(record, settings=PulseSettings(detect_contact=True), fit_models=False)
    d = result.to_dict()
    assert d["contact_source"] == "detected" and d["contact_time_s"] == pytest.approx(TRUTH.onset_s, abs=0.0006)
    lost = TRUTH.max_crush_m - d["max_crush_m"]
    # detecting "contact" at the onset loses about v0·onset of crush (v0·Δt: 4 ms at 56 km/h ≈ 6 cm)
    assert lost == pytest.approx(TRUTH.v0_mps * d["contact_time_s"], rel=0.05)
    manual = analyze_record(record, settings=PulseSettings(contact_time_s=0.0), fit_models=False).to_dict()
    assert manual["contact_source"] == "manual"
    assert manual["max_crush_m"] == pytest.approx(TRUTH.max_crush_m, rel=0.01)
    off = analyze_record(record, settings=PulseSettings(detect_contact=False), fit_models=False).to_dict()
    assert off["contact_source"] == "file" and off["contact_time_s"] == 0.0


def test_user_channels_single_and_averaged():
    record = read_crash_bytes(ev5_set())
    sills = [c.name for c in record.find(part=("sill_left", "sill_right"))]
    both = analyze_record(record, channel=",".join(sills), fit_models=False).to_dict()
    assert both["channels_used"] == sills and both["channel_spread"] is not None
    one = analyze_record(record, channel=sills[0], fit_models=False).to_dict()
    assert one["channels_used"] == [sills[0]] and one["channel_spread"] is None
    # the sills see the pulse 1 ms earlier: their mean crushes less than the rear-seat mean (v0·1 ms)
    assert both["max_crush_m"] == pytest.approx(TRUTH.max_crush_m - TRUTH.v0_mps * 0.001, rel=0.01)
    with pytest.raises(CrashDataError, match="No channel"):
        analyze_record(record, channel="001,999", fit_models=False)
    barrier = barrier_cells(record)[0].name
    with pytest.raises(CrashDataError, match="not an acceleration"):
        choose_vehicle_channels(record, barrier)


def test_mean_signal_is_the_sample_mean():
    record = read_crash_bytes(ev5_set())
    a, b = record.signal("001"), record.signal("002")
    mean = mean_signal(record, ["001", "002"])
    np.testing.assert_allclose(mean.accel_mps2, 0.5 * (a.accel_mps2 + b.accel_mps2))
    assert mean_signal(record, ["001"]).accel_mps2 is not None


def test_disagreeing_sensors_are_reported():
    truth = set_truth(epsilon=0.25, restitution=0.4)
    result = analyze_record(read_crash_bytes(ev5_set(truth)), fit_models=False)
    assert any("disagree" in w for w in result.warnings)
    assert result.to_dict()["max_crush_m"] == pytest.approx(truth.max_crush_m, rel=0.01)


def test_wrong_mass_breaks_the_balances_and_says_so():
    record = read_crash_bytes(isomme_set())
    d = analyze_record(record, mass_kg=1200.0, fit_models=False).to_dict()
    # F = 1500 kg · a while m = 1200 kg is assumed: both ratios are 1500/1200
    assert d["barrier_energy_ratio"] == pytest.approx(1500 / 1200, rel=0.02)
    assert d["impulse_ratio"] == pytest.approx(1500 / 1200, rel=0.02)
    assert sum("Barrier energy balance" in w or "Barrier impulse balance" in w for w in d["warnings"]) == 2


def _edit_ev5(files: dict[str, bytes], curve: int, field: int, value: str) -> dict[str, bytes]:
    text = files["v90001.EV5"].decode()
    lines = text.splitlines()
    for i, line in enumerate(lines):
        parts = line.split("|")
        if len(parts) > 18 and parts[1] == str(curve):
            parts[field - 1] = value
            lines[i] = "|".join(parts)
    return {**files, "v90001.EV5": ("\n".join(lines) + "\n").encode()}


def test_a_questionable_rear_seat_channel_falls_back_to_the_sills():
    files = _edit_ev5(ev5_set(), 2, 18, "QD")
    record = read_crash_bytes(files)
    choice = choose_vehicle_channels(record)
    assert choice.channels == ("003", "004") and "sill" in choice.reason
    assert any("002" in w and "status QD" in w for w in choice.warnings)


def test_barrier_force_sign_is_positive_in_compression():
    files = ev5_set()
    flipped = dict(files)
    for name in [n for n in files if re.fullmatch(r"v90001\.\d{3}", n) and int(n[-3:]) > 8]:
        rows = [line.split("\t") for line in files[name].decode().splitlines()]
        flipped[name] = ("\n".join(f"{t}\t{-float(v):.6f}" for t, v in rows) + "\n").encode()
    a = analyze_record(read_crash_bytes(files), fit_models=False)
    b = analyze_record(read_crash_bytes(flipped), fit_models=False)
    np.testing.assert_allclose(b.pulse.barrier_force_n, a.pulse.barrier_force_n, atol=1e-6)
    assert any("sign flipped" in s for s in b.pulse.steps)


def test_a_test_without_barrier_or_engine_gives_nulls():
    truth = set_truth(n_cells=0, n_dead_cells=0)
    files = ev5_set(truth)
    engine_curve = 6
    files = _edit_ev5(files, engine_curve, 5, "OTHR")  # the engine accelerometer relabelled as "other"
    record = read_crash_bytes(files)
    assert barrier_cells(record) == () and engine_channel(record) is None
    d = analyze_record(record, fit_models=False).to_dict()
    for key in ("barrier_peak_force_n", "barrier_energy_ratio", "impulse_ratio", "engine_channel"):
        assert d[key] is None


def test_delimited_time_zero_metadata(tmp_path):
    t = np.arange(-0.02, 0.2, 1e-4)
    a_g = -30 * np.sin(np.pi * np.clip(t - 0.004, 0, 0.08) / 0.08)
    body = "\n".join(f"{x:.5f},{y:.5f}" for x, y in zip(t, a_g))
    plain = tmp_path / "plain.csv"
    plain.write_text("# mass_kg: 1000\n# impact_speed_kmh: 40\ntime_s,accel_x_g\n" + body + "\n")
    marked = tmp_path / "marked.csv"
    marked.write_text("# time_zero: contact\n# mass_kg: 1000\n# impact_speed_kmh: 40\ntime_s,accel_x_g\n" + body)
    p = analyze_record(read_crash_file(plain), fit_models=False).to_dict()
    m = analyze_record(read_crash_file(marked), fit_models=False).to_dict()
    assert p["contact_source"] == "detected" and p["contact_time_s"] > 0.003
    assert m["contact_source"] == "metadata" and m["contact_time_s"] == 0.0
    assert p["channels_used"] == m["channels_used"] == ["accel_x_g"] and m["channel_spread"] is None
    # the crush the metadata keep: v0·(detected contact − 0) within a few per cent
    assert m["max_crush_m"] - p["max_crush_m"] == pytest.approx(40 / 3.6 * p["contact_time_s"], rel=0.05)


def test_parse_channel_list():
    assert parse_channel_list(" 093, 094 ,093") == ("093", "094")
    assert parse_channel_list(None) is None
    assert parse_channel_list(["1", "2"]) == ("1", "2")
    with pytest.raises(CrashDataError, match="No channel named"):
        parse_channel_list(" , ")


def test_cli_analyze_keys_and_channel_averaging(tmp_path, capsys):
    from crashdash.cli import main

    folder = write_set(ev5_set(), tmp_path / "set")
    assert main(["analyze", str(folder), "--json", "--no-fit"]) == 0
    d = json.loads(capsys.readouterr().out)
    new = {"contact_source", "onset_time_s", "channels_used", "channel_spread", "barrier_peak_force_n",
           "barrier_energy_ratio", "impulse_ratio", "engine_channel"}
    assert new <= set(d) and set(d["channel_spread"]) == {"peak_decel_g", "max_crush_m"}
    assert main(["analyze", str(folder), "--json", "--no-fit", "--channel", "003,004", "--time-zero",
                 "detect"]) == 0
    e = json.loads(capsys.readouterr().out)
    assert e["channels_used"] == ["003", "004"] and e["contact_source"] == "detected"
    assert main(["analyze", str(folder), "--no-fit"]) == 0
    text = capsys.readouterr().out
    assert "t = 0 of the file" in text and "energy balance" in text and "engine channel" in text
    assert main(["channels", str(folder), "--json"]) == 0
    listing = json.loads(capsys.readouterr().out)
    assert listing["time_zero"] == "contact" and listing["pulse_channels"] == ["001", "002"]
    assert len(listing["barrier_cells"]) == TRUTH.n_cells and listing["engine_channel"] == "006"
    assert listing["channels"][0]["part"] == "rear_seat_left"


def test_zip_upload_and_batch_columns(tmp_path):
    from crashdash.batch import run_batch

    record = read_crash_bytes({"set.zip": zip_set(isomme_set())})
    assert record.format == "iso-mme" and record.metadata.time_zero == "contact"
    folder = write_set(ev5_set(), tmp_path / "ev5")
    row = run_batch([folder]).rows[0]
    assert row["contact_source"] == "file" and row["channels_used"] == "001 | 002"
    assert row["barrier_energy_ratio"] == pytest.approx(1.0, abs=0.02)


def test_process_record_leaves_the_pulse_metrics_consistent():
    record = read_crash_bytes(ev5_set())
    pulse, choice = process_record(record, v0_mps=TRUTH.v0_mps, mass_kg=TRUTH.mass_kg)
    assert pulse.channels_used == choice.channels
    m = pulse_metrics(pulse)
    assert m.barrier_peak_force_n == pytest.approx(float(pulse.barrier_force_n[pulse.time_s >= 0].max()))


def test_figures_of_the_pulse_page(analysis):
    from crashdash import figures

    record, result = analysis
    p, m, spread = result.pulse, result.metrics, result.channel_spread
    overlay = figures.channel_overlay_figure(dict(zip(spread.channels, spread.traces)), p.time_s, p.accel_mps2,
                                             mean_label=result.channel, time_range_s=(-0.01, 0.15))
    assert [t.name for t in overlay.data] == [*spread.channels, result.channel]
    assert all(t.type == "scatter" for t in overlay.data)  # SVG: the page's WebGL budget belongs to pulse_figure
    # the mean trace is the pulse in g (decimation keeps the extremes)
    assert min(overlay.data[-1].y) == pytest.approx(-m.peak_decel_g, rel=1e-6)
    window = (p.time_s >= 0) & (p.time_s <= m.separation_time_s)
    pair = figures.force_deflection_figure(p.crush_m[window], p.accel_mps2[window], p.barrier_force_n[window],
                                           mass_kg=p.mass_kg, max_crush_m=m.max_crush_m)
    assert [t.name for t in pair.data] == ["barrier load cells", "−m·a"]
    assert (pair.data[0].xaxis, pair.data[1].xaxis) == ("x", "x2")
    assert max(pair.data[0].y) == pytest.approx(m.barrier_peak_force_n / 1e3, rel=1e-6)
    assert max(pair.data[1].y) == pytest.approx(TRUTH.barrier_peak_force_n / 1e3, rel=0.01)
    engine = figures.engine_figure(p.time_s, p.accel_mps2, p.engine_accel_mps2, engine_label="engine X (006)")
    assert [t.name for t in engine.data] == ["vehicle pulse", "engine X (006)"]
    with pytest.raises(CrashDataError, match="same length"):
        figures.engine_figure(p.time_s, p.accel_mps2, p.engine_accel_mps2[:-1])
