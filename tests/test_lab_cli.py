"""``crashdash diagnose`` / ``crashdash fit`` in-process through crashdash.cli.main."""

from __future__ import annotations

import csv
import json

import pytest

from crashdash.cli import main
from crashdash.lab.hidden import case_file_text, standard_cases

CASES = {c.name: c for c in standard_cases()}


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    root = tmp_path_factory.mktemp("lab_cli")
    out = {}
    for name in ("plastic_unloading", "control_a"):
        path = root / f"{name}.csv"
        path.write_text(case_file_text(CASES[name]))
        out[name] = path
    return out


def _run(capsys, argv):
    code = main([str(a) for a in argv])
    cap = capsys.readouterr()
    return code, cap.out, cap.err


def test_diagnose_json_suggests_the_hidden_effect(files, capsys):
    case = CASES["plastic_unloading"]
    code, out, err = _run(capsys, ["diagnose", files["plastic_unloading"], "--mass", case.mass_kg, "--v0", case.v0_mps,
                                   "--json"])
    assert code == 0, err
    d = json.loads(out)
    assert set(d) == {"baseline", "noise_floor_nrmse", "candidates", "verdict", "suggested_effect"}
    assert {"model", "nrmse", "adequate"} <= set(d["baseline"]) and d["baseline"]["model"] == "kelvin"
    assert d["baseline"]["adequate"] is False and d["verdict"] == "missing_effect"
    assert d["suggested_effect"] == "plastic_unloading" == d["candidates"][0]["effect"]
    for c in d["candidates"]:
        assert set(c) == {"effect", "model", "nrmse", "improvement", "explanation"}
        assert c["model"] == f"kelvin+{c['effect']}"
    assert d["candidates"][0]["nrmse"] < d["baseline"]["nrmse"]


def test_diagnose_with_base_and_human_output(files, capsys):
    case = CASES["control_a"]
    code, out, _ = _run(capsys, ["diagnose", files["control_a"], "--mass", case.mass_kg, "--v0", case.v0_mps,
                                 "--base", "kelvin+sensor_offset", "--json"])
    assert code == 0
    d = json.loads(out)
    assert d["baseline"]["model"] == "kelvin+sensor_offset"
    assert d["verdict"] == "adequate" and d["suggested_effect"] is None
    assert "sensor_offset" not in [c["effect"] for c in d["candidates"]]
    code, out, _ = _run(capsys, ["diagnose", files["control_a"], "--mass", case.mass_kg, "--v0", case.v0_mps])
    assert code == 0 and "verdict" in out and "ISO/TS 18571" in out


def test_fit_json_csv_and_what_if(files, capsys, tmp_path):
    case = CASES["plastic_unloading"]
    pred = tmp_path / "pred.csv"
    code, out, err = _run(capsys, ["fit", files["plastic_unloading"], "--mass", case.mass_kg, "--v0", case.v0_mps,
                                   "--model", "kelvin+plastic_unloading", "--out", pred, "--predict-v0", 8.0,
                                   "--json"])
    assert code == 0, err
    d = json.loads(out)
    assert {"model", "parameters", "nrmse", "adequate", "max_crush_m", "time_of_max_crush_s", "restitution"} <= set(d)
    assert d["model"] == "kelvin+plastic_unloading" and d["adequate"] is True
    # the truth's unloading ratio is 8 (crashdash.lab.hidden)
    assert d["parameters"]["unloading_ratio"] == pytest.approx(8.0, rel=0.1)
    p = d["prediction"]
    assert p["v0_mps"] == 8.0 and p["max_crush_m"] < d["max_crush_m"]
    assert {"time_of_max_crush_s", "restitution", "esw_mps2", "occupant_a0_mps2"} <= set(p)
    with open(pred, newline="") as fh:
        rows = list(csv.reader(fh))
    assert rows[0] == ["time_s", "measured_accel_mps2", "model_accel_mps2", "model_velocity_mps", "model_crush_m"]
    body = [[float(v) for v in r] for r in rows[1:]]
    assert body[0][0] == 0.0 and len(body) > 500
    assert min(r[1] for r in body) < 0 and min(r[2] for r in body) < 0  # SAE sign: negative while decelerating
    assert body[0][3] == pytest.approx(case.v0_mps, rel=1e-3)


def test_fit_human_output(files, capsys):
    case = CASES["control_a"]
    code, out, _ = _run(capsys, ["fit", files["control_a"], "--mass", case.mass_kg, "--v0", case.v0_mps,
                                 "--predict-mass", 1500])
    assert code == 0 and "k_n_per_m" in out and "what-if" in out


@pytest.mark.parametrize("extra", [
    ["--model", "kelvin+warp_drive"],
    ["--model", "maxwell"],
    ["--gaussian", "3"],
    ["--mass", "-3"],
])
def test_bad_input_is_one_line_and_exit_2(files, capsys, extra):
    code, out, err = _run(capsys, ["fit", files["control_a"], "--v0", 15.6, *(["--mass", 1200] if "--mass" not in
                                                                           extra else []), *extra])
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and "Traceback" not in err


def test_missing_file_and_base_errors(capsys, files, tmp_path):
    code, _, err = _run(capsys, ["diagnose", tmp_path / "nope.csv", "--mass", 1000, "--v0", 10])
    assert code == 2 and err.count("\n") == 1
    code, _, err = _run(capsys, ["diagnose", files["control_a"], "--mass", 1000, "--v0", 10, "--base", "kelvin+x"])
    assert code == 2 and "Unknown effect" in err
