"""The channel taxonomy every reader fills (docs/ARCHITECTURE.md, "Channel taxonomy") and TestMetadata.time_zero."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from crashdash.errors import CrashDataError
from crashdash.readers import read_crash_bytes, read_crash_file
from crashdash.readers._signal import si_factor
from crashdash.readers.isomme import _taxonomy
from crashdash.record import ChannelInfo
from crashdash.synth_sets import ev5_set, isomme_set

TAURUS = Path(__file__).resolve().parents[1] / "samples" / "nhtsa-7292-taurus"


def test_taurus_taxonomy_from_its_instrumentation_lines():
    rec = read_crash_file(TAURUS)
    assert rec.metadata.time_zero == "contact"  # EV5: the channel time base starts at first contact
    by = {c.name: c for c in rec.channels}
    # v07292.EV5: "1|145|AC|NA|DSLF|XG|…|AM|P|" and "1|147|AC|NA|DSRF|XG|…", "1|1|AC|01|HDCG|XL|…",
    # "2|271|AC|NA|DSLF|XG|…", "1|149|AC|NA|VECG|XG|…"
    assert (by["145"].body, by["145"].vehicle, by["145"].part, by["145"].axis) == ("vehicle", "1", "sill_left", "x")
    assert (by["147"].part, by["147"].location_code, by["147"].primary) == ("sill_right", "DSRF", True)
    assert (by["001"].body, by["001"].position, by["001"].part, by["001"].axis) == ("dummy", "driver", "head", "x")
    assert (by["013"].part, by["013"].quantity, by["013"].si_unit) == ("chest", "acceleration", "m/s^2")
    assert (by["271"].vehicle, by["271"].part) == ("2", "sill_left")
    assert by["149"].part == "vehicle_cg" and by["152"].part == "other"
    assert [c.name for c in rec.find(body="vehicle", vehicle="1", axis="x", part=("sill_left", "sill_right"))] \
        == ["145", "147"]
    assert rec.find(body="barrier") == ()


def test_series_loads_any_channel_in_si():
    rec = read_crash_bytes(ev5_set())
    cell = rec.find(part="barrier_cell")[0]
    assert (cell.body, cell.vehicle, cell.quantity, cell.unit, cell.si_unit) == ("barrier", "", "force", "NWT", "N")
    series = rec.series(cell.name)
    assert series.si_unit == "N" and series.sample_rate_hz == pytest.approx(1e4)
    accel = rec.series("001")
    np.testing.assert_array_equal(accel.values, rec.signal("001").accel_mps2)
    dead = rec.find(part="barrier_cell")[-1]  # the last cells of a synthetic set are dead (all zero)
    assert np.ptp(rec.series(dead.name).values) == 0.0  # kept: a dead cell must not break a sum
    with pytest.raises(CrashDataError, match="not an acceleration"):
        rec.signal(dead.name)
    with pytest.raises(CrashDataError, match="No channel"):
        rec.series("999")


def test_an_acceleration_series_is_its_signal():
    # ISO-MME and the delimited reader (no series loader of its own) give an acceleration channel's Series as the
    # Signal's samples, unit m/s^2, through Signal.as_series
    for rec in (read_crash_bytes(isomme_set()), read_crash_bytes({"t.csv": b"time_s,a_g\n" + b"".join(
            f"{i * 1e-4:.4f},{-(i % 40) * 0.5}\n".encode() for i in range(400))})):
        name = rec.default_channel
        sig, series = rec.signal(name), rec.series(name)
        assert (series.name, series.si_unit, series.unit_in_file, series.warnings) == (
            sig.name, "m/s^2", sig.unit_in_file, sig.warnings)
        np.testing.assert_array_equal(series.values, sig.accel_mps2)
        np.testing.assert_array_equal(series.time_s, sig.time_s)
        assert series.sample_rate_hz == sig.sample_rate_hz


def test_find_criteria():
    rec = read_crash_bytes(isomme_set())
    assert [c.part for c in rec.find(body="vehicle", part=("rear_seat_left", "rear_seat_right"))] == [
        "rear_seat_left", "rear_seat_right"]
    assert len(rec.find(body="barrier", part="barrier_cell", axis="x")) == 16
    assert rec.find(body="dummy", position="driver", part="head")[0].axis == "x"
    with pytest.raises(CrashDataError, match="unknown criteria"):
        rec.find(colour="red")


@pytest.mark.parametrize("code, expected", [
    # ISO/TS 13499 codes: object, seat, main location, fine locations, dimension, direction, filter class
    ("10SILLLE0000ACXP", ("vehicle", "1", "", "sill_left", "acceleration", "x")),
    ("10BPILRI0000ACXP", ("vehicle", "1", "", "sill_right", "acceleration", "x")),
    ("10SECMLE0000ACXP", ("vehicle", "1", "", "rear_seat_left", "acceleration", "x")),
    ("10VEHCCG0000ACXP", ("vehicle", "1", "", "vehicle_cg", "acceleration", "x")),
    ("10ENGN000000ACXP", ("vehicle", "1", "", "engine", "acceleration", "x")),
    ("11HEAD0000H3ACRA", ("dummy", "1", "driver", "head", "acceleration", "resultant")),
    ("13CHST0000H3DSXC", ("dummy", "1", "front passenger", "chest_deflection", "displacement", "x")),
    ("11FEMRLE00H3FOZB", ("dummy", "1", "driver", "femur_left", "force", "z")),
    ("11NECKUP00H3FOZA", ("dummy", "1", "driver", "neck_upper", "force", "z")),
    ("B0FBAR010200FOXP", ("barrier", "", "", "barrier_cell", "force", "x")),
    ("B0FBARSU0000FOXP", ("barrier", "", "", "other", "force", "x")),  # a lab's own sum is not a cell
])
def test_iso_codes(code, expected):
    info = _taxonomy(code, key="001", description=code, unit="", is_accel=code[12:14] == "AC",
                     driver_position="1")
    assert (info.body, info.vehicle, info.position, info.part, info.quantity, info.axis) == expected


def test_iso_driver_position_swaps_the_seats():
    info = _taxonomy("13HEAD0000H3ACXP", key="1", description="", unit="g", is_accel=True, driver_position="3")
    assert info.position == "driver"


def test_channel_info_defaults_and_validation():
    old = ChannelInfo(name="a", description="a", unit="g")
    assert (old.quantity, old.si_unit, old.body, old.part, old.primary) == ("acceleration", "m/s^2", "", "other",
                                                                            True)
    assert ChannelInfo(name="f", description="", unit="N", is_acceleration=False).quantity == "other"
    with pytest.raises(CrashDataError, match="part"):
        ChannelInfo(name="x", description="", unit="", part="elbow")


def test_si_factors():
    assert si_factor("G'S") == (pytest.approx(9.80665), "m/s^2")
    assert si_factor("NWT") == (1.0, "N") and si_factor("kN") == (1000.0, "N")
    assert si_factor("mm") == (1e-3, "m") and si_factor("Nm") == (1.0, "N*m")
    assert si_factor("deg/s")[0] == pytest.approx(np.pi / 180)
    assert si_factor("furlong") == (1.0, "")


def test_delimited_time_zero_line():
    body = "\n".join(f"{i * 1e-4:.4f},{-np.sin(i / 50):.4f}" for i in range(200))
    assert read_crash_bytes({"a.csv": f"# time_zero: contact\ntime_s,a_g\n{body}".encode()}).metadata.time_zero \
        == "contact"
    assert read_crash_bytes({"a.csv": f"time_s,a_g\n{body}".encode()}).metadata.time_zero == "unknown"
    odd = read_crash_bytes({"a.csv": f"# time_zero: trigger\ntime_s,a_g\n{body}".encode()})
    assert odd.metadata.time_zero == "unknown" and any("time_zero" in w for w in odd.warnings)


def test_plain_ev5_channel_files_parse_like_the_general_parser():
    from crashdash.readers.delimited import parse_table
    from crashdash.readers.ev5 import _plain_xy

    raw = (TAURUS / "channels" / "v07292.145").read_bytes()
    np.testing.assert_array_equal(_plain_xy(raw), parse_table(raw, label="145").data)
    assert _plain_xy(b"time value\n0 1\n") is None  # a header: the general parser decides
    assert _plain_xy(b"0 1\n\n1 2\n") is None and _plain_xy(b"0 1 2\n") is None and _plain_xy(b"") is None
    assert _plain_xy(b"0\t1\r\n1\t2").tolist() == [[0.0, 1.0], [1.0, 2.0]]
    files = ev5_set()
    files["v90001.001"] = b"# a comment line\n" + files["v90001.001"]
    sig = read_crash_bytes(files).signal("001")
    assert sig.time_s.size == read_crash_bytes(ev5_set()).signal("001").time_s.size
