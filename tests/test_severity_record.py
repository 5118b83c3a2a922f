"""Severity of real and synthetic records: NHTSA test 7292's published driver values, the CLI's JSON keys, and
criteria whose channels are missing (null with a one-line reason, no traceback)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from crashdash.cli import main
from crashdash.readers import read_crash_file
from crashdash.record import ChannelInfo, CrashRecord, Series, Signal
from crashdash.record import TestMetadata as Metadata
from crashdash.severity import severity_for_record
from crashdash.severity.published import parse_ev5_occupants
from crashdash.units import G_MPS2

ROOT = Path(__file__).resolve().parents[1]
EV5 = ROOT / "samples" / "nhtsa-7292-taurus"
SAMPLE = ROOT / "samples" / "synthetic_kelvin_pole_35kmh.csv"

# Published by NHTSA for test 7292, vehicle 1 driver (EV5 OCCUPANT line; samples/nhtsa-7292-taurus/SOURCE.md):
PUBLISHED_HIC = 1114.0
PUBLISHED_T1_S, PUBLISHED_T2_S = 0.08472, 0.10672
PUBLISHED_CHEST_G = 59.3


@pytest.fixture(scope="module")
def report_7292():
    return severity_for_record(read_crash_file(EV5), occupant=False)


def test_7292_driver_hic_and_chest_reproduce_the_published_values(report_7292):
    driver = next(d for d in report_7292.dummies if d.position == "driver")
    hic36 = driver.get("hic36")
    assert hic36 is not None and hic36.value is not None
    assert hic36.value == pytest.approx(PUBLISHED_HIC, rel=0.02)
    assert hic36.window_s is not None
    assert abs(hic36.window_s[0] - PUBLISHED_T1_S) <= 0.001
    assert abs(hic36.window_s[1] - PUBLISHED_T2_S) <= 0.001
    assert hic36.cfc == 1000 and hic36.channels == ("001", "002", "003")
    chest = driver.get("chest_3ms_g")
    assert chest is not None and chest.value == pytest.approx(PUBLISHED_CHEST_G, rel=0.02)
    assert chest.cfc == 180 and chest.channels == ("013", "014", "015")
    hic15 = driver.get("hic15")
    assert hic15 is not None and hic15.value is not None and hic15.value <= hic36.value
    assert hic15.window_s[1] - hic15.window_s[0] <= 0.015 + 1e-9


def test_7292_published_values_are_read_beside_ours(report_7292):
    driver = next(d for d in report_7292.dummies if d.position == "driver")
    assert driver.published is not None
    assert driver.published.hic == PUBLISHED_HIC
    assert driver.published.hic_t1_s == pytest.approx(PUBLISHED_T1_S)
    assert driver.published.chest_3ms_g == PUBLISHED_CHEST_G
    assert driver.published.femur_left_n == -1789.0 and driver.published.femur_right_n == -5790.0
    assert driver.size == "50M"


def test_parse_ev5_occupants_all_lines():
    occupants = parse_ev5_occupants((EV5 / "v07292.EV5").read_text(encoding="latin-1"))
    assert occupants[("1", "front passenger")].hic == 504.0  # the second OCCUPANT line of the file
    assert occupants[("1", "front passenger")].size == "5F"
    assert occupants[("2", "driver")].chest_3ms_g is None  # NHTSA's 0.0: not given


def test_7292_vehicle_indices_use_the_cg_accelerometer(report_7292):
    v = report_7292.vehicle_dict()
    assert report_7292.vehicle == "1" and v["accelerometer"] == "vehicle_cg"
    for key in ("asi_1998", "asi_2010", "thiv_kmh", "phd_g", "oiv_mps", "ora_g", "olc_g", "clip3ms_g"):
        assert v[key] is not None and math.isfinite(v[key]) and v[key] > 0, key
    assert v["asi_class"] in ("A", "B", "C", "above C")
    asi = report_7292.get("asi_1998")
    assert asi is not None and asi.channels == ("149", "150", "151") and asi.cfc == 180
    assert any("zero yaw" in n for n in report_7292.notes)


def test_7292_missing_dummy_channels_are_null_with_one_line_reasons(report_7292):
    d = report_7292.to_dict()["dummies"][0]
    for key in ("femur_left_n", "femur_right_n", "nij", "chest_deflection_mm"):
        assert d[key] is None
    reasons = [c["reason"] for c in d["criteria"] if c["value"] is None]
    assert len(reasons) == 4
    assert all(r and "\n" not in r for r in reasons)
    assert any("FX, FZ, MY" in r for r in reasons)
    assert all(r in report_7292.notes for r in reasons)


def test_cli_severity_json_has_exactly_the_issue_keys(capsys):
    assert main(["severity", str(EV5), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert {"vehicle", "dummies", "occupant_vs_dummy", "notes"} <= set(data)
    assert {"asi_1998", "asi_2010", "asi_class", "thiv_kmh", "phd_g", "oiv_mps", "ora_g", "olc_g",
            "clip3ms_g"} <= set(data["vehicle"])
    dummy = data["dummies"][0]
    assert {"position", "hic15", "hic15_t1_s", "hic15_t2_s", "hic36", "hic36_t1_s", "hic36_t2_s", "chest_3ms_g",
            "femur_left_n", "femur_right_n", "nij"} <= set(dummy)
    assert dummy["position"] == "driver"
    occ = data["occupant_vs_dummy"][0]
    assert {"position", "paper_model_nrmse", "fitted", "candidates", "a0_paper_g", "a0_fitted_g",
            "chest_3ms_g"} <= set(occ)
    assert {"slack_m", "restraint_hz", "nrmse"} <= set(occ["fitted"])
    assert {c["effect"] for c in occ["candidates"]} >= {"force_limiter", "restraint_damping"}
    assert all({"effect", "nrmse"} <= set(c) for c in occ["candidates"])
    assert occ["fitted"]["nrmse"] <= occ["paper_model_nrmse"]
    assert all(c["nrmse"] <= occ["fitted"]["nrmse"] + 1e-9 for c in occ["candidates"])  # never fitted worse
    bics = [c["delta_bic"] for c in occ["candidates"]]
    assert bics == sorted(bics)  # best first
    assert all(isinstance(n, str) and "\n" not in n for n in data["notes"])


def test_cli_severity_table_and_delimited_file(capsys):
    assert main(["severity", str(SAMPLE)]) == 0
    out = capsys.readouterr().out
    assert "ASI (EN 1317-1:1998" in out and "no dummy channels" in out


def test_cli_severity_bad_file_is_one_line(tmp_path, capsys):
    bad = tmp_path / "x.csv"
    bad.write_text("time,accel\n", encoding="utf-8")
    assert main(["severity", str(bad), "--json"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("crashdash: error:") and err.count("\n") == 1


def _record(channels: dict[str, tuple[ChannelInfo, np.ndarray]], t: np.ndarray) -> CrashRecord:
    def series(name: str) -> Series:
        info, values = channels[name]
        return Series(name=name, time_s=t, values=values, si_unit=info.si_unit, sample_rate_hz=1 / (t[1] - t[0]),
                      unit_in_file=info.unit)

    def signal(name: str) -> Signal:
        s = series(name)
        return Signal(name=name, time_s=t, accel_mps2=s.values, sample_rate_hz=s.sample_rate_hz, unit_in_file="")

    infos = tuple(info for info, _ in channels.values())
    return CrashRecord(source="synthetic", format="test", channels=infos, default_channel=infos[0].name,
                       metadata=Metadata(time_zero="contact"), warnings=(), loader=signal,
                       series_loader=series)


def test_neck_femur_deflection_channels_feed_their_criteria():
    t = np.arange(-0.01, 0.2, 1e-4)
    bump = np.where((t > 0.05) & (t < 0.07), np.sin(np.pi * (t - 0.05) / 0.02), 0.0)

    def dummy(name, part, quantity, axis, unit):
        return ChannelInfo(name=name, description=name, unit=unit, is_acceleration=quantity == "acceleration",
                           quantity=quantity, body="dummy", vehicle="1", position="driver", part=part, axis=axis)

    chans = {
        "vx": (ChannelInfo(name="vx", description="vx", unit="g", quantity="acceleration", body="vehicle",
                           vehicle="1", part="vehicle_cg", axis="x"), -20 * G_MPS2 * bump),
        "fx": (dummy("fx", "neck_upper", "force", "x", "N"), 0 * bump),
        "fz": (dummy("fz", "neck_upper", "force", "z", "N"), 3403.0 * bump),
        "my": (dummy("my", "neck_upper", "moment", "y", "N*m"), 155.0 * bump),
        "fl": (dummy("fl", "femur_left", "force", "z", "N"), -4000.0 * bump),
        "cd": (dummy("cd", "chest_deflection", "displacement", "x", "m"), -0.03 * bump),
    }
    rep = severity_for_record(_record(chans, t), occupant=False)
    d = rep.dummies[0]
    assert d.get("nij").value == pytest.approx(1.0, rel=1e-3)  # half of each 50th-male intercept
    assert d.get("nij").cfc == 600
    assert d.get("femur_left_n").value == pytest.approx(-4000.0, rel=2e-3)
    assert d.get("femur_right_n").value is None and "right femur" in d.get("femur_right_n").reason
    assert d.get("chest_deflection_mm").value == pytest.approx(30.0, rel=2e-3)
    assert d.get("hic15").value is None and "head X, Y and Z" in d.get("hic15").reason
    assert rep.to_dict()["occupant_vs_dummy"] == []
    assert any("dummy size is not given" in n for n in rep.notes)
    from crashdash.severity.figures import loads_figure

    fig = loads_figure(d)
    assert fig is not None and len(fig.data) == 4  # femur left and chest deflection, each with its peak marked


def test_batch_and_compare_get_the_severity_columns(tmp_path):
    from crashdash.batch import run_batch
    from crashdash.compare import ComparedTest, compare_metrics

    result = run_batch([str(EV5)], jobs=1)
    row = result.rows[0]
    assert row["error"] is None, row["error"]
    assert row["severity.by_dummy.driver.hic36"] == pytest.approx(PUBLISHED_HIC, rel=0.02)
    assert row["severity.by_dummy.driver.published_hic"] == PUBLISHED_HIC
    assert row["severity.vehicle.asi_1998"] is not None
    other = dict(row, **{"severity.by_dummy.driver.hic36": 2 * row["severity.by_dummy.driver.hic36"]})
    cmp = compare_metrics([ComparedTest("a", row), ComparedTest("b", other)])
    i = cmp.keys.index("severity.by_dummy.driver.hic36")
    assert cmp.labels[i] == "driver HIC36"
    assert cmp.relative[i][1] == pytest.approx(1.0)
    assert "severity.vehicle.olc_g" in cmp.keys


def test_a_record_too_short_for_a_window_gives_reasons_not_an_error():
    t = np.arange(-0.002, 0.025, 1e-4)  # 25 ms after contact: shorter than the 50 ms ASI window
    vx = ChannelInfo(name="vx", description="vx", unit="g", quantity="acceleration", body="vehicle", vehicle="1",
                     part="vehicle_cg", axis="x")
    rep = severity_for_record(_record({"vx": (vx, np.where(t > 0, -300 * G_MPS2, 0.0))}, t), occupant=False)
    asi98 = rep.get("asi_1998")
    assert asi98.value is None and "shorter than the 0.05 s" in asi98.reason
    assert rep.get("oiv_mps").value is not None  # 300 g: the 0.6 m flail space is crossed at 20 ms
    assert rep.get("ora_g").value is None and "10 ms" in rep.get("ora_g").reason
    assert all("\n" not in n for n in rep.notes)


def test_ev5_and_iso_mme_sets_of_one_truth_give_the_same_severity():
    """crashdash.synth_sets writes one synthetic truth as an EV5 set and as an ISO-MME folder: the readers' taxonomy
    must lead every criterion to the same channels and numbers."""
    from crashdash.readers import read_crash_bytes
    from crashdash.synth_sets import ev5_set, isomme_set

    a = severity_for_record(read_crash_bytes(ev5_set()), occupant=False).to_dict()
    b = severity_for_record(read_crash_bytes(isomme_set()), occupant=False).to_dict()
    assert a["vehicle"]["accelerometer"] == b["vehicle"]["accelerometer"] == "vehicle_cg"
    for key in ("asi_1998", "asi_2010", "thiv_kmh", "oiv_mps", "olc_g"):
        assert a["vehicle"][key] == pytest.approx(b["vehicle"][key], rel=1e-9), key
    da, db = a["dummies"][0], b["dummies"][0]
    assert da["position"] == db["position"] == "driver"
    assert da["hic36"] == pytest.approx(db["hic36"], rel=1e-9) and da["hic36"] > 0
    assert da["chest_3ms_g"] == pytest.approx(db["chest_3ms_g"], rel=1e-9)
    # the sets carry head and chest X only: computed from X, with the note saying it is a lower bound
    assert any("head X acceleration only" in n and "lower bound" in n for n in a["notes"])


def test_figures_mark_the_windows_and_peaks(report_7292):
    from crashdash.severity import figures

    driver = report_7292.dummies[0]
    hic = figures.hic_figure(driver)
    shapes = [s for s in hic.layout.shapes if s.type == "rect"]
    assert len(shapes) == 2  # the HIC36 and HIC15 windows
    assert any((t.name or "").startswith("HIC36 = 1115 (84.72–106.64 ms)") for t in hic.data)
    assert {round(s.x0, 5) for s in shapes} == {0.08472, 0.0904}
    assert any("published by the lab: HIC 1114" in (t.name or "") for t in hic.data)
    chest = figures.chest_figure(driver)
    assert any("3 ms clip = 59.2 g" in (t.name or "") for t in chest.data)
    assert figures.loads_figure(driver) is None  # 7292's shipped channels have no femur or deflection
    assert len(figures.asi_figure(report_7292).data) == 4  # two editions, each with its maximum marked
    rows = figures.criteria_rows(report_7292)
    assert any(r["criterion"].startswith("HIC36") and r["published by the lab"] == 1114.0 for r in rows)


def _roadside_record(t: np.ndarray, *, second_impact_s: float | None = None) -> CrashRecord:
    """A vehicle CG accelerometer in x, y, z: a 100 ms roadside-like impact at contact (12 g x, 8 g y, 2 g z),
    quiet afterwards, with an optional second 10 g bump in x at ``second_impact_s``."""
    bump = np.where((t > 0) & (t < 0.1), np.sin(np.pi * np.clip(t, 0, 0.1) / 0.1), 0.0)
    x = -12 * G_MPS2 * bump
    if second_impact_s is not None:
        s = second_impact_s
        x = x - 10 * G_MPS2 * np.where((t > s) & (t < s + 0.05), np.sin(np.pi * np.clip(t - s, 0, 0.05) / 0.05), 0.0)

    def cg(axis: str) -> ChannelInfo:
        return ChannelInfo(name=f"a{axis}", description=f"CG {axis}", unit="g", quantity="acceleration",
                           body="vehicle", vehicle="1", part="vehicle_cg", axis=axis)

    return _record({"ax": (cg("x"), x), "ay": (cg("y"), 8 * G_MPS2 * bump), "az": (cg("z"), 2 * G_MPS2 * bump)}, t)


def test_a_long_record_gives_the_criteria_of_its_impact_over_a_bounded_span():
    """A 20 s recording of a 100 ms impact: the criteria read 1 s before to 3 s after contact (channels of that many
    samples, not the record's), say so once, and equal those of the same impact recorded for 0.6 s."""
    from crashdash.severity.record import CRITERIA_LEAD_S, CRITERIA_SPAN_S

    fs = 10_000.0
    short = severity_for_record(_roadside_record(np.arange(-0.05, 0.6, 1 / fs)), occupant=False)
    long = severity_for_record(_roadside_record(np.arange(-2.0, 20.0, 1 / fs)), occupant=False)
    n = long.vehicle_inputs.x.time_s.size
    assert n == pytest.approx((CRITERIA_LEAD_S + CRITERIA_SPAN_S) * fs, abs=2)
    assert long.vehicle_inputs.y.time_s.size == n
    assert sum("the criteria read -1 s to 3 s" in note for note in long.notes) == 1
    assert not any("criteria read" in note for note in short.notes)
    for key in ("asi_2010", "asi_1998", "thiv_kmh", "phd_g", "oiv_mps", "ora_g", "olc_g"):
        a, b = short.get(key).value, long.get(key).value
        assert a is not None and b == pytest.approx(a, rel=1e-3, abs=1e-6), key
    assert short.get("asi_2010").value > 0.3  # the impact itself is there, not a window of quiet


def test_a_second_impact_after_the_span_is_pointed_out():
    from crashdash.pulse import PulseSettings, process_pulse

    def report(second_impact_s: float | None):
        record = _roadside_record(np.arange(-0.05, 8.0, 1e-4), second_impact_s=second_impact_s)
        pulse = process_pulse(record.signal("ax"), v0_mps=20.0, mass_kg=1500.0,
                              settings=PulseSettings(detect_contact=None), channels_used=("ax",))
        return severity_for_record(record, pulse=pulse, occupant=False)

    later = [note for note in report(5.0).notes if "later impact" in note]
    assert len(later) == 1 and "at 5.0" in later[0] and "10 g" in later[0], later
    assert not any("later impact" in note for note in report(None).notes)
