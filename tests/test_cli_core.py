"""``crashdash analyze`` / ``channels``: the JSON contract, the numbers against closed forms, and the error behaviour."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

from crashdash.cli import main
from crashdash.synth import kelvin_test_file

REPO = Path(__file__).resolve().parents[1]
NHTSA = REPO / "samples" / "nhtsa-7292-taurus"

ANALYZE_KEYS = {
    "source", "channel", "sample_rate_hz", "cfc", "contact_time_s", "mass_kg", "impact_speed_mps", "peak_decel_g",
    "peak_time_s", "max_crush_m", "time_of_max_crush_s", "separation_time_s", "rebound_speed_mps", "restitution",
    "delta_v_mps", "esw_mps2", "centroid_time_s", "tc_over_tm", "warnings", "kelvin_method1", "kelvin_fit",
    "maxwell_fit", "occupant",
}


def kelvin_truth(v0: float, zeta: float, f_hz: float) -> tuple[float, float]:
    """t_m and C of a Kelvin impact, written out from Pawlus et al. section 2 (not from crashdash)."""
    omega = 2 * math.pi * f_hz
    r = math.sqrt(1 - zeta**2)
    tm = math.atan(r / zeta) / r / omega
    return tm, v0 / omega * math.exp(-zeta * omega * tm)


def run_json(capsys, *argv: str) -> dict:
    code = main(list(argv))
    out = capsys.readouterr().out
    assert code == 0, out
    return json.loads(out)  # exactly one JSON object: json.loads refuses trailing text


@pytest.fixture()
def kelvin_csv(tmp_path: Path) -> Path:
    path = tmp_path / "kelvin.csv"
    path.write_text(kelvin_test_file(zeta=0.25, f_hz=6.0, impact_speed_kmh=40.0, mass_kg=1200.0, seed=3,
                                     contact_delay_s=0.004))
    return path


def test_analyze_json_has_every_key_and_the_closed_form_numbers(capsys, kelvin_csv: Path) -> None:
    data = run_json(capsys, "analyze", str(kelvin_csv), "--json")
    assert ANALYZE_KEYS <= set(data)
    v0 = 40 / 3.6
    tm, crush = kelvin_truth(v0, 0.25, 6.0)
    assert data["mass_kg"] == 1200.0  # from the file's metadata line
    assert data["impact_speed_mps"] == pytest.approx(v0)
    assert data["time_of_max_crush_s"] == pytest.approx(tm, rel=0.02)
    assert data["max_crush_m"] == pytest.approx(crush, rel=0.02)
    assert data["esw_mps2"] == pytest.approx(v0**2 / (2 * data["max_crush_m"]))
    assert data["contact_time_s"] == pytest.approx(0.004, abs=1e-3)
    assert data["kelvin_method1"]["feasible"] is True
    assert data["kelvin_method1"]["zeta"] == pytest.approx(0.25, abs=0.02)
    assert data["kelvin_fit"]["zeta"] == pytest.approx(0.25, rel=0.03)
    assert data["kelvin_fit"]["f_hz"] == pytest.approx(6.0, rel=0.02)
    assert data["occupant"]["esw_mps2"] == pytest.approx(data["esw_mps2"])


def test_flags_override_metadata_and_units(capsys, kelvin_csv: Path) -> None:
    data = run_json(capsys, "analyze", str(kelvin_csv), "--json", "--mass", "1500", "--v0-kmh", "40", "--cfc", "180",
                    "--no-fit")
    assert data["mass_kg"] == 1500.0
    assert data["cfc"] == 180
    assert data["kelvin_fit"] is None and data["maxwell_fit"] is None
    data = run_json(capsys, "analyze", str(kelvin_csv), "--json", "--v0", "11.1111111", "--no-filter", "--no-fit")
    assert data["cfc"] is None
    assert data["impact_speed_mps"] == pytest.approx(11.1111111)


def test_decel_positive_export_gives_the_same_crush(capsys, tmp_path: Path) -> None:
    sae, flipped = tmp_path / "sae.csv", tmp_path / "flipped.csv"
    sae.write_text(kelvin_test_file(seed=1))
    flipped.write_text(kelvin_test_file(seed=1, sign="decel_positive"))
    a = run_json(capsys, "analyze", str(sae), "--json", "--no-fit")
    b = run_json(capsys, "analyze", str(flipped), "--json", "--no-fit")
    assert b["sign_flipped"] is True and a["sign_flipped"] is False
    assert b["max_crush_m"] == pytest.approx(a["max_crush_m"], rel=1e-9)
    # forcing the wrong convention is honoured and leaves no zero-velocity crossing: null figures plus a warning
    c = run_json(capsys, "analyze", str(flipped), "--json", "--no-fit", "--sign", "sae")
    assert c["max_crush_m"] is None and c["kelvin_method1"] is None
    assert c["warnings"]


def test_human_table_mentions_the_key_figures(capsys, kelvin_csv: Path) -> None:
    assert main(["analyze", str(kelvin_csv)]) == 0
    out = capsys.readouterr().out
    for label in ("max dynamic crush C", "time of max crush t_m", "restitution (COR)", "Kelvin method 1", "occupant"):
        assert label in out


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["analyze", "does-not-exist.csv"], "does-not-exist.csv"),
        (["analyze", "{csv}", "--mass", "-3"], "--mass"),
        (["analyze", "{csv}", "--v0", "0"], "--v0"),
        (["analyze", "{csv}", "--cfc", "90"], "--cfc"),
        (["analyze", "{csv}", "--channel", "nope"], "nope"),
        (["analyze", "{headerless}"], "unit"),
        (["analyze", "{headerless}", "--time-unit", "s", "--accel-unit", "g"], "mass"),
        (["analyze", "{empty}"], "empty"),
        (["frobnicate"], "invalid choice"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(capsys, tmp_path: Path, argv: list[str], needle: str) -> None:
    csv = tmp_path / "k.csv"
    csv.write_text(kelvin_test_file())
    headerless = tmp_path / "h.csv"
    headerless.write_text("\n".join(f"{i / 10000},{-10 * math.sin(math.pi * i / 1000):.4f}" for i in range(1000)))
    empty = tmp_path / "e.csv"
    empty.write_text("")
    argv = [a.format(csv=csv, headerless=headerless, empty=empty) for a in argv]
    code = main(argv)
    err = capsys.readouterr().err
    assert code == 2
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) in (1, 2), err  # argparse prints a usage line before its one-line error
    assert needle.lower() in lines[-1].lower()
    assert "Traceback" not in err


@pytest.mark.skipif(not NHTSA.exists(), reason="shared NHTSA test 7292 folder not present")
def test_channels_and_analyze_on_real_nhtsa_ev5(capsys) -> None:
    listing = run_json(capsys, "channels", str(NHTSA / "v07292.EV5"), "--json")
    assert listing["format"] == "nhtsa-ev5"
    assert listing["mass_kg"] == 1735.0  # SOURCE.md: vehicle 1 test weight
    assert listing["impact_speed_mps"] == pytest.approx(113.4 / 3.6)
    assert len(listing["channels"]) == 28
    data = run_json(capsys, "analyze", str(NHTSA), "--json", "--no-fit")
    assert data["sample_rate_hz"] == pytest.approx(12_500.0)
    assert ANALYZE_KEYS <= set(data)


def test_python_dash_m_entry_point(kelvin_csv: Path) -> None:
    proc = subprocess.run([sys.executable, "-m", "crashdash", "analyze", str(kelvin_csv), "--json", "--no-fit"],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout)["channel"]
    proc = subprocess.run([sys.executable, "-m", "crashdash", "analyze", "missing.csv"], capture_output=True,
                          text=True, timeout=120)
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1


def test_command_table_matches_what_each_module_registers() -> None:
    import argparse
    import importlib

    from crashdash.cli import _COMMAND_MODULES

    for module, commands in _COMMAND_MODULES.items():
        sub = argparse.ArgumentParser().add_subparsers()
        importlib.import_module(module).register(sub)
        assert tuple(sub.choices) == commands, module


def test_analyze_does_not_import_the_model_lab() -> None:
    code = ("import sys; from crashdash.cli import main; main(['analyze', '--help'])\n"
            "print('crashdash.lab' in sys.modules)")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert proc.stdout.strip().splitlines()[-1] == "False"


def test_top_level_help_lists_every_command(capsys) -> None:
    from crashdash.cli import _COMMAND_MODULES

    assert main(["--help"]) == 0
    out = capsys.readouterr().out
    for commands in _COMMAND_MODULES.values():
        for command in commands:
            assert command in out
