"""HTML report: valid, self-contained (no external references), complete, same numbers as the CLI, reproducible."""

from __future__ import annotations

import dataclasses
import hashlib
import json
import re
from html.parser import HTMLParser
from pathlib import Path

import pytest

from crashdash.cli import main
from crashdash.report import FIGURE_WIDTH_PX, TIMESTAMP_ID, build_report

FIGURE_IDS = ("fig-pulse", "fig-force-deflection", "fig-centroid", "fig-models", "fig-occupant", "fig-a0-surface")
VOID = {"area", "base", "br", "col", "embed", "hr", "img", "input", "link", "meta", "source", "track", "wbr"}
URL_ATTRS = {"src", "href", "action", "formaction", "srcset", "poster", "data", "background", "xlink:href"}


class _Checker(HTMLParser):
    """Tracks the open-element stack, URL attributes, <link> tags and each <script>/<style> text."""

    def __init__(self) -> None:
        super().__init__(convert_charrefs=True)
        self.stack: list[str] = []
        self.problems: list[str] = []
        self.urls: list[str] = []
        self.links = 0
        self.ids: list[str] = []
        self.scripts: list[tuple[dict, str]] = []
        self.styles: list[str] = []
        self.text: list[str] = []
        self._attrs: dict = {}

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if "id" in a:
            self.ids.append(a["id"])
        self.urls += [v for k, v in attrs if k in URL_ATTRS and v]
        if a.get("style") and "url(" in a["style"]:
            self.urls.append(a["style"])
        if tag == "link":
            self.links += 1
        if tag not in VOID:
            self.stack.append(tag)
        self._attrs = a

    def handle_startendtag(self, tag, attrs):
        self.handle_starttag(tag, attrs)
        if tag not in VOID:
            self.stack.pop()

    def handle_endtag(self, tag):
        if not self.stack or self.stack[-1] != tag:
            self.problems.append(f"</{tag}> closes {self.stack[-1] if self.stack else 'nothing'}")
            return
        self.stack.pop()

    def handle_data(self, data):
        if self.stack and self.stack[-1] == "script":
            self.scripts.append((self._attrs, data))
        elif self.stack and self.stack[-1] == "style":
            self.styles.append(data)
        else:
            self.text.append(data)


def _check(text: str) -> _Checker:
    checker = _Checker()
    checker.feed(text)
    checker.close()
    return checker


@pytest.fixture(scope="module")
def sample(tmp_path_factory) -> Path:
    """A synthetic Kelvin pole test (crashdash.synth, labelled synthetic) with mass and v0 in its metadata."""
    from crashdash.synth import kelvin_test_file

    path = tmp_path_factory.mktemp("report") / "pole_35kmh.csv"
    path.write_text(kelvin_test_file(mass_kg=873.0, impact_speed_kmh=35.0, zeta=0.2, f_hz=5.0, seed=7))
    return path


@pytest.fixture(scope="module")
def cli_runs(sample: Path, tmp_path_factory) -> dict:
    """`crashdash analyze --json` and two `crashdash report --json` runs on the same file."""
    import contextlib
    import io

    out_dir = tmp_path_factory.mktemp("reports")
    results = {}
    for key, argv in (("analyze", ["analyze", str(sample), "--json"]),
                      ("report1", ["report", str(sample), "-o", str(out_dir / "a.html"), "--json"]),
                      ("report2", ["report", str(sample), "-o", str(out_dir / "b.html"), "--json"])):
        buf = io.StringIO()
        with contextlib.redirect_stdout(buf):
            assert main(argv) == 0
        results[key] = json.loads(buf.getvalue())
    results["html1"] = (out_dir / "a.html").read_text(encoding="utf-8")
    results["html2"] = (out_dir / "b.html").read_text(encoding="utf-8")
    return results


def _plot_arguments(script: str) -> tuple[list, dict]:
    """The data and layout arguments of the ``Plotly.newPlot(id, data, layout, config)`` call in a figure script."""
    decoder = json.JSONDecoder()
    start = script.index("Plotly.newPlot(") + len("Plotly.newPlot(")
    _, end = decoder.raw_decode(script, start + len(script[start:]) - len(script[start:].lstrip()))
    rest = script[end:].lstrip().lstrip(",")
    offset = len(script) - len(rest)
    data, end = decoder.raw_decode(script, offset + len(rest) - len(rest.lstrip()))
    rest = script[end:].lstrip().lstrip(",")
    offset = len(script) - len(rest)
    layout, _ = decoder.raw_decode(script, offset + len(rest) - len(rest.lstrip()))
    return data, layout


def _embedded(checker: _Checker) -> dict:
    [(_, text)] = [(a, t) for a, t in checker.scripts if a.get("id") == "crashdash-analysis"]
    return json.loads(text)


def test_report_is_valid_balanced_html(cli_runs):
    html = cli_runs["html1"]
    assert html.startswith("<!DOCTYPE html>")
    checker = _check(html)
    assert checker.problems == []
    assert checker.stack == []
    assert len(checker.ids) == len(set(checker.ids)), "duplicate element ids"
    assert TIMESTAMP_ID in checker.ids


def test_report_has_no_external_references(cli_runs):
    checker = _check(cli_runs["html1"])
    assert checker.urls == [] and checker.links == 0  # no src/href at all, no <link>: nothing to fetch
    for css in checker.styles:
        assert "url(" not in css and "@import" not in css and "@font-face" not in css
    bundles = [t for a, t in checker.scripts if t.lstrip().startswith("/**\n* plotly.js v")]
    assert len(bundles) == 1, "plotly.js must be embedded exactly once"
    # Outside plotly's own bundle (whose URL strings are for map tiles and links this report never uses) there is no
    # http(s) reference anywhere: not in the markup, the CSS, the figure scripts or the data.
    rest = cli_runs["html1"].replace(bundles[0], "")
    assert re.search(r"https?:", rest) is None
    assert '"displaylogo": false' in rest  # Plotly's logo link to its web site is off in every figure


def test_report_holds_every_figure_as_printable_svg(cli_runs):
    html = cli_runs["html1"]
    checker = _check(html)
    figure_scripts = [t for a, t in checker.scripts if "Plotly.newPlot" in t]
    assert len(figure_scripts) == len(FIGURE_IDS)
    for div_id in FIGURE_IDS:
        assert div_id in checker.ids
        assert sum(f'"{div_id}"' in t for t in figure_scripts) == 1
    for script in figure_scripts:
        data, layout = _plot_arguments(script)
        assert data and all(trace.get("type", "scatter") != "scattergl" for trace in data)  # WebGL does not print
        assert layout["width"] == FIGURE_WIDTH_PX and layout["autosize"] is False
    css = "".join(checker.styles)
    assert "@page" in css and "size: A4" in css and "@media print" in css


def test_report_numbers_are_the_cli_numbers(cli_runs, sample: Path):
    analyze, html = cli_runs["analyze"], cli_runs["html1"]
    checker = _check(html)
    embedded = _embedded(checker)
    assert embedded["analysis"] == analyze  # the full `analyze --json` object, value for value
    assert cli_runs["report1"]["analysis"] == analyze
    text = " ".join(" ".join(checker.text).split())
    # The visible tables show the same numbers (formatted as the report's tables format them).
    assert f"max dynamic crush C {analyze['max_crush_m']:.4g} m" in text
    assert f"time of max crush t_m {analyze['time_of_max_crush_s']:.4f} s" in text
    assert f"peak deceleration {analyze['peak_decel_g']:.4g} g" in text
    m1 = analyze["kelvin_method1"]
    assert f"stiffness k {m1['k_n_per_m']:.6g} N/m" in text
    assert ("Feasibility: feasible." if m1["feasible"] else "Feasibility: INFEASIBLE.") in text
    assert f"{analyze['kelvin_fit']['k_n_per_m']:.6g} N/m" in text
    assert f"{analyze['maxwell_fit']['c_ns_per_m']:.6g} N·s/m" in text
    assert f"{analyze['occupant']['a0_g']:.4g} g" in text
    for setting in (f"SAE J211-1 CFC {analyze['cfc']}", "(detected)", "auto-detected"):
        assert setting in text
    digest = hashlib.sha256(sample.read_bytes()).hexdigest()
    assert digest in text and sample.name in text
    assert embedded["files"] == {sample.name: digest} == cli_runs["report1"]["files"]
    import crashdash

    assert f"crashdash {crashdash.__version__}" in text


def _strip_stamp(html: str) -> str:
    return re.sub(rf'<time id="{TIMESTAMP_ID}" datetime="[^"]*">[^<]*</time>', "<time/>", html)


def test_two_runs_are_identical_apart_from_the_time_stamp(cli_runs):
    a, b = cli_runs["html1"], cli_runs["html2"]
    assert len(re.findall(rf'id="{TIMESTAMP_ID}"', a)) == 1
    assert _strip_stamp(a) == _strip_stamp(b)


def test_report_time_stamp_is_the_only_difference(sample: Path):
    from crashdash.analysis import analyze_record
    from crashdash.readers import read_crash_file

    record = read_crash_file(sample)
    analysis = analyze_record(record)
    one = build_report(analysis, record=record, generated_at="2026-01-01T00:00:00+00:00")
    two = build_report(analysis, record=record, generated_at="2027-06-30T12:34:56+00:00")
    assert one != two and _strip_stamp(one) == _strip_stamp(two)
    assert "2026-01-01T00:00:00+00:00" in one


def test_infeasible_method_1_is_stated_plainly(sample: Path):
    from crashdash.analysis import analyze_record
    from crashdash.models.kelvin import kelvin_method1
    from crashdash.readers import read_crash_file

    analysis = analyze_record(read_crash_file(sample))
    # Pawlus et al. section 6: Fiesta pole test m = 873 kg, v0 = 11 m/s, t_m = 0.11 s, C = 0.84 m -> t_c/t_m = 0.694,
    # above 2/pi: no Kelvin model matches (formulas.md, "Feasibility").
    fiesta = kelvin_method1(v0_mps=11.0, tm_s=0.11, crush_m=0.84, mass_kg=873.0)
    html = build_report(dataclasses.replace(analysis, kelvin_method1=fiesta), generated_at="t")
    text = " ".join(" ".join(_check(html).text).split())
    assert "Feasibility: INFEASIBLE." in text
    assert "t_c/t_m 0.6942" in text
    assert 'class="verdict bad"' in html


def test_file_supplied_text_is_escaped(sample: Path):
    from crashdash.analysis import analyze_record
    from crashdash.readers import read_crash_file

    analysis = analyze_record(read_crash_file(sample))
    nasty = '<script>alert("x")</script> & </script>'
    analysis = dataclasses.replace(analysis, warnings=(nasty,))
    html = build_report(analysis, title=nasty, generated_at="t")
    checker = _check(html)
    assert checker.problems == [] and checker.stack == []
    executable = [t for a, t in checker.scripts if a.get("type") != "application/json"]
    assert not any("alert" in t for t in executable)  # only the inert JSON copy holds the text, \u003c-escaped
    assert _embedded(checker)["analysis"]["warnings"] == [nasty]  # the JSON copy survives inside <script>
    assert html.count("&lt;script&gt;alert") >= 2  # heading and warning list


def test_model_lab_result_is_shown_when_given(sample: Path):
    from crashdash.analysis import analyze_record
    from crashdash.readers import read_crash_file

    analysis = analyze_record(read_crash_file(sample))
    lab = {"model": "kelvin+plastic_unloading", "nrmse": 0.0123,
           "parameters": {"k_n_per_m": 812345.0, "beta": 0.42},
           "history": [{"model": "kelvin", "nrmse": 0.05}, {"model": "kelvin+plastic_unloading", "nrmse": 0.0123}]}
    html = build_report(analysis, lab_result=lab, generated_at="t")
    text = " ".join(" ".join(_check(html).text).split())
    assert "Model lab" in text and "kelvin+plastic_unloading" in text
    assert "812345" in text and "0.42" in text and "0.05" in text
    assert _embedded(_check(html))["model_lab"] == lab
    assert "Model lab" not in build_report(analysis, generated_at="t")


def test_report_cli_errors_are_one_line(tmp_path: Path, capsys):
    assert main(["report", str(tmp_path / "missing.csv"), "-o", str(tmp_path / "r.html")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("crashdash: error: ") and err.count("\n") == 1
    bad = tmp_path / "bad.csv"
    bad.write_text("hello\nworld\n")
    assert main(["report", str(bad), "-o", str(tmp_path / "nope" / "r.html")]) == 2
    assert capsys.readouterr().err.count("\n") == 1
    assert not (tmp_path / "r.html").exists()


def test_results_and_signals_downloads(sample: Path, cli_runs):
    import csv
    import io

    import numpy as np

    from crashdash.analysis import analyze_record
    from crashdash.batch import run_batch
    from crashdash.compare import SIGNAL_COLUMNS, read_signals_csv, signals_csv, signals_json
    from crashdash.readers import read_crash_file
    from crashdash.report import analysis_csv, analysis_json

    analysis = analyze_record(read_crash_file(sample))
    assert json.loads(analysis_json(analysis)) == cli_runs["analyze"]
    [row] = list(csv.DictReader(io.StringIO(analysis_csv(analysis, name="pole"))))
    batch = run_batch([sample])
    given = {"mass_kg_given", "v0_mps_given", "channel_given"}
    assert list(row) == [c for c in batch.columns if c not in given]  # the batch results columns
    assert row["file"] == "pole" and row["error"] == ""
    assert float(row["kelvin_fit.k_n_per_m"]) == cli_runs["analyze"]["kelvin_fit"]["k_n_per_m"]
    arrays = json.loads(signals_json(analysis.pulse))
    assert list(arrays) == list(SIGNAL_COLUMNS)
    back = read_signals_csv(signals_csv(analysis.pulse), name="s")
    for col in SIGNAL_COLUMNS:
        np.testing.assert_array_equal(np.asarray(arrays[col]), getattr(analysis.pulse, col))
        np.testing.assert_array_equal(back[col], getattr(analysis.pulse, col))


def test_report_with_a_model_lab_model_shows_final_model_parameters_and_error_history(tmp_path: Path, capsys):
    from crashdash.lab.hidden import case_file_text, standard_cases

    # A synthetic test whose truth hides elasto-plastic unloading (unloading 8x stiffer than loading,
    # crashdash.lab.hidden): Kelvin alone misses the fast collapse after t_m, adding the effect must lower the error.
    [case] = [c for c in standard_cases() if c.name == "plastic_unloading"]
    path = tmp_path / "hidden_plastic.csv"
    path.write_text(case_file_text(case))
    out = tmp_path / "lab.html"
    assert main(["report", str(path), "--model", "kelvin+plastic_unloading", "-o", str(out), "--json"]) == 0
    lab = json.loads(capsys.readouterr().out)["model_lab"]
    assert lab["model"] == "kelvin+plastic_unloading"
    assert [h["model"] for h in lab["error_history"]] == ["kelvin", "kelvin+plastic_unloading"]
    assert [h["n_parameters"] for h in lab["error_history"]] == [3, 4]
    assert lab["error_history"][1]["nrmse"] < 0.5 * lab["error_history"][0]["nrmse"]
    assert lab["parameters"]["unloading_ratio"] > 2.0  # the truth is 8
    html = out.read_text(encoding="utf-8")
    checker = _check(html)
    assert checker.problems == [] and "fig-model-lab" in checker.ids
    assert _embedded(checker)["model_lab"] == lab
    text = " ".join(" ".join(checker.text).split())
    assert "Model lab" in text and f"unloading_ratio {lab['parameters']['unloading_ratio']:.6g}" in text
    assert main(["report", str(path), "--model", "kelvin+warp_drive", "-o", str(out)]) == 2
    assert "Unknown effect 'warp_drive'" in capsys.readouterr().err


def test_report_default_output_name(sample: Path, tmp_path: Path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["report", str(sample), "--no-fit"]) == 0
    assert (tmp_path / "pole_35kmh.report.html").is_file()
    assert capsys.readouterr().out.startswith("wrote pole_35kmh.report.html (")
    text = " ".join(" ".join(_check((tmp_path / "pole_35kmh.report.html").read_text()).text).split())
    assert "Kelvin (spring ∥ damper): not fitted (the least-squares fits were switched off)." in text


@pytest.mark.parametrize(("flags", "shown"), [((), "(detected)"), (("--contact-time", "0.001"), "(set by the user)")])
def test_contact_instant_source_is_stated(sample: Path, tmp_path: Path, flags, shown):
    out = tmp_path / "r.html"
    assert main(["report", str(sample), "--no-fit", "-o", str(out), *flags]) == 0
    text = " ".join(" ".join(_check(out.read_text()).text).split())
    assert f"in the file's time base {shown}" in text
