"""Severity: vehicle-pulse indices with their classes, ASI(t), the HIC windows on the head curve, the 3 ms clip on
the chest curve, the lab's published values beside ours, and the occupant model against each dummy."""

from __future__ import annotations

import dataclasses

import pandas as pd
import streamlit as st

from crashdash.severity import figures as severity_figures
from crashdash.severity.protocols import PROTOCOLS, apply_protocol
from crashdash.severity.published import published_from_files
from pages import _cache, _state, _widgets

st.title("Severity")
st.caption("Standard severity numbers of the test: from the vehicle accelerometers (CFC 180) the EN 1317 ASI "
           "(1998 and 2010 editions), THIV and PHD, the NCHRP 350 / MASH flail-space OIV and ORA and the Euro NCAP "
           "OLC; from the dummy the FMVSS 208 HIC15/HIC36 (head, CFC 1000, exact window search), chest 3 ms clip "
           "(CFC 180), femur forces and Nij (CFC 600). A criterion the file's channels do not allow is shown as — "
           "with its reason below. The limits and verdicts are those of the protocol chosen below; a criterion it "
           "does not assess is shown without limits.")

analysis = _cache.require_analysis()
report = analysis.severity
if report is None:
    st.info("No severity criteria for this analysis.")
    st.stop()
test = st.session_state.get("test") or {}
if test.get("files") and any(d.published is None for d in report.dummies):  # an uploaded EV5 set
    found = published_from_files(test["files"])
    report = dataclasses.replace(report, dummies=tuple(
        d if d.published is not None else dataclasses.replace(d, published=found.get((d.vehicle, d.position)))
        for d in report.dummies))


choice = st.selectbox("Protocol (limits and verdicts)", list(PROTOCOLS), format_func=lambda k: PROTOCOLS[k].title,
                      **_state.bind("severity_protocol"))
report = apply_protocol(report, choice)
st.caption(_cache.md_text(f"Limits: {PROTOCOLS[choice].citation}."))


def _value(c, digits: int = 3) -> str:
    if c is None or c.value is None:
        return "—"
    unit = "" if c.unit == "-" else f" {c.unit}"
    return f"{c.value:.{digits}g}{unit}"


st.subheader(f"Vehicle {report.vehicle}".strip() + (f" ({report.accelerometer.replace('_', ' ')})"
                                                     if report.accelerometer else ""))
def _columns(n: int, per_row: int = 4) -> list:
    """``n`` metric slots, ``per_row`` to a row (a metric needs room for its number and unit)."""
    slots: list = []
    while len(slots) < n:
        slots.extend(st.columns(per_row))
    return slots[:n]


shown = ("asi_1998", "asi_2010", "thiv_kmh", "phd_g", "oiv_mps", "ora_g", "olc_g", "clip3ms_g")
for col, key in zip(_columns(len(shown)), shown):
    c = report.get(key)
    if c is None:
        continue
    col.metric(c.label.split(" (")[0] + (" " + key[-4:] if key.startswith("asi") else ""), _value(c),
               delta=c.classification if c.classification else None, delta_arrow="off",
               delta_color="inverse" if c.classification and c.classification.startswith("above") else "off",
               help=_cache.md_text(c.label))
if report.get("asi_2010") is not None and report.get("asi_2010").value is not None:
    _widgets.chart(severity_figures.asi_figure(report), key="severity_asi")

for d in report.dummies:
    st.subheader(f"Dummy: {d.position}" + (f" ({d.size})" if d.size else ""))
    keys = ("hic15", "hic36", "chest_3ms_g", "chest_deflection_mm", "femur_left_n", "femur_right_n", "nij")
    published = {"hic36": "hic", "chest_3ms_g": "chest_3ms_g", "femur_left_n": "femur_left_n",
                 "femur_right_n": "femur_right_n"}
    for col, key in zip(_columns(len(keys)), keys):
        c = d.get(key)
        if c is None:
            continue
        pub = getattr(d.published, published[key]) if d.published is not None and key in published else None
        col.metric(c.label.split(" (")[0], _value(c, 4),
                   delta=f"published by the lab: {pub:.4g}" if pub is not None else None, delta_color="off",
                   delta_arrow="off", help=_cache.md_text(c.reason or f"{c.label}; " + ", ".join(
                       f"{lim.label} {lim.value:g}" for lim in c.limits)))
    left, right = st.columns(2)
    with left:
        _widgets.chart(severity_figures.hic_figure(d), key=f"severity_hic_{d.vehicle}_{d.position}")
    with right:
        _widgets.chart(severity_figures.chest_figure(d), key=f"severity_chest_{d.vehicle}_{d.position}")
    loads = severity_figures.loads_figure(d)
    if loads is not None:
        _widgets.chart(loads, key=f"severity_loads_{d.vehicle}_{d.position}")

for o in report.occupant_vs_dummy:
    st.subheader(f"The paper's occupant model against the {o.position} dummy")
    c = st.columns(5)
    _widgets.occupant_misfit_metrics(o, c)
    c[2].metric("a0 paper formula", _widgets.fmt(o.a0_paper_g, "g"))
    c[3].metric("a0 fitted model", _widgets.fmt(o.a0_fitted_g, "g"))
    c[4].metric("chest 3 ms (measured)", _widgets.fmt(o.chest_3ms_g, "g"))
    st.dataframe(pd.DataFrame([{"effect added": cand.effect, "NRMSE": f"{cand.nrmse * 100:.1f} %",
                                "ΔBIC": f"{cand.delta_bic:.3g}", "pays": "yes" if cand.delta_bic < 0 else "no"}
                               for cand in o.candidates]), hide_index=True, width="stretch")
    st.caption("Drawn over the measured chest on the **Occupant** page.")

with st.expander("Every criterion: channels, CFC, window, limits, reason", expanded=False):
    st.dataframe(pd.DataFrame(severity_figures.criteria_rows(report)), hide_index=True, width="stretch")
if report.notes:
    st.markdown("**Notes**")
    for note in report.notes:
        st.caption(_cache.md_text(note))
