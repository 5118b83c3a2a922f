"""Test comparison: metrics side by side with differences, processed-signal CSVs, batch results, overlay figure."""

from __future__ import annotations

import numpy as np
import pytest

from crashdash.compare import (
    SIGNAL_COLUMNS,
    ComparedTest,
    compare_metrics,
    overlay_figure,
    read_signals_csv,
    signals_csv,
    read_results_csv,
)
from crashdash.errors import CrashDataError


def _test(name: str, crush: float, peak: float, with_signals: bool = True) -> ComparedTest:
    t = np.linspace(0.0, 0.1, 11)
    arrays = dict(time_s=t, accel_mps2=-peak * 9.80665 * np.sin(np.pi * t / 0.1), velocity_mps=10.0 - 100 * t,
                  crush_m=crush * t / 0.1) if with_signals else {}
    return ComparedTest(name=name, metrics={"max_crush_m": crush, "peak_decel_g": peak, "restitution": None,
                                            "kelvin_fit.k_n_per_m": 2.0e5, "format": "delimited"}, **arrays)


def test_relative_differences_and_highlights():
    tests = [_test("A", 0.50, 30.0), _test("B", 0.52, 30.6), _test("C", 0.40, 36.0)]
    cmp = compare_metrics(tests, threshold=0.05)
    assert cmp.keys == ("peak_decel_g", "max_crush_m", "kelvin_fit.k_n_per_m")  # COMPARED_METRICS order; COR dropped
    row = cmp.keys.index("max_crush_m")
    assert cmp.values[row] == (0.50, 0.52, 0.40)
    # (0.52 - 0.50)/0.50 = +4 % (not highlighted at 5 %), (0.40 - 0.50)/0.50 = -20 %
    assert cmp.relative[row][0] == 0.0
    assert cmp.relative[row][1] == pytest.approx(0.04)
    assert cmp.relative[row][2] == pytest.approx(-0.20)
    assert cmp.highlight[row] == (False, False, True)
    peak = cmp.keys.index("peak_decel_g")
    assert cmp.highlight[peak] == (False, False, True)  # +2 % and +20 %
    frame = cmp.to_frame()
    assert list(frame.columns) == ["metric", "unit", "A", "B", "C", "Δ B [%]", "Δ C [%]"]
    assert frame.loc[row, "Δ C [%]"] == pytest.approx(-20.0)


def test_reference_can_be_any_test_and_zero_reference_gives_no_ratio():
    a, b = _test("A", 0.5, 30.0), _test("B", 0.6, 30.0)
    cmp = compare_metrics([a, b], reference=1)
    row = cmp.keys.index("max_crush_m")
    assert cmp.relative[row][0] == pytest.approx(-1.0 / 6.0)  # (0.5 - 0.6)/0.6
    zero = ComparedTest(name="Z", metrics={"max_crush_m": 0.0})
    cmp = compare_metrics([zero, a])
    assert cmp.relative[cmp.keys.index("max_crush_m")] == (None, None)


@pytest.mark.parametrize(("kwargs", "message"), [({"reference": 5}, "reference must be"),
                                                 ({"threshold": 0.0}, "threshold must be")])
def test_bad_comparison_arguments(kwargs, message):
    with pytest.raises(CrashDataError, match=message):
        compare_metrics([_test("A", 1, 1), _test("B", 1, 1)], **kwargs)
    with pytest.raises(CrashDataError, match="at least two"):
        compare_metrics([_test("A", 1, 1)])


class _Pulse:
    def __init__(self):
        self.time_s = np.array([-0.001, 0.0, 0.001, 0.002])
        self.raw_accel_mps2 = np.array([0.1, -1.0, -2.5, -1.0 / 3.0])
        self.accel_mps2 = np.array([0.0, -1.0, -2.0, -1.5])
        self.velocity_mps = np.array([10.0, 10.0, 9.9985, 9.99675])
        self.crush_m = np.array([-0.01, 0.0, 0.00999925, 0.0199975])


def test_signals_csv_round_trips_exactly():
    pulse = _Pulse()
    text = signals_csv(pulse)
    assert text.splitlines()[0] == ",".join(SIGNAL_COLUMNS)
    back = read_signals_csv(text, name="x.signals.csv")
    for col in SIGNAL_COLUMNS:
        np.testing.assert_array_equal(back[col], getattr(pulse, col))  # repr() floats: bit-exact


def test_signals_csv_refuses_other_files():
    with pytest.raises(CrashDataError, match="not a crashdash processed-signals CSV"):
        read_signals_csv("t,a\n1,2\n", name="foo.csv")
    with pytest.raises(CrashDataError, match="not a number"):
        read_signals_csv(",".join(SIGNAL_COLUMNS) + "\n1,2,3,4,x\n1,2,3,4,5\n", name="foo.csv")


def test_results_csv_rows_become_tests_and_error_rows_are_skipped():
    text = ("file,error,max_crush_m,peak_decel_g,kelvin_method1.feasible\n"
            "a.csv,,0.5,30,True\nbad.csv,not a crash file,,,\nb.csv,,0.55,31,False\n")
    sig = signals_csv(_Pulse())
    tests = read_results_csv(text, signals={"b.csv": sig})
    assert [t.name for t in tests] == ["a.csv", "b.csv"]
    assert tests[0].metrics["max_crush_m"] == 0.5 and tests[0].metrics["kelvin_method1.feasible"] is True
    assert not tests[0].has_signals and tests[1].has_signals
    np.testing.assert_array_equal(tests[1].accel_mps2, _Pulse().accel_mps2)
    with pytest.raises(CrashDataError, match="no 'file' column"):
        read_results_csv("a,b\n1,2\n")
    with pytest.raises(CrashDataError, match="holds no analysed test"):
        read_results_csv("file,error\nx.csv,boom\n")


def test_overlay_figure_has_three_panels_per_test_and_skips_tests_without_signals():
    tests = [_test("A", 0.5, 30.0), _test("B", 0.6, 28.0), _test("metrics only", 0.6, 28.0, with_signals=False)]
    fig = overlay_figure(tests)
    assert [tr.name for tr in fig.data] == ["A"] * 3 + ["B"] * 3
    assert [tr.yaxis for tr in fig.data[:3]] == ["y", "y2", "y3"]
    # acceleration panel in g: the sine peaks at -30 g for A
    assert min(fig.data[0].y) == pytest.approx(-30.0)
    assert fig.data[0].line.color != fig.data[3].line.color
    with pytest.raises(CrashDataError, match="None of the chosen tests has processed signals"):
        overlay_figure([tests[2]])


def test_batch_result_folder_with_reports_subfolder(tmp_path):
    from crashdash.batch import run_batch
    from crashdash.compare import find_batch_folders, load_batch_folder
    from crashdash.synth import kelvin_test_file

    series = tmp_path / "data" / "series"
    series.mkdir(parents=True)
    (series / "t1.csv").write_text(kelvin_test_file(zeta=0.1, seed=1))
    (series / "t2.csv").write_text(kelvin_test_file(zeta=0.3, seed=2))
    (series / "bad.csv").write_text("nothing here\n")
    out = tmp_path / "data" / "run1"
    result = run_batch([series], reports_dir=out / "reports")
    result.write_csv(out / "results.csv")
    assert find_batch_folders(tmp_path / "data") == [out]
    tests = load_batch_folder(out)
    assert [t.name for t in tests] == [r["file"] for r in result.rows if not r["error"]]
    assert all(t.has_signals for t in tests)
    by_file = {r["file"]: r for r in result.rows}
    assert all(t.metrics["max_crush_m"] == by_file[t.name]["max_crush_m"] for t in tests)
    with pytest.raises(CrashDataError, match="holds no crashdash batch results CSV"):
        load_batch_folder(series)
