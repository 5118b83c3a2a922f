"""One self-contained HTML report per test: opens offline, prints cleanly to PDF (A4), reproducible.

The report holds the test's identity and metadata, the input files with their SHA-256, the crashdash and library
versions, every processing setting, the pulse / velocity / crush and force–deflection figures, the metrics, Kelvin
method 1 with its feasibility verdict, the Kelvin and Maxwell fits, the occupant figures, the model-lab result when
one is given, and every warning. Plotly's JavaScript is embedded once; there are no external scripts, styles, fonts or
links. The same file and settings give byte-identical reports apart from the time stamp (fixed figure ids, sorted
keys, no random identifiers). A machine-readable copy of the numbers (``analyze --json``) is embedded as
``<script type="application/json" id="crashdash-analysis">``.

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
from crashdash.units import G_MPS2, KMH_PER_MPS

if TYPE_CHECKING:  # pragma: no cover
    from crashdash.analysis import Analysis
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
table { border-collapse: collapse; width: 100%; margin: 1mm 0 3mm; break-inside: auto; }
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
@page { size: A4 portrait; margin: 14mm 15mm; }
@media print {
  body { max-width: none; padding: 0; font-size: 9.5pt; }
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
    """A number for a table cell (``—`` when missing)."""
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "—"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, (int, float)):
        text = f"{(value if scale == 1.0 else value * scale):{spec}}"
        return f"{text} {unit}" if unit else text
    return _e(value)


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
    rows = [("test", _e(title)), ("source", _e(analysis.source)), ("format", _e(analysis.format)),
            ("channel", _e(analysis.channel))]
    meta = getattr(record, "metadata", None)
    if meta is not None and meta.title:
        rows.append(("title in file", _e(meta.title)))
    rows.append(("test mass", _num(pulse.mass_kg, ".6g", unit="kg")
                 + _given(meta.mass_kg if meta is not None else None, pulse.mass_kg, "kg")))
    rows.append(("impact speed v0", f"{_num(pulse.v0_mps, '.4g', unit='m/s')} "
                                    f"({_num(pulse.v0_mps, '.4g', KMH_PER_MPS, 'km/h')})"
                 + _given(meta.impact_speed_mps if meta is not None else None, pulse.v0_mps, "m/s")))
    out = "<h2>Test</h2>" + _table(rows)
    if meta is not None and meta.extra:
        out += "<h3>Metadata in the file</h3>" + _table([(k, _e(meta.extra[k])) for k in sorted(meta.extra)])
    return out


def _given(in_file: float | None, used: float, unit: str) -> str:
    if in_file is None:
        return ' <span class="muted">(given by the user; the file does not state it)</span>'
    if math.isclose(in_file, used, rel_tol=1e-12):
        return ' <span class="muted">(from the file)</span>'
    return f' <span class="muted">(given by the user; the file states {_num(in_file, ".6g", unit=unit)})</span>'


def _inputs(files: Mapping[str, bytes] | None) -> str:
    if not files:
        return ""
    rows = [(f"<code>{_e(name)}</code>", _num(len(files[name]), "d", unit="bytes"),
             f"<code>{hashlib.sha256(files[name]).hexdigest()}</code>") for name in sorted(files)]
    return "<h2>Input files</h2>" + _grid(["file", "size", "SHA-256"], rows)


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
                            + ("(set by the user)" if s.contact_time_s is not None
                               else "(detected)" if s.detect_contact else "(detection off: the file's t = 0)")),
        ("filter", "none (unfiltered)" if s.cfc is None else f"SAE J211-1 CFC {s.cfc}"),
        ("integration route", "CFC-filtered samples" if s.route == "cfc"
         else f"sum of {s.n_gaussians} Gaussians fitted to the pulse (the paper's route)"),
    ]
    if analysis.occupant is not None:
        rows.append(("occupant slack δ / restraint f", f"{_num(analysis.slack_m, '.3g', unit='m')} / "
                                                      f"{_num(analysis.restraint_hz, '.3g', unit='Hz')}"))
    return "<h2>Processing settings</h2>" + _table(rows) + _software()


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
    ("start", "optimiser start", "", ""),
    ("filtered_cfc", "model filtered with CFC", "", ""),
    ("nfev", "residual evaluations", "d", ""),
    ("success", "converged", "", ""),
    ("message", "note", "", ""),
)


def _fits(data: Mapping[str, Any]) -> str:
    fits = {"Kelvin (spring ∥ damper)": data.get("kelvin_fit"),
            "Maxwell (spring in series with damper)": data.get("maxwell_fit")}
    out = "<h2>Kelvin and Maxwell fits (least squares)</h2>"
    present = {name: fit for name, fit in fits.items() if fit is not None}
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
        return "<h2>Warnings</h2><p>None.</p>"
    return "<h2>Warnings</h2><ul class=\"warnings\">" + "".join(f"<li>{_e(w)}</li>" for w in warnings) + "</ul>"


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
    if p.mass_kg is not None:
        import numpy as np

        after = np.asarray(p.time_s) >= 0.0
        fig = figures.force_deflection_figure(np.asarray(p.crush_m)[after], np.asarray(p.accel_mps2)[after],
                                              mass_kg=p.mass_kg, max_crush_m=data.get("max_crush_m"), height=320)
        out += _figure_html(fig, "fig-force-deflection", "Barrier force −m·a against crush, from contact on.")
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


@dataclass(frozen=True)
class ModelLabResult:
    """The model lab's final model for a test, with the error after each step (Kelvin, then each effect added).

    Attributes
    ----------
    model : model string, e.g. ``"kelvin+plastic_unloading"``
    parameters : fitted values, name → value [SI units as in the names]
    nrmse : RMS(model − measured)/max|measured| over [contact, separation] [-]
    max_crush_m : model C [m] (None when the model never stops)
    time_of_max_crush_s : model t_m [s] (None when the model never stops)
    restitution : model COR [-] (None without separation)
    error_history : one entry per step: ``{"model", "nrmse", "window_nrmse", "n_parameters"}``
    response : the final model's histories as a :class:`~crashdash.models.response.Response` (acceleration as the
        sensor would read it after the same processing), for the figure; None when not kept
    """

    model: str
    parameters: Mapping[str, float]
    nrmse: float
    max_crush_m: float | None
    time_of_max_crush_s: float | None
    restitution: float | None
    error_history: tuple[Mapping[str, Any], ...]
    response: Any = field(default=None, repr=False, compare=False)

    def to_dict(self) -> dict[str, Any]:
        """JSON-able dict (parameters sorted by name)."""
        return {"model": self.model, "parameters": {k: self.parameters[k] for k in sorted(self.parameters)},
                "nrmse": self.nrmse, "max_crush_m": self.max_crush_m,
                "time_of_max_crush_s": self.time_of_max_crush_s, "restitution": self.restitution,
                "error_history": [dict(h) for h in self.error_history]}


def model_lab_result(pulse: ProcessedPulse, model: str, *, mass_kg: float | None = None) -> ModelLabResult:
    """Fit a model-lab model (``"kelvin+EFFECT+…"``) to a processed pulse, keeping the error after each step.

    The steps are the model lab's own: Kelvin first, then each effect added and refitted from the previous fit
    (:func:`crashdash.lab.composite.fit_composite`, :func:`~crashdash.lab.composite.extend_fit`).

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

    from crashdash.lab.composite import extend_fit, fit_composite, prepare
    from crashdash.lab.effects import parse_model
    from crashdash.models.response import Response

    effects = parse_model(model)
    data = prepare(pulse, mass_kg=mass_kg)
    fit = fit_composite(data, ())
    steps = [fit]
    for effect in effects:
        fit = extend_fit(data, fit, effect)
        steps.append(fit)
    history = tuple({"model": f.model, "nrmse": f.nrmse, "window_nrmse": f.window_nrmse,
                     "n_parameters": f.n_parameters} for f in steps)
    h = fit.history
    response = Response(t_s=h.t_s, crush_m=h.crush_m, velocity_mps=h.velocity_mps, accel_mps2=h.measured_model_mps2,
                        separation_time_s=_math.inf if fit.separation_time_s is None else fit.separation_time_s)
    return ModelLabResult(model=fit.model, parameters=dict(fit.parameters), nrmse=fit.nrmse,
                          max_crush_m=fit.max_crush_m, time_of_max_crush_s=fit.time_of_max_crush_s,
                          restitution=fit.restitution, error_history=history, response=response)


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


def _json_for_script(data: Any) -> str:
    """JSON safe inside a ``<script>`` element (no ``</``, no ``<!--``)."""
    from crashdash.cli import to_jsonable

    text = json.dumps(to_jsonable(data), sort_keys=True, indent=1, allow_nan=False, ensure_ascii=False)
    return text.replace("<", "\\u003c").replace(">", "\\u003e").replace("&", "\\u0026")


def build_report(
    analysis: Analysis,
    *,
    record: CrashRecord | None = None,
    files: Mapping[str, bytes] | None = None,
    title: str | None = None,
    lab_result: Any = None,
    generated_at: _dt.datetime | str | None = None,
) -> str:
    """The HTML report of one analysed test, as one self-contained string.

    Parameters
    ----------
    analysis : :class:`crashdash.analysis.Analysis` of the test
    record : the :class:`crashdash.record.CrashRecord` it came from (for the file's metadata); optional
    files : the input file(s) as ``{name: bytes}`` for the SHA-256 table (an EV5 test has several); optional
    title : report heading (default: the metadata title, else the source name)
    lab_result : the model lab's result (:func:`model_lab_result`, or any ``to_dict()`` object or dict), shown when
        given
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
    body = "".join([
        _identity(analysis, record, heading),
        _inputs(files),
        _settings(analysis),
        '<section class="page">',
        _figures_pulse(analysis, data),
        "</section>",
        "<section>",
        _metrics(data),
        _method1(data.get("kelvin_method1")),
        _figure_centroid(data),
        "</section>",
        "<section>",
        _fits(data),
        _figures_models(analysis, data),
        "</section>",
        "<section>",
        "<h2>Occupant</h2>",
        _occupant_table(data.get("occupant")),
        _figures_occupant(analysis, data),
        "</section>",
        _lab_section(lab_result, analysis),
        _warnings(data.get("warnings") or ()),
        _steps(analysis.pulse),
    ])
    embedded = {"analysis": data,
                "files": {name: hashlib.sha256(b).hexdigest() for name, b in sorted((files or {}).items())},
                "crashdash_version": __version__}
    if lab_result is not None:
        embedded["model_lab"] = lab_result.to_dict() if hasattr(lab_result, "to_dict") else dict(lab_result)
    return _PAGE.substitute(
        version=_e(__version__),
        title=_e(heading),
        css=_CSS,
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
    from crashdash.batch import BatchResult, flatten

    row = {"file": name or analysis.source, "error": None}
    row.update(flatten(analysis.to_dict()))
    return BatchResult(columns=tuple(row), rows=(row,)).to_csv()


def analysis_json(analysis: Analysis) -> str:
    """The ``crashdash analyze --json`` object of one test as JSON text (sorted keys)."""
    from crashdash.cli import to_jsonable

    return json.dumps(to_jsonable(analysis.to_dict()), indent=2, sort_keys=True, allow_nan=False) + "\n"


def write_report(path: str | os.PathLike[str], analysis: Analysis, **kwargs: Any) -> Path:
    """Build the report (:func:`build_report` keywords) and write it to ``path`` (UTF-8); returns the path."""
    target = Path(path)
    target.write_text(build_report(analysis, **kwargs), encoding="utf-8")
    return target


__all__ = ["FIGURE_WIDTH_PX", "PLOTLY_CONFIG", "TIMESTAMP_ID", "ModelLabResult", "analysis_csv", "analysis_json",
           "build_report", "model_lab_result", "write_report"]
