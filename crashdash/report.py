"""One self-contained HTML report per test: opens offline, prints cleanly to PDF (A4), reproducible.

The report reads as a lab files it. Page 1 is the **Summary** a test engineer signs: the test, vehicle, mass, speed,
where t = 0 came from, the key pulse metrics, every identified model with its errors, the model lab's verdict, the
severity criteria, the number of warnings, and a signature block; a block whose data this analysis does not hold says
"not computed". The results follow: the pulse / velocity / crush and force–deflection figures with the metrics, Kelvin
method 1 with its feasibility verdict and the paper's Fig. 10, the Kelvin and Maxwell fits, the occupant, severity,
the model-lab result and diagnosis when given, and every warning. The appendix holds the provenance: the test's
identity and metadata, every processing setting, the crashdash and library versions, the processing steps and the
input files, folded to one line per folder with each folder's and the whole set's SHA-256 (every file's own SHA-256
is in the embedded data and in a screen-only list). Printed (A4, from a browser or :func:`write_pdf`), every page
carries the test title and "page n of N", and no figure or table is split across pages (a folder of at least
:data:`FOLD_FILES` files is one line; smaller ones list each file). Plotly's JavaScript is embedded once; there are no
external scripts, styles, fonts or links. The same file and settings give byte-identical reports apart from the time
stamp (fixed figure ids, sorted keys, no random identifiers). Every file- or user-supplied text is escaped: HTML in
the markup, CSS hex escapes in the ``@page`` header and footer, HTML entities in Plotly's trace names (which Plotly
draws as a small HTML subset), ``\\u003c`` in the embedded JSON. A machine-readable copy of the numbers
(``analyze --json``) is embedded as ``<script type="application/json" id="crashdash-analysis">``.

Figures come from :mod:`crashdash.figures`; here they are only re-sized for A4 and drawn as SVG (WebGL canvases do not
print reliably).
"""

from __future__ import annotations

import datetime as _dt
import hashlib
import html
import json
import math
import os
import platform
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from string import Template
from typing import TYPE_CHECKING, Any

from crashdash import __version__
from crashdash.errors import CrashDataError
from crashdash.models.result import FitResult, fit_summary, relative_error
from crashdash.serialize import csv_table, flatten, to_jsonable
from crashdash.textfmt import format_value
from crashdash.units import G_MPS2, KMH_PER_MPS

if TYPE_CHECKING:  # pragma: no cover
    from crashdash.analysis import Analysis
    from crashdash.lab.fitting import LabFit
    from crashdash.pulse import ProcessedPulse
    from crashdash.record import CrashRecord

FIGURE_WIDTH_PX: int = 680
"""Figure width [px]: A4 portrait (210 mm) less 2 × 15 mm margins is 180 mm = 680 px at 96 px/inch."""

PLOTLY_CONFIG: dict[str, Any] = {"displaylogo": False, "responsive": False, "displayModeBar": "hover",
                                 "modeBarButtonsToRemove": ["sendDataToCloud"]}
"""Plotly config of every report figure (no logo link, no cloud button)."""

TIMESTAMP_ID = "generated-at"
"""``id`` of the one element that differs between two reports of the same file and settings."""

_CSS = """
:root { --ink: #1b1b1b; --muted: #5f6b76; --rule: #d5dbe1; --accent: #1f4e79; --bad: #a61b1b; --ok: #1d6b35; }
* { box-sizing: border-box; }
html { -webkit-print-color-adjust: exact; print-color-adjust: exact; }
body { font-family: "Segoe UI", Helvetica, Arial, sans-serif; color: var(--ink); margin: 0 auto; max-width: 190mm;
       padding: 8mm 5mm 12mm; font-size: 10.5pt; line-height: 1.38; }
header { border-bottom: 2px solid var(--accent); margin-bottom: 4mm; padding-bottom: 2mm; }
header h1 { font-size: 17pt; margin: 0 0 1mm; color: var(--accent); }
header p { margin: 0; color: var(--muted); }
h2 { font-size: 13pt; color: var(--accent); border-bottom: 1px solid var(--rule); padding-bottom: 1mm;
     margin: 6mm 0 2mm; break-after: avoid; page-break-after: avoid; }
h3 { font-size: 11pt; margin: 4mm 0 1.5mm; break-after: avoid; page-break-after: avoid; }
table { border-collapse: collapse; width: 100%; margin: 1mm 0 3mm; break-inside: avoid; page-break-inside: avoid; }
tr { break-inside: avoid; page-break-inside: avoid; }
th, td { text-align: left; vertical-align: top; padding: 1mm 2mm; border-bottom: 1px solid var(--rule); }
th { width: 38%; font-weight: 600; color: #333; }
td.num { font-variant-numeric: tabular-nums; }
table.grid th { width: auto; background: #f1f4f7; }
code, .mono { font-family: Consolas, "DejaVu Sans Mono", monospace; font-size: 9pt; word-break: break-all; }
.verdict { padding: 2mm 3mm; border-left: 4px solid var(--ok); background: #eef6f0; margin: 2mm 0; }
.verdict.bad { border-color: var(--bad); background: #fbeeee; }
.figure { margin: 2mm 0 4mm; break-inside: avoid; page-break-inside: avoid; }
.figure .caption { color: var(--muted); font-size: 9pt; margin-top: 1mm; }
ul.warnings li { margin-bottom: 1mm; }
.muted { color: var(--muted); }
section.page { break-before: page; page-break-before: always; }
.cols { display: grid; grid-template-columns: 1fr 1fr; gap: 0 5mm; }
table.compact th, table.compact td { padding: 0.6mm 1.5mm; }
table.compact th { width: 1%; white-space: nowrap; }
table.grid td, table.grid th { padding: 0.7mm 1.5mm; }
section.summary h3 { margin: 2.5mm 0 1mm; color: var(--accent); }
section.summary p { margin: 1mm 0; }
.small { font-size: 8.5pt; }
p.small .mono { font-size: 7.5pt; }
code.nobreak { word-break: normal; white-space: nowrap; }
strong.bad { color: var(--bad); }
table.signatures { margin-top: 5mm; }
table.signatures th { width: 16%; background: none; }
table.signatures td { height: 9mm; width: 28%; border-bottom: 1px solid var(--ink); }
details > summary { cursor: pointer; color: var(--accent); }
@media print {
  body { max-width: none; padding: 0; font-size: 9.5pt; }
  header h1 { font-size: 15pt; }
  section.summary { font-size: 9pt; }
  .modebar-container, .no-print { display: none !important; }
  a { color: inherit; text-decoration: none; }
}
"""

_PAGE = Template("""<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<meta name="generator" content="crashdash $version">
<title>$title</title>
<style>$css</style>
<style>$page_css</style>
<script>$plotlyjs</script>
</head>
<body>
<header>
<h1>$title</h1>
<p>Crash-test report &middot; crashdash $version &middot; generated
<time id="$timestamp_id" datetime="$stamp">$stamp</time></p>
</header>
$body
<script type="application/json" id="crashdash-analysis">$data</script>
</body>
</html>
""")


# ----------------------------------------------------------------------------------------------------------------------
# Small HTML helpers (everything user- or file-supplied is escaped)


def _e(value: Any) -> str:
    return html.escape(str(value), quote=True)


def _num(value: Any, spec: str = ".4g", scale: float = 1.0, unit: str = "") -> str:
    """A value for a table cell, as the CLI prints it (:func:`crashdash.textfmt.format_value`), escaped."""
    return _e(format_value(value, spec, scale, unit))


def _table(rows: Sequence[tuple[str, str]], *, css: str = "") -> str:
    """Two-column table; the values are already-escaped HTML."""
    cls = f' class="{css}"' if css else ""
    body = "".join(f"<tr><th>{_e(k)}</th><td class=\"num\">{v}</td></tr>" for k, v in rows)
    return f"<table{cls}><tbody>{body}</tbody></table>"


def _grid(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    """Table with a header row; cells are already-escaped HTML."""
    head = "".join(f"<th>{_e(h)}</th>" for h in header)
    body = "".join("<tr>" + "".join(f"<td class=\"num\">{c}</td>" for c in row) + "</tr>" for row in rows)
    return f"<table class=\"grid\"><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


def _figure_html(fig, div_id: str, caption: str) -> str:
    """A figure as a fixed-id div for A4: SVG traces (WebGL canvases do not print reliably), fixed size, no logo."""
    import plotly.io

    spec = fig.to_plotly_json()  # plain data: edited without building a second Figure
    for trace in spec["data"]:
        if trace.get("type") == "scattergl":
            trace["type"] = "scatter"
    layout = spec.setdefault("layout", {})
    layout.update(width=FIGURE_WIDTH_PX, height=min(int(layout.get("height") or 420), 900), autosize=False)
    div = plotly.io.to_html(spec, full_html=False, include_plotlyjs=False, div_id=div_id, config=PLOTLY_CONFIG,
                            validate=False)
    return f'<div class="figure">{div}<div class="caption">{_e(caption)}</div></div>'


# ----------------------------------------------------------------------------------------------------------------------
# Sections


def _identity(analysis, record, title: str) -> str:
    pulse = analysis.pulse
    rows = [("test", _e(title)), ("source", _e(_display_name(analysis.source))), ("format", _e(analysis.format)),
            ("channel", _e(analysis.channel))]
    meta = getattr(record, "metadata", None)
    if meta is not None and meta.title:
        rows.append(("title in file", _e(meta.title)))
    rows.append(("test mass", _num(pulse.mass_kg, ".6g", unit="kg")
                 + _given(meta.mass_kg if meta is not None else None, pulse.mass_kg, "kg")))
    rows.append(("impact speed v0", f"{_num(pulse.v0_mps, '.4g', unit='m/s')} "
                                    f"({_num(pulse.v0_mps, '.4g', KMH_PER_MPS, 'km/h')})"
                 + _given(meta.impact_speed_mps if meta is not None else None, pulse.v0_mps, "m/s")))
    out = "<h3>Test identity</h3>" + _table(rows)
    if meta is not None and meta.extra:
        out += "<h3>Metadata in the file</h3>" + _table([(k, _e(meta.extra[k])) for k in sorted(meta.extra)])
    return out


def _given(in_file: float | None, used: float, unit: str) -> str:
    if in_file is None:
        return ' <span class="muted">(given by the user; the file does not state it)</span>'
    if math.isclose(in_file, used, rel_tol=1e-12):
        return ' <span class="muted">(from the file)</span>'
    return f' <span class="muted">(given by the user; the file states {_num(in_file, ".6g", unit=unit)})</span>'


def _software() -> str:
    import numpy
    import plotly
    import scipy

    rows = [("crashdash", _e(__version__)), ("Python", _e(platform.python_version())),
            ("NumPy / SciPy / Plotly", _e(f"{numpy.__version__} / {scipy.__version__} / {plotly.__version__}"))]
    return "<h3>Software</h3>" + _table(rows)


def _settings(analysis) -> str:
    p = analysis.pulse
    s = p.settings
    sign = {"auto": "auto-detected", "sae": "SAE J211 (as in file)", "decel_positive": "deceleration positive"}
    rows = [
        ("channel", _e(analysis.channel)),
        ("sample rate", _num(p.sample_rate_hz, ".6g", unit="Hz")),
        ("sign convention", f"{_e(sign.get(s.sign, s.sign))}; "
                            + ("flipped to SAE (the file reads deceleration positive)" if p.sign_flipped
                               else "used as in the file (SAE: a frontal impact reads negative)")),
        ("offset removal", (f"on: pre-trigger offset {_num(p.offset_mps2 / G_MPS2, '.4g', unit='g')} "
                            f"({_num(p.offset_mps2, '.4g', unit='m/s²')}) removed") if s.remove_offset else "off"),
        ("contact instant", f"{_num(p.contact_time_s, '.5f', unit='s')} in the file's time base "
                            + {"manual": "(set by the user)", "detected": "(detected)",
                               "metadata": "(stated in the file's metadata)",
                               "channel": "(marked by the file's time-zero channel)",
                               "file": "(the file's t = 0)"}.get(_contact_source(analysis, analysis.to_dict()),
                                                                  "")),
        ("filter", "none (unfiltered)" if s.cfc is None else f"SAE J211-1 CFC {s.cfc}"),
        ("integration route", "CFC-filtered samples" if s.route == "cfc"
         else f"sum of {s.n_gaussians} Gaussians fitted to the pulse (the paper's route)"),
    ]
    if analysis.occupant is not None:
        rows.append(("occupant slack δ / restraint f", f"{_num(analysis.slack_m, '.3g', unit='m')} / "
                                                      f"{_num(analysis.restraint_hz, '.3g', unit='Hz')}"))
    return "<h3>Processing settings</h3>" + _table(rows) + _software()


_METRIC_ROWS: tuple[tuple[str, str, str, float, str], ...] = (
    # (key, label, format, scale, unit)
    ("peak_decel_g", "peak deceleration", ".4g", 1.0, "g"),
    ("peak_time_s", "time of peak", ".4f", 1.0, "s"),
    ("max_crush_m", "max dynamic crush C", ".4g", 1.0, "m"),
    ("time_of_max_crush_s", "time of max crush t_m", ".4f", 1.0, "s"),
    ("separation_time_s", "separation time t_f", ".4f", 1.0, "s"),
    ("rebound_speed_mps", "rebound speed v_r", ".4g", 1.0, "m/s"),
    ("restitution", "coefficient of restitution e", ".4f", 1.0, ""),
    ("delta_v_mps", "delta-V", ".4g", 1.0, "m/s"),
    ("esw_mps2", "equivalent square wave ESW", ".4g", 1.0, "m/s²"),
    ("centroid_time_s", "centroid time t_c = C/v0", ".4f", 1.0, "s"),
    ("tc_over_tm", "relative centroid location t_c/t_m", ".4f", 1.0, ""),
)


def _metrics(data: Mapping[str, Any]) -> str:
    rows = []
    for key, label, spec, scale, unit in _METRIC_ROWS:
        value = _num(data.get(key), spec, scale, unit)
        if key == "esw_mps2" and data.get(key) is not None:
            value += f" ({_num(data[key] / G_MPS2, '.4g', unit='g')})"
        rows.append((label, value))
    return "<h2>Pulse metrics</h2>" + _table(rows) + ('<p class="muted">Times from the detected contact instant. '
                                                      '— : the figure does not exist in this record.</p>')


def _method1(m1: Mapping[str, Any] | None) -> str:
    out = "<h2>Kelvin model, method 1 (analytical)</h2>"
    if m1 is None:
        return out + "<p>Not available: the pulse has no time of maximum crush (the velocity never reaches zero).</p>"
    verdict = "feasible" if m1["feasible"] else "INFEASIBLE"
    out += (f'<div class="verdict{"" if m1["feasible"] else " bad"}"><strong>Feasibility: {verdict}.</strong> '
            f'{_e(m1["message"])}</div>')
    rows = [("t_c/t_m", _num(m1["ratio"], ".4f")), ("damping ratio ζ", f"{_num(m1['zeta'], '.4g')} "
                                                                      f"({_e(m1['zeta_source'])}, {_e(m1['regime'])})"),
            ("natural frequency f", _num(m1["f_hz"], ".4g", unit="Hz")),
            ("stiffness k", _num(m1["k_n_per_m"], ".6g", unit="N/m")),
            ("damping c", _num(m1["c_ns_per_m"], ".6g", unit="N·s/m")),
            ("model t_m", _num(m1["model_tm_s"], ".4f", unit="s")),
            ("model C", _num(m1["model_crush_m"], ".4g", unit="m")),
            ("crush error (model − measured)/measured", _num(m1["crush_error"], "+.2%"))]
    return out + _table(rows)


_FIT_ROWS: tuple[tuple[str, str, str, str], ...] = (
    # (key, label, format, unit)
    ("k_n_per_m", "stiffness k", ".6g", "N/m"),
    ("c_ns_per_m", "damping c", ".6g", "N·s/m"),
    ("zeta", "damping ratio ζ", ".4g", ""),
    ("f_hz", "natural frequency f", ".4g", "Hz"),
    ("nrmse", "NRMSE of the acceleration", ".4f", ""),
    ("max_crush_m", "model C", ".4g", "m"),
    ("time_of_max_crush_s", "model t_m", ".4f", "s"),
    ("separation_time_s", "model t_f", ".4f", "s"),
    ("restitution", "model COR", ".4f", ""),
    ("crush_error", "C error (model − measured)/measured", "+.2%", ""),
    ("tm_error", "t_m error (model − measured)/measured", "+.2%", ""),
    ("filtered_cfc", "model filtered with CFC", "", ""),
    ("n_evaluations", "residual evaluations", "d", ""),
    ("success", "converged", "", ""),
    ("message", "note", "", ""),
)


def _fit_values(fit: Any, data: Mapping[str, Any]) -> dict[str, Any]:
    """A fit's values for the report's tables, whichever fitter made it: its
    :func:`~crashdash.models.result.fit_summary` (parameters by name), the errors of its C and t_m against the measured
    ones (``crush_error``, ``tm_error``), and the fitter's own further fields (``to_dict()``: ζ, f, filter,
    convergence …).

    Parameters
    ----------
    fit : a :class:`~crashdash.models.result.FitResult`; or, for a saved model-lab result, a mapping (or an object
        with ``to_dict()``) with the summary's keys, read as its summary [SI]
    data : the analysis' ``to_dict()`` (the measured ``max_crush_m`` and ``time_of_max_crush_s``) [SI]
    """
    if isinstance(fit, FitResult):
        own, summary = fit.to_dict(), fit_summary(fit)
    else:
        own = summary = fit.to_dict() if hasattr(fit, "to_dict") else dict(fit)
    values = {**own, **(summary.get("parameters") or {}), **{k: v for k, v in summary.items() if k != "parameters"}}
    values["crush_error"] = relative_error(summary.get("max_crush_m"), data.get("max_crush_m"))
    values["tm_error"] = relative_error(summary.get("time_of_max_crush_s"), data.get("time_of_max_crush_s"))
    return values


def _fits(analysis, data: Mapping[str, Any]) -> str:
    fits = {"Kelvin (spring ∥ damper)": analysis.kelvin_fit,
            "Maxwell (spring in series with damper)": analysis.maxwell_fit}
    out = "<h2>Kelvin and Maxwell fits (least squares)</h2>"
    present = {name: _fit_values(fit, data) for name, fit in fits.items() if fit is not None}
    warnings = [str(w) for w in data.get("warnings") or ()]
    for name in fits:
        if name in present:
            continue
        short = name.split(" ")[0]  # "Kelvin" / "Maxwell", as the analysis words its fit warnings
        reason = next((w for w in warnings if w.startswith(f"{short} fit not possible")), None)
        if reason is None:
            reason = ("the pulse has no time of maximum crush" if data.get("time_of_max_crush_s") is None
                      else "the least-squares fits were switched off")
        out += f"<p>{_e(name)}: not fitted ({_e(reason)}).</p>"
    if not present:
        return out
    known = {row[0] for row in _FIT_ROWS}
    rows = [row for row in _FIT_ROWS if any(row[0] in f for f in present.values())]
    extra = sorted({k for f in present.values() for k, v in f.items()
                    if k not in known and not isinstance(v, (Mapping, list, tuple))})
    rows += [(k, k.replace("_", " "), ".6g", "") for k in extra]
    cells = [[_e(label)] + [_num(f.get(key), spec or ".6g", unit=unit) if spec else _num(f.get(key))
                            for f in present.values()] for key, label, spec, unit in rows]
    return out + _grid(["", *present], cells)


def _occupant_table(occ: Mapping[str, Any] | None) -> str:
    if occ is None:
        return "<p>Not available: the pulse has no time of maximum crush.</p>"
    rows = [("slack δ", _num(occ["slack_m"], ".3g", unit="m")),
            ("restraint frequency f", _num(occ["restraint_hz"], ".3g", unit="Hz")),
            ("ESW", _num(occ["esw_mps2"], ".4g", unit="m/s²")),
            ("t* (restraint engages)", f"{_num(occ['t_star_s'], '.4f', unit='s')} — {_e(occ['t_star_formula'])}"),
            ("v* (contact speed)", _num(occ["v_star_mps"], ".4g", unit="m/s")),
            ("ridedown (δ < C)", _num(occ["ridedown"])),
            ("dynamic amplification DAF", _num(occ["daf"], ".4f")),
            ("occupant deceleration a0 = DAF·ESW", f"{_num(occ['a0_mps2'], '.4g', unit='m/s²')} "
                                                   f"({_num(occ['a0_g'], '.4g', unit='g')})")]
    return _table(rows)


def _warnings(warnings: Sequence[str]) -> str:
    if not warnings:
        return '<h2 id="warnings">Warnings</h2><p>None.</p>'
    items = "".join(f"<li>{_e(w)}</li>" for w in warnings)
    return f'<h2 id="warnings">Warnings</h2><ul class="warnings">{items}</ul>'


def _model_responses(analysis, data: Mapping[str, Any]) -> dict[str, Any]:
    """Responses of the identified models: method 1 (closed form on the pulse's post-contact times) and the fits'."""
    import numpy as np

    from crashdash.models.kelvin import kelvin_response

    p = analysis.pulse
    out: dict[str, Any] = {}
    m1 = data.get("kelvin_method1")
    if m1 is not None and p.mass_kg is not None:
        t = np.asarray(p.time_s, dtype=np.float64)
        out["Kelvin, method 1"] = kelvin_response(t[t >= 0.0], v0_mps=p.v0_mps, k_n_per_m=m1["k_n_per_m"],
                                                  c_ns_per_m=m1["c_ns_per_m"], mass_kg=p.mass_kg)
    for name, fit in (("Kelvin, least squares", analysis.kelvin_fit), ("Maxwell, least squares", analysis.maxwell_fit)):
        if fit is not None and getattr(fit, "response", None) is not None:
            out[name] = fit.response
    return out


def _figures_pulse(analysis, data: Mapping[str, Any]) -> str:
    from crashdash import figures

    p = analysis.pulse
    s = p.settings
    label = "unfiltered" if s.cfc is None else f"CFC {s.cfc}"
    if s.route == "gaussian":
        label = f"{s.n_gaussians}-Gaussian fit"
    out = "<h2>Pulse, velocity and crush</h2>"
    fig = figures.pulse_figure(p.time_s, p.raw_accel_mps2, p.accel_mps2, p.velocity_mps, p.crush_m,
                               time_of_max_crush_s=data.get("time_of_max_crush_s"),
                               max_crush_m=data.get("max_crush_m"),
                               separation_time_s=data.get("separation_time_s"), filter_label=label, height=560)
    out += _figure_html(fig, "fig-pulse", "Acceleration (raw and processed, g), velocity and crush against time "
                                         "since contact; t_m, t_f and C marked.")
    import numpy as np

    after = np.asarray(p.time_s) >= 0.0
    barrier = getattr(p, "barrier_force_n", None)
    if p.mass_kg is not None:
        pair = barrier is not None  # the barrier's load cells beside −m·a
        fig = figures.force_deflection_figure(
            np.asarray(p.crush_m)[after], np.asarray(p.accel_mps2)[after], np.asarray(barrier)[after] if pair else None,
            mass_kg=p.mass_kg, max_crush_m=data.get("max_crush_m"),
            max_points=2000 if pair else figures.DEFAULT_MAX_POINTS, height=340 if pair else 320)
        out += _figure_html(fig, "fig-force-deflection", "Two independent force–deflection curves from contact on: "
                                                         "the barrier's summed load cells and −m·a, against crush."
                            if pair else "Barrier force −m·a against crush, from contact on.")
    engine = getattr(p, "engine_accel_mps2", None)
    if engine is not None:
        name = str(getattr(p, "engine_channel", None) or "engine X")
        # the figure layer escapes the channel name for Plotly (figures.plain_text): it goes in as read
        fig = figures.engine_figure(p.time_s, p.accel_mps2, engine, engine_label=f"engine X ({name})",
                                    max_points=2000, height=320)
        out += _figure_html(fig, "fig-engine", "The engine X acceleration beside the vehicle pulse (same grid, "
                                               "filter and sign): a second measurement of the engine strike.")
    return out


def _figure_centroid(data: Mapping[str, Any]) -> str:
    from crashdash import figures
    from crashdash.models.kelvin import kelvin_design_chart

    m1 = data.get("kelvin_method1")
    chart = kelvin_design_chart()
    fig = figures.centroid_chart_figure(chart.zeta, chart.tc_over_tm, measured_tc_over_tm=data.get("tc_over_tm"),
                                        zeta_marked=None if m1 is None else min(max(m1["zeta"], 0.0), 1.0),
                                        marked_label="method 1 ζ", height=330)
    return _figure_html(fig, "fig-centroid", "The paper's Fig. 10: ζ against t_c/t_m for the Kelvin model; this "
                                             "test's t_c/t_m drawn as a line (outside the curve: no Kelvin solution).")


def _figures_models(analysis, data: Mapping[str, Any]) -> str:
    from crashdash import figures

    p = analysis.pulse
    models = _model_responses(analysis, data)
    if not models:
        return ""
    fig = figures.model_comparison_figure(p.time_s, p.accel_mps2, p.velocity_mps, p.crush_m, models=models,
                                          time_of_max_crush_s=data.get("time_of_max_crush_s"), height=600)
    return _figure_html(fig, "fig-models", "Identified models against the measurement (acceleration, velocity, "
                                           "crush).")


def _figures_occupant(analysis, data: Mapping[str, Any]) -> str:
    import numpy as np

    from crashdash import figures
    from crashdash.models.occupant import a0_surface, simulate_occupant

    occ = data.get("occupant")
    if occ is None:
        return ""
    p = analysis.pulse
    out = ""
    after = np.asarray(p.time_s) >= 0.0
    t, a = np.asarray(p.time_s)[after], np.asarray(p.accel_mps2)[after]
    if t.size >= 2:
        sim = simulate_occupant(t, a, v0_mps=p.v0_mps, slack_m=occ["slack_m"], restraint_hz=occ["restraint_hz"])
        fig = figures.occupant_response_figure(t, a, sim.accel_mps2, esw_mps2=occ["esw_mps2"], a0_mps2=occ["a0_mps2"],
                                               occupant_contact_time_s=sim.engagement_time_s, height=360)
        out += _figure_html(fig, "fig-occupant", f"Time-domain occupant (slack {occ['slack_m']:.3g} m, restraint "
                                                f"{occ['restraint_hz']:.3g} Hz): simulated peak "
                                                f"{sim.a0_g:.3g} g against the ESW estimate {occ['a0_g']:.3g} g.")
    esw_max = max(2.0 * occ["esw_mps2"], 30.0 * G_MPS2)
    v_max = max(2.0 * occ["v_star_mps"], 15.0)
    surface = a0_surface(np.linspace(0.0, esw_max, 61), np.linspace(0.0, v_max, 61),
                         restraint_hz=occ["restraint_hz"])
    fig = figures.a0_surface_figure(surface.esw_mps2, surface.v_star_mps, surface.a0_mps2,
                                    restraint_hz=occ["restraint_hz"], test_esw_mps2=occ["esw_mps2"],
                                    test_v_star_mps=occ["v_star_mps"], test_a0_mps2=occ["a0_mps2"], height=420)
    out += _figure_html(fig, "fig-a0-surface", "The paper's Fig. 8: occupant deceleration a0 over ESW and v*, "
                                              "with this test's point.")
    return out


def _of_fit(name: str, doc: str) -> Any:
    """A read-only attribute of :class:`ModelLabResult` that is its final fit's own value ``name``."""
    return property(lambda self: getattr(self.fit, name), doc=doc)


@dataclass(frozen=True)
class ModelLabResult:
    """The model lab's final model for a test, with the error after each step (Kelvin, then each effect added).

    A :class:`~crashdash.models.result.FitResult`: the final fit's fields are the lab fit's own (``fit``), read
    through the interface; this type adds only what the report needs beside them.

    Attributes
    ----------
    fit : the final fit (:class:`~crashdash.lab.fitting.LabFit`); ``model``, ``parameters``, ``nrmse``,
        ``max_crush_m``, ``time_of_max_crush_s``, ``separation_time_s``, ``restitution`` and ``n_evaluations`` are
        its values
    error_history : one entry per step: ``{"model", "nrmse", "window_nrmse", "n_parameters"}``
    response : the final model's histories as a :class:`~crashdash.models.response.Response` (acceleration as the
        sensor would read it after the same processing), for the figure; None when not kept
    """

    fit: LabFit = field(repr=False)
    error_history: tuple[Mapping[str, Any], ...]
    response: Any = field(default=None, repr=False, compare=False)

    model = _of_fit("model", "the final model string, e.g. ``kelvin+plastic_unloading``")
    parameters = _of_fit("parameters", "fitted values, name → value [SI units as in the names]")
    nrmse = _of_fit("nrmse", "RMS(model − measured)/max|measured| over [contact, separation] [-]")
    max_crush_m = _of_fit("max_crush_m", "model C [m] (None when the model never stops)")
    time_of_max_crush_s = _of_fit("time_of_max_crush_s", "model t_m [s] (None when the model never stops)")
    separation_time_s = _of_fit("separation_time_s", "model separation [s] (None when not within the window)")
    restitution = _of_fit("restitution", "model COR [-] (None without separation)")
    n_evaluations = _of_fit("n_evaluations", "model evaluations the final fit used")

    def to_dict(self) -> dict[str, Any]:
        """JSON-able dict (parameters sorted by name)."""
        return {"model": self.model, "parameters": {k: self.parameters[k] for k in sorted(self.parameters)},
                "nrmse": self.nrmse, "max_crush_m": self.max_crush_m,
                "time_of_max_crush_s": self.time_of_max_crush_s, "restitution": self.restitution,
                "error_history": [dict(h) for h in self.error_history]}


def model_lab_result(pulse: ProcessedPulse, model: str, *, mass_kg: float | None = None) -> ModelLabResult:
    """Fit a model-lab model (``"kelvin+EFFECT+…"``) to a processed pulse, keeping the error after each step.

    The steps are the model lab's own: Kelvin first, then each effect added and refitted from the previous fit
    (:meth:`crashdash.lab.session.LabSession.steps`).

    Parameters
    ----------
    pulse : processed pulse (CFC route)
    model : model string, e.g. ``"kelvin+plastic_unloading"``
    mass_kg : test mass [kg]; default ``pulse.mass_kg``

    Raises
    ------
    CrashDataError
        For an unknown effect or a pulse the lab cannot fit.
    """
    import math as _math

    from crashdash.lab.session import LabSession
    from crashdash.models.response import Response

    steps = LabSession(pulse, mass_kg=mass_kg).steps(model)
    fit = steps[-1]
    history = tuple({"model": f.model, "nrmse": f.nrmse, "window_nrmse": f.window_nrmse,
                     "n_parameters": f.n_parameters} for f in steps)
    h = fit.history
    response = Response(t_s=h.t_s, crush_m=h.crush_m, velocity_mps=h.velocity_mps, accel_mps2=h.measured_model_mps2,
                        separation_time_s=_math.inf if fit.separation_time_s is None else fit.separation_time_s)
    return ModelLabResult(fit=fit, error_history=history, response=response)


def _lab_section(lab_result: Any, analysis) -> str:
    """The model lab's result: final model, parameters, error history (a :class:`ModelLabResult` or a dict)."""
    if lab_result is None:
        return ""
    data = lab_result.to_dict() if hasattr(lab_result, "to_dict") else dict(lab_result)
    out = "<h2>Model lab</h2>"
    scalars = [(k, _num(v, ".6g")) for k, v in data.items() if not isinstance(v, (Mapping, list, tuple))]
    if scalars:
        out += _table(scalars)
    for key in [k for k, v in data.items() if isinstance(v, Mapping)]:
        rows = [(k, _num(v, ".6g")) for k, v in sorted(data[key].items()) if not isinstance(v, (Mapping, list, tuple))]
        if rows:
            out += f"<h3>{_e(key.replace('_', ' '))}</h3>" + _table(rows)
    for key in [k for k, v in data.items() if isinstance(v, (list, tuple)) and v]:
        items = data[key]
        if all(isinstance(i, Mapping) for i in items):
            cols = list(dict.fromkeys(c for i in items for c in i if not isinstance(i[c], (Mapping, list, tuple))))
            out += f"<h3>{_e(key.replace('_', ' '))}</h3>" + _grid(cols, [[_num(i.get(c), ".6g") for c in cols]
                                                                          for i in items])
        elif all(not isinstance(i, (Mapping, list, tuple)) for i in items):
            out += f"<h3>{_e(key.replace('_', ' '))}</h3><ul>" + "".join(f"<li>{_num(i, '.6g')}</li>"
                                                                        for i in items) + "</ul>"
    response = getattr(lab_result, "response", None)
    if response is not None:
        from crashdash import figures

        p = analysis.pulse
        fig = figures.model_comparison_figure(p.time_s, p.accel_mps2, p.velocity_mps, p.crush_m,
                                              models={str(data.get("model", "lab model")): response},
                                              time_of_max_crush_s=analysis.metrics.time_of_max_crush_s, height=560)
        out += _figure_html(fig, "fig-model-lab", "The model lab's final model against the measurement (model "
                                                  "acceleration as the sensor reads it after the same processing).")
    return out


# ----------------------------------------------------------------------------------------------------------------------
# Page 1: the summary a test engineer signs


NOT_COMPUTED = "not computed"
"""What a summary block says when its data do not exist for this test (or this crashdash)."""


def _nc(why: str = "") -> str:
    return f'<span class="muted">{NOT_COMPUTED}{f" ({_e(why)})" if why else ""}</span>'


def _contact_source(analysis, data: Mapping[str, Any]) -> str:
    """``"file" | "metadata" | "detected" | "manual"``: where the analysis took t = 0 from."""
    source = data.get("contact_source") or getattr(analysis.pulse, "contact_source", None)
    if source:
        return str(source)
    p, s = analysis.pulse, analysis.pulse.settings  # an analysis without the field: the settings and result say
    if s.contact_time_s is not None:
        return "manual"
    if s.detect_contact is False or (s.detect_contact is None and p.contact_time_s == 0.0):
        return "file"
    return "detected"


def _t0_text(analysis, data: Mapping[str, Any]) -> str:
    """Where t = 0 came from, and when the deceleration set in (the file's time base)."""
    p = analysis.pulse
    source = _contact_source(analysis, data)
    at = _num(p.contact_time_s, ".4f", unit="s")
    text = {"file": "the file's t = 0 (first contact, as the format defines it)",
            "metadata": f"at {at}, stated in the file's metadata",
            "channel": "the file's t = 0, marked by its time-zero channel (ISO-MME ZERO)",
            "detected": f"detected at {at} in the file's time base",
            "manual": f"set by the user at {at} in the file's time base"}.get(source, f"{_e(source)} at {at}")
    onset = data.get("onset_time_s", getattr(p, "onset_time_s", None))
    if onset is not None:
        text += f"; deceleration onset {_num(onset, '.4f', unit='s')}"
    return text


_VEHICLE_KEYS: tuple[str, ...] = ("make", "model", "year", "year_vin", "vin", "body_type")
"""Metadata keys (after ``vehicle_1_`` or ``vehicle_``) that name the tested vehicle, in the order printed."""


def _vehicle_text(meta) -> str:
    extra = dict(getattr(meta, "extra", None) or {})
    for prefix in ("vehicle_1_", "vehicle_"):
        parts = [str(extra[prefix + k]) for k in _VEHICLE_KEYS if str(extra.get(prefix + k) or "").strip()]
        if parts:
            return _e(" ".join(parts))
    if str(extra.get("vehicle") or "").strip():
        return _e(extra["vehicle"])
    return '<span class="muted">not stated in the file</span>'


def _test_line(meta) -> str:
    extra = dict(getattr(meta, "extra", None) or {})
    parts = [str(extra[k]) for k in ("lab", "test_date", "configuration") if str(extra.get(k) or "").strip()]
    return _e(", ".join(parts))


def _sig(value: Any, digits: int = 4) -> str:
    """A parameter to ``digits`` significant figures, in plain digits with thin-space thousands (``862 600``)."""
    if not isinstance(value, (int, float)) or isinstance(value, bool) or not math.isfinite(value):
        return _num(value)
    if value == 0 or abs(value) < 1e3 or abs(value) >= 1e12:
        return _num(value, f".{digits}g")
    rounded = round(value, digits - 1 - int(math.floor(math.log10(abs(value)))))
    return f"{rounded:,.0f}".replace(",", "\u202f")


def _model_row(name: str, values: Mapping[str, Any], note: str) -> list[str]:
    """A fit's row of the Summary's model table, from its :func:`_fit_values`."""
    return [name, _sig(values.get("k_n_per_m")), _sig(values.get("c_ns_per_m")), _num(values.get("zeta"), ".3g"),
            _num(values.get("nrmse"), ".1%"), _num(values.get("crush_error"), "+.1%"),
            _num(values.get("tm_error"), "+.1%"), note]


def _models_summary(analysis, data: Mapping[str, Any], lab_result: Any) -> str:
    """One row per identified model: its parameters and its errors against the measurement (every fit, least
    squares or model lab, through :func:`_fit_values`)."""
    header = ["model", "k [N/m]", "c [N·s/m]", "ζ", "NRMSE", "C error", "t_m error", "note"]
    rows: list[list[str]] = []
    m1 = data.get("kelvin_method1")
    if m1 is None:
        rows.append(["Kelvin, method 1", *["—"] * 6, "no t_m in the pulse"])
    else:
        rows.append(["Kelvin, method 1", _sig(m1["k_n_per_m"]), _sig(m1["c_ns_per_m"]),
                     _num(m1["zeta"], ".3g"), "—", _num(m1["crush_error"], "+.1%"),
                     _num(relative_error(m1.get("model_tm_s"), data.get("time_of_max_crush_s")), "+.1%"),
                     "feasible" if m1["feasible"] else '<strong class="bad">INFEASIBLE</strong>'])
    for fit, name in ((analysis.kelvin_fit, "Kelvin, least squares"), (analysis.maxwell_fit, "Maxwell, least squares")):
        if fit is None:
            rows.append([name, *["—"] * 6, "not fitted: " + ("no t_m in the pulse" if data.get("time_of_max_crush_s")
                                                            is None else "fits switched off or not possible")])
            continue
        values = _fit_values(fit, data)
        rows.append(_model_row(name, values, "converged" if values.get("success", True) else "not converged"))
    if lab_result is not None:
        values = _fit_values(lab_result, data)
        rows.append(_model_row(f'<code class="nobreak">{_e(values.get("model", "model lab"))}</code>', values,
                               "model lab"))
    return _grid(header, rows)


def _verdict_summary(diagnosis: Mapping[str, Any] | None, lab: Mapping[str, Any] | None) -> str:
    """The model lab's verdict on the Kelvin model (``crashdash diagnose``), or 'not computed'."""
    verdict = (diagnosis or {}).get("verdict") or (lab or {}).get("verdict")
    if verdict is None:
        return _nc("run crashdash report --diagnose, or diagnose on the Model lab page")
    src = diagnosis if diagnosis is not None and diagnosis.get("verdict") else lab or {}
    base = src.get("baseline") or {}
    model = base.get("model", "kelvin")
    window = base.get("window_nrmse", base.get("nrmse"))
    floor = src.get("noise_floor_nrmse")
    numbers = (f"window NRMSE {_num(window, '.1%')}, noise floor {_num(floor, '.2%')}"
               if window is not None and floor is not None else "")
    grade = (base.get("iso18571") or {}).get("grade")
    if grade:
        numbers += f"{'; ' if numbers else ''}ISO/TS 18571 rating {_e(grade)}"
    if verdict == "adequate":
        head = f"<strong>{_e(model)} is adequate</strong>: its misfit is within the measurement's noise"
        cls = ""
    else:
        effect = src.get("suggested_effect")
        head = (f"<strong>{_e(model)} misses an effect</strong>"
                + (f": add <code>{_e(effect)}</code>" if effect else ": no candidate effect pays for its parameter"))
        cand = next((c for c in src.get("candidates") or () if c.get("effect") == effect), None)
        if cand is not None and cand.get("nrmse") is not None:
            head += f" (NRMSE {_num(base.get('nrmse'), '.1%')} → {_num(cand['nrmse'], '.1%')})"
        cls = " bad"
    return f'<div class="verdict{cls}">{head}{f"; {numbers}." if numbers else "."}</div>'


_SEVERITY_VEHICLE: tuple[tuple[str, str, str, str], ...] = (
    # (key, label, format, unit)
    ("asi_2010", "ASI (EN 1317-1:2010)", ".3g", ""),
    ("asi_1998", "ASI (EN 1317-1:1998)", ".3g", ""),
    ("asi_class", "impact severity class", "", ""),
    ("thiv_kmh", "THIV", ".3g", "km/h"),
    ("phd_g", "PHD", ".3g", "g"),
    ("oiv_mps", "OIV", ".3g", "m/s"),
    ("ora_g", "ORA", ".3g", "g"),
    ("olc_g", "OLC", ".3g", "g"),
    ("clip3ms_g", "3 ms clip", ".3g", "g"),
)

_SEVERITY_DUMMY: tuple[tuple[str, str, str, str], ...] = (
    ("hic15", "HIC15", ".4g", ""),
    ("hic36", "HIC36", ".4g", ""),
    ("chest_3ms_g", "chest 3 ms", ".3g", "g"),
    ("femur_left_n", "femur L", ".4g", "N"),
    ("femur_right_n", "femur R", ".4g", "N"),
    ("nij", "Nij", ".3g", ""),
)


def _channel_text(analysis, data: Mapping[str, Any]) -> str:
    used = [str(c) for c in data.get("channels_used") or ()]
    if len(used) > 1:
        text = f"mean of {len(used)}: " + ", ".join(f"<code>{_e(c)}</code>" for c in used)
    else:
        text = f"<code>{_e(used[0] if used else analysis.channel)}</code>"
    if data.get("engine_channel"):
        text += f"; engine X <code>{_e(data['engine_channel'])}</code>"
    return text


def _is_bad(classification: Any) -> bool:
    return isinstance(classification, str) and classification.startswith(("above", "worse", "full penalty"))


def _flag(text: str, classification: Any) -> str:
    """A severity value, bold red when its classification is above a limit or class."""
    return f'<strong class="bad">{text}</strong>' if _is_bad(classification) else text


def _severity_vehicle_line(sev: Mapping[str, Any]) -> str:
    vehicle = sev.get("vehicle") or {}
    cls = {c.get("key"): c.get("classification") for c in sev.get("vehicle_criteria") or () if isinstance(c, Mapping)}
    cells = []
    for key, label, spec, unit in _SEVERITY_VEHICLE:
        value = vehicle.get(key)
        if value is None or key in ("asi_1998", "asi_class"):
            continue
        text = f"{_e(label)} {_num(value, spec, unit=unit)}"
        if key == "asi_2010":
            edition_class = vehicle.get("asi_class")
            text = (f"ASI {_num(value, spec)} (2010; 1998: {_num(vehicle.get('asi_1998'), spec)}), class "
                    f"{_e(edition_class if edition_class is not None else '—')}")
        cells.append(_flag(text, cls.get(key)))
    return " · ".join(cells) if cells else "no criterion computable from this file's channels"


def _severity_dummies(sev: Mapping[str, Any]) -> str:
    dummies = [d for d in sev.get("dummies") or () if isinstance(d, Mapping)]
    if not dummies:
        return ""
    header = ["dummy", *[f"{label}{f' [{unit}]' if unit else ''}" for _, label, _, unit in _SEVERITY_DUMMY]]
    rows = []
    for d in dummies:
        cls = {c.get("key"): c.get("classification") for c in d.get("criteria") or () if isinstance(c, Mapping)}
        name = " ".join(str(x) for x in (d.get("position") or "dummy", d.get("dummy_size") or "") if x)
        rows.append([_e(name), *[_flag(_num(d.get(k), spec), cls.get(k)) for k, _, spec, _ in _SEVERITY_DUMMY]])
        pub = d.get("published")
        if isinstance(pub, Mapping):
            published = {"hic36": pub.get("hic"), "chest_3ms_g": pub.get("chest_3ms_g"),
                         "femur_left_n": pub.get("femur_left_n"), "femur_right_n": pub.get("femur_right_n")}
            rows.append([f'<span class="muted">{_e(name)}, published ({_e(pub.get("source") or "file")})</span>',
                         *[f'<span class="muted">{_num(published.get(k), spec)}</span>' if k in published else ""
                           for k, _, spec, _ in _SEVERITY_DUMMY]])
    return _grid(header, rows)


def _severity_summary(sev: Mapping[str, Any] | None) -> tuple[str, str]:
    """(the vehicle line, the dummy table) of page 1."""
    if not sev:
        return _nc("no severity criteria in this analysis"), ""
    return _severity_vehicle_line(sev), _severity_dummies(sev)


def _summary_metrics(data: Mapping[str, Any]) -> str:
    no_stop = data.get("time_of_max_crush_s") is None
    rows = [("peak deceleration", f"{_num(data.get('peak_decel_g'), '.4g', unit='g')} at "
                                  f"{_num(data.get('peak_time_s'), '.4f', unit='s')}"),
            ("delta-V", f"{_num(data.get('delta_v_mps'), '.4g', unit='m/s')} "
                        f"({_num(data.get('delta_v_mps'), '.4g', KMH_PER_MPS, 'km/h')})"),
            ("max crush C, t_m", '— <span class="muted">(the velocity never reaches zero)</span>' if no_stop else
             f"{_num(data.get('max_crush_m'), '.4g', unit='m')} at "
             f"{_num(data.get('time_of_max_crush_s'), '.4f', unit='s')}"),
            ("t_f, COR", f"{_num(data.get('separation_time_s'), '.4f', unit='s')}, "
                         f"{_num(data.get('restitution'), '.3f')}"),
            ("ESW, t_c/t_m", f"{_num(data.get('esw_mps2'), '.4g', 1.0 / G_MPS2, 'g')}, "
                             f"{_num(data.get('tc_over_tm'), '.4f')}")]
    if "channel_spread" in data:
        spread = data.get("channel_spread")
        rows.append(("sensor spread", "— (one channel)" if not spread else
                     f"peak {_num(spread.get('peak_decel_g'), '.3g', unit='g')}, "
                     f"C {_num(spread.get('max_crush_m'), '.3g', unit='m')}"))
    if "barrier_energy_ratio" in data or "impulse_ratio" in data:
        energy, impulse = data.get("barrier_energy_ratio"), data.get("impulse_ratio")
        rows.append(("barrier energy, impulse", '— <span class="muted">(no barrier force in the file)</span>'
                     if energy is None and impulse is None else f"{_num(energy, '.3f')}, {_num(impulse, '.3f')}"))
    else:
        rows.append(("barrier energy, impulse", _nc()))
    return _table(rows, css="compact")


def _summary(analysis, record, data: Mapping[str, Any], heading: str, *, lab: Mapping[str, Any] | None,
             lab_result: Any, diagnosis: Mapping[str, Any] | None, file_set: str | None, n_files: int = 0) -> str:
    """Page 1: what was tested, what was measured, what the models say, the verdict, severity, warnings, signatures."""
    p = analysis.pulse
    s = p.settings
    meta = getattr(record, "metadata", None)
    test = ", ".join(t for t in (_e(analysis.format), _test_line(meta)) if t)
    mass = _num(p.mass_kg, ".6g", unit="kg") if p.mass_kg is not None else _nc("no mass given")
    speed = (f"{_num(p.v0_mps, '.4g', unit='m/s')} ({_num(p.v0_mps, '.4g', KMH_PER_MPS, 'km/h')})"
             if p.v0_mps is not None else _nc("no speed given"))
    if meta is not None:
        mass += _given(meta.mass_kg, p.mass_kg, "kg") if p.mass_kg is not None else ""
        speed += _given(meta.impact_speed_mps, p.v0_mps, "m/s") if p.v0_mps is not None else ""
    processing = "unfiltered" if s.cfc is None else f"CFC {s.cfc}"
    if s.route == "gaussian":
        processing += f", {s.n_gaussians}-Gaussian integration"
    rows = [("test", test), ("vehicle", _vehicle_text(meta)), ("test mass", mass), ("impact speed v0", speed),
            ("t = 0 (contact)", _t0_text(analysis, data)),
            ("channel", f"{_channel_text(analysis, data)} ({_e(processing)})")]
    others = f" and {n_files - 1} other files" if n_files > 1 else ""
    source = f'<p class="small">input: <code>{_e(_display_name(analysis.source))}</code>{others}' + (
        f'<br><span class="mono">{_e(file_set)}</span>' if file_set else "") + "</p>"
    n = len(data.get("warnings") or ())
    warn = "none" if n == 0 else f'<strong class="bad">{n}</strong> — listed under <a href="#warnings">Warnings</a>'
    vehicle_severity, dummy_table = _severity_summary(data.get("severity"))
    verdicts = [("model lab verdict", _verdict_summary(diagnosis, lab)), ("severity, vehicle", vehicle_severity)]
    out = ['<section id="summary" class="summary">', "<h2>Summary</h2>",
           '<div class="cols"><div>', "<h3>Test</h3>", _table(rows, css="compact"), "</div><div>",
           "<h3>Pulse</h3>", _summary_metrics(data), "</div></div>", source,
           "<h3>Models and their errors</h3>", _models_summary(analysis, data, lab_result),
           '<p class="muted small">Errors are (model − measured)/measured; NRMSE = RMS(model − '
           "measured)/max|measured| of the acceleration over contact to separation.</p>",
           "<h3>Verdict, severity, warnings</h3>", _table(verdicts, css="compact"), dummy_table,
           ('<p class="muted small">Bold red: above the limit or class the criterion is judged against (see '
            "Severity).</p>" if 'class="bad"' in vehicle_severity + dummy_table else ""),
           _table([("warnings", warn)], css="compact"),
           '<table class="signatures"><thead><tr><th></th><th>name</th><th>signature</th><th>date</th></tr></thead>'
           "<tbody>" + "".join(f"<tr><th>{role}</th><td></td><td></td><td></td></tr>"
                               for role in ("tested by", "checked by", "approved by")) + "</tbody></table>",
           "</section>"]
    return "".join(out)


def _display_name(source: str) -> str:
    """A source as users see it: its file (or folder) name, never a server path."""
    return Path(str(source).rstrip("/\\")).name or str(source)


# ----------------------------------------------------------------------------------------------------------------------
# Results sections that draw data other modules add (each shown when its data exist)


def _criteria_rows(criteria: Sequence[Mapping[str, Any]]) -> list[list[str]]:
    rows = []
    for c in criteria:
        window = c.get("window_s")
        limits = "; ".join(f"{_e(lim.get('label'))}: {_num(lim.get('value'), '.4g')}" for lim in c.get("limits") or ()
                           if isinstance(lim, Mapping))
        value = _num(c.get("value"), ".4g") if not isinstance(c.get("value"), str) else _e(c["value"])
        unit = "" if c.get("unit") in (None, "-", "") else f" {_e(c['unit'])}"
        rows.append([_e(c.get("label") or c.get("key")),
                     (value + unit) if c.get("value") is not None
                     else f'— <span class="muted">{_e(c.get("reason") or "")}</span>',
                     _e(", ".join(str(x) for x in c.get("channels") or ())), _num(c.get("cfc"), "d"),
                     "—" if not window else f"{_num(window[0], '.4f')}–{_num(window[1], '.4f')} s",
                     limits or "—", _flag(_e(c.get("classification") or "—"), c.get("classification"))])
    return rows


_CRITERIA_HEADER = ["criterion", "value", "channels", "CFC", "window", "limits", "classification"]


def _severity_section(analysis, data: Mapping[str, Any]) -> str:
    sev = data.get("severity")
    out = "<h2>Severity</h2>"
    if not sev:
        return out + f"<p>{NOT_COMPUTED}: this analysis holds no severity criteria.</p>"
    proto = sev.get("protocol") if isinstance(sev.get("protocol"), Mapping) else None
    if proto:  # the protocol whose limits the criteria carry (crashdash.severity.protocols)
        out += (f"<p>Limits and verdicts: <strong>{_e(proto.get('title'))}</strong> "
                f"({_e(proto.get('citation'))}); criteria it does not assess are shown without limits.</p>")
    vehicle = sev.get("vehicle") or {}
    criteria = [c for c in sev.get("vehicle_criteria") or () if isinstance(c, Mapping)]
    number = f" {_e(vehicle['vehicle'])}" if vehicle.get("vehicle") else ""
    out += f"<h3>Vehicle{number}</h3>"
    if criteria:
        out += _grid(_CRITERIA_HEADER, _criteria_rows(criteria))
    else:
        out += _table([(label, _num(vehicle.get(key), spec, unit=unit) if spec else _num(vehicle.get(key)))
                       for key, label, spec, unit in _SEVERITY_VEHICLE])
    for d in [d for d in sev.get("dummies") or () if isinstance(d, Mapping)]:
        name = " ".join(str(x) for x in (d.get("position") or "dummy", d.get("dummy_size") or "") if x)
        rows = _criteria_rows([c for c in d.get("criteria") or () if isinstance(c, Mapping)])
        out += f"<h3>Dummy: {_e(name)}</h3>" + (_grid(_CRITERIA_HEADER, rows) if rows else "<p>No criteria.</p>")
        pub = d.get("published")
        if isinstance(pub, Mapping):
            out += _table([(f"published ({pub.get('source') or 'file'})",
                            f"HIC {_num(pub.get('hic'), '.4g')} over {_num(pub.get('hic_t1_s'), '.4f')}–"
                            f"{_num(pub.get('hic_t2_s'), '.4f')} s; chest 3 ms "
                            f"{_num(pub.get('chest_3ms_g'), '.3g', unit='g')}; femur "
                            f"{_num(pub.get('femur_left_n'), '.4g')} / {_num(pub.get('femur_right_n'), '.4g')} N")],
                          css="compact")
    ovd = [d for d in sev.get("occupant_vs_dummy") or () if isinstance(d, Mapping)]
    if ovd:
        out += "<h3>The paper's occupant model against the dummy</h3>" + _grid(
            ["dummy", "paper model NRMSE", "fitted δ [m]", "fitted f [Hz]", "fitted NRMSE", "a0 paper [g]",
             "a0 fitted [g]", "chest 3 ms [g]"],
            [[_e(d.get("position") or ""), _num(d.get("paper_model_nrmse"), ".1%"),
              _num((d.get("fitted") or {}).get("slack_m"), ".3g"),
              _num((d.get("fitted") or {}).get("restraint_hz"), ".3g"),
              _num((d.get("fitted") or {}).get("nrmse"), ".1%"), _num(d.get("a0_paper_g"), ".3g"),
              _num(d.get("a0_fitted_g"), ".3g"), _num(d.get("chest_3ms_g"), ".3g")] for d in ovd])
    notes = [str(n) for n in sev.get("notes") or ()]
    if notes:
        out += "<h3>Notes</h3><ul>" + "".join(f"<li>{_e(n)}</li>" for n in notes) + "</ul>"
    return out + _severity_figures(analysis)


def _severity_figures(analysis) -> str:
    """The severity figures (:mod:`crashdash.severity.figures`) for what the test's channels allow: ASI(t), and per
    dummy the HIC windows on the head curve, the 3 ms clip on the chest curve and the occupant model over the chest."""
    report = getattr(analysis, "severity", None)
    if report is None:
        return ""
    from crashdash.severity import figures as sfig

    def has(item, key: str) -> bool:
        c = item.get(key)
        return c is not None and c.value is not None

    out = ""
    if getattr(report, "vehicle_inputs", None) is not None and (has(report, "asi_2010") or has(report, "asi_1998")):
        out += _figure_html(sfig.asi_figure(report, height=330, title=None), "fig-asi",
                            "ASI(t) of both EN 1317-1 editions against the EN 1317-2 class limits A, B, C.")
    for i, dummy in enumerate(report.dummies, start=1):
        name = " ".join(x for x in (dummy.position, dummy.size) if x) or f"dummy {i}"
        if has(dummy, "hic15") or has(dummy, "hic36"):
            out += _figure_html(sfig.hic_figure(dummy, height=330), f"fig-hic-{i}",
                                f"{name}: resultant head acceleration (CFC 1000) with the HIC15 and HIC36 windows "
                                "(and the published window where the file states one).")
        if has(dummy, "chest_3ms_g"):
            out += _figure_html(sfig.chest_figure(dummy, height=330), f"fig-chest-{i}",
                                f"{name}: resultant chest acceleration (CFC 180) with the 3 ms clip level.")
    for i, comparison in enumerate(report.occupant_vs_dummy, start=1):
        out += _figure_html(sfig.occupant_dummy_figure(comparison, height=360), f"fig-occupant-dummy-{i}",
                            f"{comparison.position or f'dummy {i}'}: measured chest X against the paper's occupant "
                            "model at its defaults, the fitted restraint and the best candidate.")
    return out


def _diagnosis_section(diagnosis: Mapping[str, Any] | None) -> str:
    if not diagnosis:
        return ""
    out = "<h2>Model lab diagnosis</h2>" + _verdict_summary(diagnosis, None)
    cands = [c for c in diagnosis.get("candidates") or () if isinstance(c, Mapping)]
    if cands:
        out += _grid(["effect", "NRMSE", "explains of the misfit", "what the measurement shows"],
                     [[f'<code class="nobreak">{_e(c.get("effect"))}</code>', _num(c.get("nrmse"), ".1%"),
                       _num(c.get("improvement"), ".0%"), _e(c.get("explanation") or "")] for c in cands])
    return out


# ----------------------------------------------------------------------------------------------------------------------
# Provenance: the input files, folded one line per folder


def file_set_sha256(files: Mapping[str, bytes]) -> str:
    """SHA-256 of a set of files: of the ``sha256sum`` lines ``<hex>  <name>\\n``, one per file, sorted by name.

    The names are relative to the test folder with ``/`` (as :func:`crashdash.batch.read_test_files` gives them), so
    ``find . -type f ! -path '*/.*' | sed 's|^\\./||' | LC_ALL=C sort | xargs sha256sum | sha256sum`` in the folder
    prints the same digest.

    Parameters
    ----------
    files : ``{name: bytes}``
    """
    lines = "".join(f"{hashlib.sha256(files[name]).hexdigest()}  {name}\n" for name in sorted(files))
    return hashlib.sha256(lines.encode("utf-8")).hexdigest()


FOLD_FILES: int = 4
"""A folder with at least this many input files is one line of the report's file table (its set's SHA-256)."""


def _folder_of(name: str) -> str:
    return name.rsplit("/", 1)[0] + "/" if "/" in name else ""


def _inputs(files: Mapping[str, bytes] | None) -> str:
    if not files:
        return "<h3>Input files</h3><p>Not given to the report (no hashes).</p>"
    folders: dict[str, list[str]] = {}
    for name in sorted(files):
        folders.setdefault(_folder_of(name), []).append(name)
    rows = []
    for folder, names in sorted(folders.items()):
        if len(names) < FOLD_FILES:
            rows += [[f"<code>{_e(n)}</code>", _num(len(files[n]), "d", unit="bytes"),
                      f"<code>{hashlib.sha256(files[n]).hexdigest()}</code>"] for n in names]
            continue
        leaves = [n[len(folder):] for n in names]
        label = (f"<code>{_e(folder or './')}</code> {len(names)} files "
                 f"(<code>{_e(leaves[0])}</code> … <code>{_e(leaves[-1])}</code>)")
        rows.append([label, _num(sum(len(files[n]) for n in names), "d", unit="bytes"),
                     f"<code>{file_set_sha256({n: files[n] for n in names})}</code>"])
    out = "<h3>Input files</h3>" + _grid(["files", "size", "SHA-256 (of the file, or of the folder's set)"], rows)
    if len(files) > 1:
        total = _num(sum(len(b) for b in files.values()), "d", unit="bytes")
        out += (f"<p>The whole set, {len(files)} files, {total}: SHA-256 <code>{file_set_sha256(files)}</code>.</p>"
                '<p class="muted small">A set\'s SHA-256 is that of its <code>sha256sum</code> lines (file SHA-256, '
                "two spaces, name relative to the test folder), sorted by name. In the test folder, <code>find . "
                "-type f ! -path '*/.*' | sed 's|^\\./||' | LC_ALL=C sort | xargs sha256sum | sha256sum</code> prints "
                "the whole set's, and <code>find FOLDER -type f | LC_ALL=C sort | xargs sha256sum | sha256sum</code> a "
                "folder's. "
                "Every file's own SHA-256 is in the data embedded in this report and listed below on screen.</p>")
        listing = _grid(["file", "size", "SHA-256"],
                        [[f"<code>{_e(n)}</code>", _num(len(files[n]), "d", unit="bytes"),
                          f"<code>{hashlib.sha256(files[n]).hexdigest()}</code>"] for n in sorted(files)])
        out += (f'<details class="no-print"><summary>Every input file with its SHA-256 ({len(files)})</summary>'
                f"{listing}</details>")
    return out


# ----------------------------------------------------------------------------------------------------------------------
# Print header and footer (CSS margin boxes; Chromium ≥ 131 prints them)


def _css_string(text: str) -> str:
    """``text`` as a double-quoted CSS string: anything but letters, digits and a few marks as a CSS hex escape."""
    safe = set("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789 .,:;_()[]#·–—")
    return '"' + "".join(c if c in safe else f"\\{ord(c):x} " for c in text) + '"'


def _page_css(heading: str, source: str) -> str:
    """``@page`` rules: A4, the test title in the header, the source and 'page n of N' in the footer."""
    title = heading if len(heading) <= 90 else heading[:89] + "…"
    box = 'font-family: "Segoe UI", Helvetica, Arial, sans-serif; font-size: 8pt; color: #5f6b76;'
    return (f"@page {{ size: A4 portrait; margin: 14mm 15mm;"
            f" @top-left {{ content: {_css_string(title)}; {box} }}"
            f" @top-right {{ content: \"crashdash report\"; {box} }}"
            f" @bottom-left {{ content: {_css_string(Path(source).name or source)}; {box} }}"
            f" @bottom-right {{ content: \"page \" counter(page) \" of \" counter(pages); {box} }} }}")


# ----------------------------------------------------------------------------------------------------------------------
# PDF through headless Chromium (optional: a Chromium binary; Playwright used when installed)


CHROMIUM_CANDIDATES: tuple[str, ...] = ("/usr/bin/chromium", "/usr/bin/chromium-browser", "/usr/bin/google-chrome")
"""Where :func:`find_chromium` looks when ``CRASHDASH_CHROMIUM`` is not set (Debian's package first)."""


def find_chromium() -> str | None:
    """The Chromium to print with: ``CRASHDASH_CHROMIUM`` when set, else the first of :data:`CHROMIUM_CANDIDATES`."""
    given = os.environ.get("CRASHDASH_CHROMIUM")
    if given:
        return given if Path(given).is_file() else None
    return next((c for c in CHROMIUM_CANDIDATES if Path(c).is_file()), None)


def pdf_unavailable_reason() -> str | None:
    """Why :func:`write_pdf` cannot run here (one line), or None when it can (a Chromium binary is all it needs)."""
    if find_chromium() is None:
        where = os.environ.get("CRASHDASH_CHROMIUM") or CHROMIUM_CANDIDATES[0]
        return (f"--pdf needs Chromium at {where} (Debian: apt-get install chromium; or set CRASHDASH_CHROMIUM); or "
                "open the HTML report in a browser and print it to PDF.")
    return None


PDF_ENGINES: tuple[str, ...] = ("auto", "playwright", "chromium")
"""How :func:`write_pdf` drives Chromium: Playwright when installed (``auto``), or Chromium's own ``--print-to-pdf``."""


def write_pdf(html_path: str | os.PathLike[str], pdf_path: str | os.PathLike[str], *, timeout_s: float = 300.0,
              engine: str = "auto") -> Path:
    """Print a report HTML file to an A4 PDF with headless Chromium (offline, figures drawn first); returns the path.

    Two ways, the same pages: through Playwright (a development dependency) when it is installed, which loads the page
    with the network cut off and waits until every figure has drawn; else Chromium's own ``--print-to-pdf`` (nothing
    but the browser needed), with name resolution blocked and a virtual-time budget for the figure scripts. Both
    take the page size, margins, header and footer from the report's ``@page`` rules.

    Parameters
    ----------
    html_path : the report written by :func:`write_report`
    pdf_path : PDF to write
    timeout_s : longest wait for each step (Chromium start, page load, figures drawn) [s]; generous, as a busy shared
        machine took 70 s in all for a report that takes 10 s on an idle one
    engine : ``"auto"`` (Playwright when installed, else Chromium's command line), ``"playwright"`` or
        ``"chromium"``

    Raises
    ------
    CrashDataError
        When Chromium (or, for ``engine="playwright"``, Playwright) is missing, or Chromium fails to print.
    """
    import importlib.util

    reason = pdf_unavailable_reason()
    if reason is not None:
        raise CrashDataError(reason)
    if not timeout_s > 0:
        raise CrashDataError(f"timeout_s must be > 0 s, got {timeout_s}.")
    if engine not in PDF_ENGINES:
        raise CrashDataError(f"engine must be one of {', '.join(PDF_ENGINES)}, got {engine!r}.")
    has_playwright = importlib.util.find_spec("playwright") is not None
    if engine == "playwright" and not has_playwright:
        raise CrashDataError("engine='playwright' needs the Python package playwright (pip install playwright); "
                             "engine='chromium' needs only Chromium.")
    source, target = Path(html_path).resolve(), Path(pdf_path)
    if not source.is_file():
        raise CrashDataError(f"No report at {source.name}; write it first (write_report).")
    exe = find_chromium()
    assert exe is not None  # pdf_unavailable_reason said so
    root = hasattr(os, "geteuid") and os.geteuid() == 0  # Chromium's sandbox refuses to run as root
    use_playwright = engine == "playwright" or (engine == "auto" and has_playwright)
    pdf = (_pdf_playwright if use_playwright else _pdf_chromium)(exe, source, timeout_s, root)
    target.write_bytes(pdf)
    return target


_FIGURES_DRAWN = "() => [...document.querySelectorAll('.figure > div[id]')].every(d => d.querySelector('.main-svg'))"
"""JavaScript predicate: every report figure has drawn its SVG."""


def _pdf_playwright(exe: str, source: Path, timeout_s: float, root: bool) -> bytes:
    from concurrent.futures import ThreadPoolExecutor

    from playwright.sync_api import Error as PlaywrightError
    from playwright.sync_api import sync_playwright

    ms = timeout_s * 1000.0

    def print_pdf() -> bytes:
        with sync_playwright() as pw:
            browser = pw.chromium.launch(executable_path=exe, headless=True, args=["--no-sandbox"] if root else [],
                                         timeout=ms)
            try:
                context = browser.new_context(offline=True)  # the report carries everything it draws
                page = context.new_page()
                page.goto(source.as_uri(), timeout=ms)
                page.wait_for_function(_FIGURES_DRAWN, timeout=ms)
                return page.pdf(prefer_css_page_size=True, print_background=True)
            finally:
                browser.close()

    try:
        # Its own thread: Playwright's sync API refuses a thread that already runs an event loop (or another
        # Playwright), as a notebook, a server or a test session may.
        with ThreadPoolExecutor(max_workers=1) as pool:
            return pool.submit(print_pdf).result()
    except PlaywrightError as exc:
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise CrashDataError(f"Chromium could not print {source.name} to PDF: {first}") from None


def _pdf_chromium(exe: str, source: Path, timeout_s: float, root: bool) -> bytes:
    import subprocess
    import tempfile

    with tempfile.TemporaryDirectory(prefix="crashdash-pdf-") as tmp:
        out = Path(tmp) / "report.pdf"
        args = [exe, "--headless", *(["--no-sandbox"] if root else []), "--disable-gpu", "--no-first-run",
                "--no-default-browser-check", "--no-pdf-header-footer", f"--user-data-dir={Path(tmp) / 'profile'}",
                "--host-resolver-rules=MAP * ~NOTFOUND",  # offline: no name resolves (the report needs none)
                "--virtual-time-budget=30000", f"--print-to-pdf={out}", source.as_uri()]
        try:
            proc = subprocess.run(args, stdin=subprocess.DEVNULL, capture_output=True, timeout=timeout_s, check=False)
        except subprocess.TimeoutExpired:
            raise CrashDataError(f"Chromium did not print {source.name} within {timeout_s:.0f} s; try again on a "
                                 "less busy machine or give a longer timeout.") from None
        except OSError as exc:
            raise CrashDataError(f"Chromium at {exe} could not start: {exc.strerror or exc}.") from None
        pdf = out.read_bytes() if out.is_file() else b""
        if not pdf.startswith(b"%PDF-"):
            said = [line for line in proc.stderr.decode("utf-8", "replace").splitlines() if line.strip()]
            raise CrashDataError(f"Chromium could not print {source.name} to PDF (exit {proc.returncode})"
                                 + (f": {said[-1][:200]}" if said else "."))
        return pdf


def _json_for_script(data: Any) -> str:
    """JSON safe inside a ``<script>`` element (no ``</``, no ``<!--``)."""
    text = json.dumps(to_jsonable(data), sort_keys=True, indent=1, allow_nan=False, ensure_ascii=False)
    return text.replace("<", "\\u003c").replace(">", "\\u003e").replace("&", "\\u0026")


def build_report(
    analysis: Analysis,
    *,
    record: CrashRecord | None = None,
    files: Mapping[str, bytes] | None = None,
    title: str | None = None,
    lab_result: Any = None,
    diagnosis: Any = None,
    generated_at: _dt.datetime | str | None = None,
) -> str:
    """The HTML report of one analysed test, as one self-contained string.

    Length: the parameter documentation takes a third; the code (about 70 lines) gathers the analysis, the lab
    and the diagnosis and fills the one page template with them.

    Parameters
    ----------
    analysis : :class:`crashdash.analysis.Analysis` of the test
    record : the :class:`crashdash.record.CrashRecord` it came from (for the file's metadata); optional
    files : the input file(s) as ``{name: bytes}`` for the SHA-256 table (an EV5 test has several); optional
    title : report heading (default: the metadata title, else the source name)
    lab_result : the model lab's result (:func:`model_lab_result`, or any ``to_dict()`` object or dict), shown when
        given
    diagnosis : the model lab's diagnosis of the Kelvin model (:func:`crashdash.lab.diagnose.diagnose`, or its
        ``to_dict()``): its verdict on page 1 and its ranked candidates in the results; "not computed" when None
    generated_at : time stamp to print (default: now, UTC, to the second)

    Raises
    ------
    CrashDataError
        When ``analysis`` is not an analysis result.
    """
    import plotly.offline

    if not hasattr(analysis, "to_dict") or not hasattr(analysis, "pulse"):
        raise CrashDataError("build_report needs an analysis result from crashdash.analysis.analyze_record.")
    data = analysis.to_dict()
    meta = getattr(record, "metadata", None)
    heading = title or (meta.title if meta is not None and meta.title else "") or analysis.source or "crash test"
    if generated_at is None:
        generated_at = _dt.datetime.now(_dt.timezone.utc).replace(microsecond=0)
    stamp = generated_at.isoformat() if isinstance(generated_at, _dt.datetime) else str(generated_at)
    lab = None if lab_result is None else (lab_result.to_dict() if hasattr(lab_result, "to_dict")
                                           else dict(lab_result))
    diag = None if diagnosis is None else (diagnosis.to_dict() if hasattr(diagnosis, "to_dict") else dict(diagnosis))
    digest = None
    if files:
        digest = (f"set SHA-256 {file_set_sha256(files)}" if len(files) > 1
                  else f"SHA-256 {hashlib.sha256(next(iter(files.values()))).hexdigest()}")
    body = "".join([
        _summary(analysis, record, data, heading, lab=lab, lab_result=lab_result, diagnosis=diag, file_set=digest,
                 n_files=len(files or {})),
        '<section class="page results">',
        _figures_pulse(analysis, data),
        _metrics(data),
        "</section>",
        "<section>",
        _method1(data.get("kelvin_method1")),
        _figure_centroid(data),
        "</section>",
        "<section>",
        _fits(analysis, data),
        _figures_models(analysis, data),
        "</section>",
        "<section>",
        "<h2>Occupant</h2>",
        _occupant_table(data.get("occupant")),
        _figures_occupant(analysis, data),
        "</section>",
        "<section>",
        _severity_section(analysis, data),
        "</section>",
        _lab_section(lab_result, analysis),
        _diagnosis_section(diag),
        _warnings(data.get("warnings") or ()),
        '<section class="page appendix">',
        "<h2>Appendix: provenance</h2>",
        _identity(analysis, record, heading),
        _settings(analysis),
        _steps(analysis.pulse),
        _inputs(files),
        "</section>",
    ])
    embedded = {"analysis": data,
                "files": {name: hashlib.sha256(b).hexdigest() for name, b in sorted((files or {}).items())},
                "file_set_sha256": file_set_sha256(files) if files else None,
                "crashdash_version": __version__}
    if lab is not None:
        embedded["model_lab"] = lab
    if diag is not None:
        embedded["diagnosis"] = diag
    return _PAGE.substitute(
        version=_e(__version__),
        title=_e(heading),
        css=_CSS,
        page_css=_page_css(heading, analysis.source),
        plotlyjs=plotly.offline.get_plotlyjs().replace("</script", "<\\/script"),
        timestamp_id=TIMESTAMP_ID,
        stamp=_e(stamp),
        body=body,
        data=_json_for_script(embedded),
    )


def _steps(pulse) -> str:
    steps = getattr(pulse, "steps", ())
    if not steps:
        return ""
    return "<h3>Processing steps</h3><ol>" + "".join(f"<li>{_e(s)}</li>" for s in steps) + "</ol>"


def analysis_csv(analysis: Analysis, *, name: str | None = None) -> str:
    """The ``analyze`` figures of one test as a one-row CSV, with the same columns a batch results row has.

    Parameters
    ----------
    analysis : :class:`crashdash.analysis.Analysis`
    name : the ``file`` cell (default: the analysis source)
    """
    row: dict[str, Any] = {"file": name or analysis.source, "error": None}
    row.update(flatten(analysis.to_dict()))
    return csv_table(tuple(row), (row,))


def analysis_json(analysis: Analysis) -> str:
    """The ``crashdash analyze --json`` object of one test as JSON text (sorted keys)."""
    return json.dumps(to_jsonable(analysis.to_dict()), indent=2, sort_keys=True, allow_nan=False) + "\n"


def write_report(path: str | os.PathLike[str], analysis: Analysis, **kwargs: Any) -> Path:
    """Build the report (:func:`build_report` keywords) and write it to ``path`` (UTF-8); returns the path."""
    target = Path(path)
    target.write_text(build_report(analysis, **kwargs), encoding="utf-8")
    return target


__all__ = ["CHROMIUM_CANDIDATES", "FIGURE_WIDTH_PX", "FOLD_FILES", "NOT_COMPUTED", "PDF_ENGINES", "PLOTLY_CONFIG",
           "TIMESTAMP_ID", "ModelLabResult", "analysis_csv", "analysis_json", "build_report", "file_set_sha256",
           "find_chromium", "model_lab_result", "pdf_unavailable_reason", "write_pdf", "write_report"]
