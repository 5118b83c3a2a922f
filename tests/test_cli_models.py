"""``crashdash kelvin`` and ``crashdash occupant`` run in-process."""

from __future__ import annotations

import json

import pytest

from crashdash.cli import main

FIESTA = ["--v0", "11", "--tm", "0.11", "--crush", "0.84", "--mass", "873"]


def _json(capsys) -> dict:
    out = capsys.readouterr().out
    return json.loads(out)


def test_kelvin_fiesta_infeasible_json(capsys):
    # Pawlus et al. section 6.3 data: t_c/t_m = 0.694 > 2/pi -> no Kelvin solution (docs/theory/models.md, errata)
    assert main(["kelvin", *FIESTA, "--json"]) == 0
    d = _json(capsys)
    assert d["feasible"] is False
    assert d["ratio"] == pytest.approx(0.694, abs=5e-4)
    assert "back-loaded" in d["message"]
    assert {"ratio", "feasible", "zeta", "f_hz", "k_n_per_m", "c_ns_per_m", "message"} <= set(d)


def test_kelvin_fiesta_paper_reading_json(capsys):
    # Pawlus et al. 6.3: zeta = 0.05 -> f = 2.2 Hz -> k = 166,809 N/m, c = 1,207 N s/m (with f rounded to 2.2 Hz);
    # with the unrounded f = 0.2423/0.11 Hz the same reading gives k ≈ 167,281, c ≈ 1,208 (0.3 % higher)
    assert main(["kelvin", *FIESTA, "--zeta", "0.05", "--json"]) == 0
    d = _json(capsys)
    assert d["zeta"] == 0.05 and d["f_hz"] == pytest.approx(2.2, abs=0.005)
    assert d["k_n_per_m"] == pytest.approx(166809, rel=0.004)
    assert d["c_ns_per_m"] == pytest.approx(1207, rel=0.004)
    assert main(["kelvin", *FIESTA, "--zeta", "0.05", "--f", "2.2", "--json"]) == 0
    d = _json(capsys)
    assert d["k_n_per_m"] == pytest.approx(166809, abs=1)
    assert d["c_ns_per_m"] == pytest.approx(1207, abs=0.5)


def test_kelvin_table(capsys):
    assert main(["kelvin", "--v0", "11", "--tm", "0.11", "--crush", "0.5", "--mass", "873"]) == 0
    out = capsys.readouterr().out
    assert "feasible   yes" in out and "N/m" in out


def test_occupant_paper_json(capsys):
    # Pawlus et al. 6.4: a0 = 334 m/s^2 = 34 g
    assert main(["occupant", "--v0", "11", "--crush", "0.84", "--tm", "0.11", "--slack", "0.6",
                 "--restraint-hz", "6", "--json"]) == 0
    d = _json(capsys)
    assert d["a0_mps2"] == pytest.approx(334, abs=1)
    assert d["esw_mps2"] == pytest.approx(72.0, abs=0.05)
    assert d["daf"] == pytest.approx(4.64, abs=5e-3)
    assert d["t_star_method"] == "ridedown"
    assert {"esw_mps2", "t_star_s", "v_star_mps", "ridedown", "daf", "a0_mps2", "a0_g"} <= set(d)


def test_occupant_table(capsys):
    assert main(["occupant", "--v0", "11", "--crush", "0.84", "--tm", "0.11", "--slack", "0.6",
                 "--restraint-hz", "6", "--t-star", "square_wave"]) == 0
    out = capsys.readouterr().out
    assert "a0" in out and "eq. 23" in out


@pytest.mark.parametrize("argv", [
    ["kelvin", "--v0", "11", "--tm", "0.11", "--crush", "0.84", "--mass", "-873"],
    ["kelvin", "--v0", "11", "--tm", "0", "--crush", "0.84", "--mass", "873"],
    ["kelvin", *FIESTA, "--zeta", "-1"],
    ["kelvin", "--v0", "abc", "--tm", "0.11", "--crush", "0.84", "--mass", "873"],
    ["occupant", "--v0", "11", "--crush", "0.84", "--tm", "0.11", "--slack", "0", "--restraint-hz", "6"],
    ["occupant", "--v0", "11", "--crush", "0.84", "--tm", "0.11", "--slack", "0.6"],
])
def test_bad_input_exit_2_one_line(argv, capsys):
    try:
        code = main(argv)
    except SystemExit as exc:  # argparse usage errors
        code = exc.code
    assert code == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1


def test_error_names_the_flag(capsys):
    assert main(["kelvin", "--v0", "11", "--tm", "0", "--crush", "0.84", "--mass", "873"]) == 2
    assert "--tm must be" in capsys.readouterr().err
    assert main(["occupant", "--v0", "11", "--crush", "0.84", "--tm", "0.11", "--slack", "0.6",
                 "--restraint-hz", "-6"]) == 2
    assert "--restraint-hz must be" in capsys.readouterr().err
    assert main(["kelvin", *FIESTA, "--zeta", "0", "--json"]) == 0  # zeta = 0 (an undamped spring) is allowed
    assert _json(capsys)["zeta"] == 0.0
