"""Model lab: see where the model fails, learn which physical effect is missing, add it and watch the error fall."""

from __future__ import annotations

import pandas as pd
import streamlit as st

from crashdash.errors import CrashDataError
from crashdash.lab import figures as lab_figures
from crashdash.lab import LabSession
from crashdash.lab.checks import barrier_check, engine_check
from crashdash.lab.effects import EFFECTS, model_name
from crashdash.units import G_MPS2, KMH_PER_MPS
from pages import _cache, _state, _widgets

st.title("Model lab")
st.caption("Start from the Kelvin model, see where it leaves the noise band, and let the lab fit every physical "
           "effect it lacks. Each candidate is ranked by how much of the misfit it explains, penalised for its extra "
           "parameters (BIC with the effective sample count of the filtered residual). Add an effect to refit; the "
           "error history shows every model tried.")

analysis = _cache.require_analysis()
pulse = analysis.pulse
if pulse.settings.route != "cfc":
    st.warning("The model lab compares with the CFC-filtered pulse; switch the Pulse page back to the CFC route.")
    st.stop()

# Page state (own keys): the current model's effects, the fits and diagnoses kept (bounded: crashdash.lab.session
# MAX_FITS, MAX_DIAGNOSES; an evicted fit is refitted on demand) and the history of models tried, per test.
key = _state.analysis_key()
if st.session_state.get("lab_for") != key:
    st.session_state["lab_for"] = key
    st.session_state["lab_effects"] = []
    st.session_state["lab_fits"] = {}
    st.session_state["lab_diagnoses"] = {}
    st.session_state["lab_history"] = []
    st.session_state["lab_entries"] = {}

try:  # the session keeps its fits, diagnoses and history in the page's state
    lab = LabSession(pulse, fits=st.session_state["lab_fits"], diagnoses=st.session_state["lab_diagnoses"],
                     history=st.session_state["lab_history"],
                     entries=st.session_state["lab_entries"])
except CrashDataError as exc:
    st.error(str(exc))
    st.stop()
data = lab.data
effects: list[str] = st.session_state["lab_effects"]
current = model_name(effects)


def _set_model(new_effects: list[str]) -> None:
    st.session_state["lab_effects"] = list(new_effects)


if current not in lab.diagnoses:
    with st.status(f"Diagnosing {current}…", expanded=True) as status:
        bar = st.progress(0.0)

        def _progress(message: str, fraction: float) -> None:
            bar.progress(min(max(fraction, 0.0), 1.0), text=message)

        try:  # candidate fits double as the fits of the models one step further
            lab.diagnose(effects, progress=_progress)
        except CrashDataError as exc:
            status.update(label=str(exc), state="error")
            st.stop()
        status.update(label=f"Diagnosed {current}", state="complete", expanded=False)
diagnosis = lab.diagnose(effects)
lab.visit(effects)
history = lab.history_entries()  # nrmse and parameters of every visit, kept when an old fit was evicted

# ---------------------------------------------------------------------------------------------------------------------
st.markdown(f"**Current model:** `{current}`")
top = st.columns([1, 1, 1, 1, 1.6])  # the verdict ("missing effect") needs the room
top[0].metric("nrmse", f"{diagnosis.baseline.nrmse * 100:.2f} %",
              help="RMS(model − measured)/max|measured| over [contact, measured separation] (as `crashdash fit`)")
top[1].metric("window nrmse", f"{diagnosis.baseline.window_nrmse * 100:.2f} %",
              help="The same error over the lab window: the figure the verdict compares with the noise floor")
top[2].metric("noise floor", f"{diagnosis.noise_floor_nrmse * 100:.2f} %",
              help=f"limit for 'adequate': {diagnosis.threshold_nrmse * 100:.2f} % over the lab window")
top[3].metric("ISO/TS 18571", f"{diagnosis.rating.overall:.3f}", help=diagnosis.rating.grade)
top[4].metric("verdict", diagnosis.verdict.replace("_", " "))
(st.success if diagnosis.adequate else st.warning)(diagnosis.explanation)

b1, b2, _ = st.columns([1, 1, 3])
b1.button("Start from Kelvin", on_click=_set_model, args=([],), disabled=not effects, width="stretch")
if diagnosis.suggested_effect:
    b2.button(f"Add {diagnosis.suggested_effect}", type="primary", on_click=_set_model,
              args=([*effects, diagnosis.suggested_effect],), width="stretch", key="lab_add_suggested")

st.subheader("Evidence")
ev = diagnosis.evidence
st.plotly_chart(lab_figures.lab_fit_figure(data, {current: diagnosis.baseline}), width="stretch", config=_widgets.PLOTLY_CONFIG)
st.plotly_chart(lab_figures.residual_figure(ev), width="stretch", config=_widgets.PLOTLY_CONFIG)
c1, c2 = st.columns(2)
c1.plotly_chart(lab_figures.residual_against_figure(ev.measured_crush_m, ev.residual_mps2, x_title="measured crush [m]",
                                                    title="Residual against crush"), width="stretch", config=_widgets.PLOTLY_CONFIG)
c2.plotly_chart(lab_figures.residual_against_figure(ev.measured_velocity_mps, ev.residual_mps2,
                                                    x_title="measured velocity [m/s]",
                                                    title="Residual against velocity"), width="stretch", config=_widgets.PLOTLY_CONFIG)
st.plotly_chart(lab_figures.force_deflection_lab_figure(ev, model_label=current), width="stretch", config=_widgets.PLOTLY_CONFIG)
# channels the model was not fitted to: the barrier's load cells, the engine accelerometer (second_mass only)
for check in (barrier_check(data, diagnosis.baseline), engine_check(data, diagnosis.baseline)):
    if check is not None:
        st.plotly_chart(lab_figures.second_measurement_figure(check, model_label=current), width="stretch",
                        config=_widgets.PLOTLY_CONFIG)
if data.engine_accel_mps2 is not None and "second_mass" not in effects:
    st.caption(f"The test has an engine channel ({data.engine_channel}): add second_mass to check the model's engine "
               "against it.")

st.subheader("Candidate effects")
if diagnosis.candidates:
    st.plotly_chart(lab_figures.candidates_figure(diagnosis.candidates), width="stretch", config=_widgets.PLOTLY_CONFIG)
    for cand in diagnosis.candidates:
        row = st.columns([3, 1, 1, 1, 1])
        row[0].markdown(f"**{EFFECTS[cand.effect].title}** (`{cand.effect}`) — {cand.explanation}")
        row[1].metric("nrmse", f"{cand.nrmse * 100:.2f} %")
        row[2].metric("explains", f"{max(cand.improvement, 0.0) * 100:.1f} %")
        row[3].metric("ΔBIC", f"{cand.delta_bic:+.1f}", help="< 0: pays for its extra parameters")
        row[4].button("Add", key=f"lab_add_{cand.effect}", on_click=_set_model, args=([*effects, cand.effect],),
                      width="stretch")
else:
    st.info("Every effect of the library is in the model.")

if effects:
    st.markdown("**Effects in the model** (remove one to refit without it):")
    cols = st.columns(len(effects))
    for col, name in zip(cols, effects, strict=True):
        col.button(f"Remove {name}", key=f"lab_remove_{name}", on_click=_set_model,
                   args=([e for e in effects if e != name],), width="stretch")

st.subheader("Error history")
st.plotly_chart(lab_figures.error_history_figure([h.model for h in history], [h.nrmse for h in history],
                                                 floor=diagnosis.noise_floor_nrmse), width="stretch", config=_widgets.PLOTLY_CONFIG)
rows = [{"step": step, "model": h.model, "nrmse [%]": round(h.nrmse * 100, 3),
         **{p: f"{v:.4g}" for p, v in h.parameters.items()}} for step, h in enumerate(history, start=1)]
st.dataframe(pd.DataFrame(rows).fillna("—"), hide_index=True, width="stretch")  # "—": not in that model


@st.fragment
def what_if() -> None:
    st.subheader("What-if")
    st.caption("Run the current model at another impact speed or test mass: the pulse the test would have given.")
    w1, w2 = st.columns(2)
    # the same limits as the sidebar, so the test's own speed and mass are always a valid start
    v_kmh = w1.number_input("Impact speed [km/h]", min_value=_state.V0_RANGE_KMH[0], max_value=_state.V0_RANGE_KMH[1],
                            value=_widgets.clip(round(data.v0_mps * KMH_PER_MPS, 1), _state.V0_RANGE_KMH), step=1.0,
                            key="lab_whatif_kmh")
    mass = w2.number_input("Test mass [kg]", min_value=_state.MASS_RANGE_KG[0], max_value=_state.MASS_RANGE_KG[1],
                           value=_widgets.clip(data.mass_kg, _state.MASS_RANGE_KG), step=10.0, key="lab_whatif_mass")
    try:
        pred = lab.predict(effects, v0_mps=v_kmh / KMH_PER_MPS, mass_kg=mass,
                           slack_m=float(st.session_state.get("slack_m", 0.3)),
                           restraint_hz=float(st.session_state.get("restraint_hz", 7.0)))
    except CrashDataError as exc:
        st.error(str(exc))
        return
    m = st.columns(6)
    m[0].metric("C", _widgets.fmt(pred.max_crush_m, "m"))
    m[1].metric("t_m", _widgets.fmt(None if pred.time_of_max_crush_s is None else pred.time_of_max_crush_s * 1e3, "ms"))
    m[2].metric("COR", _widgets.fmt(pred.restitution))
    m[3].metric("ESW", _widgets.fmt(None if pred.esw_mps2 is None else pred.esw_mps2 / G_MPS2, "g"))
    m[4].metric("occupant a0", _widgets.fmt(None if pred.occupant is None else pred.occupant.a0_g, "g"))
    m[5].metric("measured C", _widgets.fmt(data.max_crush_m, "m"))
    st.plotly_chart(lab_figures.what_if_figure(data, pred), width="stretch", config=_widgets.PLOTLY_CONFIG)


what_if()
