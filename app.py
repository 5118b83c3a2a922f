"""crashdash web app: ``streamlit run app.py``.

Routes with ``st.navigation`` to one thin file per page in ``pages/`` and draws the shared sidebar (active test,
test mass, impact speed, CFC class). Pages only read widgets, call ``crashdash`` and draw ``crashdash.figures``
figures. The shared plumbing (none a page; each imports only the ones before it): ``pages/_state.py`` (every
session-state key and its default, widget binding, the settings the widgets give), ``pages/_memcache.py`` (the
memory-bounded cache), ``pages/_text.py`` (escaping of file- and user-supplied text), ``pages/_shelf.py`` (the shelf of
loaded tests and the active one: reading, loading, switching, analyses) and ``pages/_widgets.py`` (the sidebar, the
one Plotly config, shared metric rows, number formatting); ``pages/_cache.py`` only re-exports the old names.

The folder is ``pages/``. Streamlit still has a legacy (v1) path for a ``pages/`` folder beside the entry script: on a
process's first run (and on every ``AppTest`` run) it wraps this script in a navigation of every ``pages/*.py`` file,
each under the URL path of its file stem, and runs a requested page *without* this script (no sidebar, no state
defaults) when that URL path matches. Our URL paths therefore never equal a page file's stem (``kelvin`` is served
by ``pages/kelvin_model.py``); then the legacy path falls through to this script, whose ``st.navigation`` takes
over. ``tests/test_app.py::test_no_url_path_is_a_page_file_stem`` guards the rule.

Session-state keys (defaults in ``pages/_state.py: STATE_DEFAULTS``). Widgets bind to them with ``_state.bind(name)``
(widget key ``"w:" + name``), so a value survives page switches and fragment reruns:

=================  ============================================================================================
``test``           the active test: ``{"kind": "sample"|"upload"|"folder", "id", "label", "files", "path"}``;
                   ``files`` holds the uploaded bytes (name → bytes; ``None`` after the session disconnected: the
                   bytes are then in the bounded cache and the next read takes them back), ``id`` is their SHA-256
                   (the cache key and the shelf key); a ``"folder"`` test (server data folder) also has ``entry``,
                   its name in the folder, resolved inside the folder on every read; ``label`` is a file name,
                   never a server path
``shelf``          the loaded tests, id → ``{"test", "state"}`` (at most ``_shelf.SHELF_LIMIT``); ``state`` holds a
                   test's own settings (``_state.PER_TEST_KEYS``: the keys below from ``channel`` to
                   ``severity_protocol``) while another test is active
``load_error``     the last upload/read error (one line), shown on Test data; ``None`` when the last one worked
``uploader_n``     the Test data uploader's key is ``uploader:<n>``: a fresh, empty uploader after each upload (the
                   files it held are released; the shelf keeps the test)
``channel``        channel shown as in the file (Test data); reset to the file's default channel on a new test
``time_unit``      ``"auto"`` or the time unit to assume when the file does not say (Test data)
``accel_unit``     ``"auto"`` or the acceleration unit to assume when the file does not say (Test data)
``mass_kg``        test mass [kg] (sidebar; prefilled from the file; ``None`` until given when the file lacks it)
``v0_kmh``         impact speed [km/h] (sidebar, typed in the unit ``v0_unit``: ``"km/h"`` or ``"m/s"``; prefilled
                   from the file; ``None`` until given); crashdash gets v0 in m/s
``cfc``            CFC class ``"60" | "180" | "600" | "1000" | "none"`` (sidebar)
``remove_offset``  subtract the pre-contact mean (Pulse)
``time_zero``      where contact (t = 0) comes from: ``"auto"`` (the file's definition, else detected), ``"file"``,
                   ``"detect"`` (Test data)
``pulse_channels`` the channels whose mean is the vehicle pulse (Test data); ``None``: crashdash's choice (the
                   left/right rear-seat or sill mean, else the default channel); reset on a new test
``manual_contact`` use ``contact_time_ms`` instead (Test data); ``contact_time_ms`` [ms] in the file's time base
``sign``           ``"auto" | "sae" | "decel_positive"`` (Test data)
``route``          ``"cfc" | "gaussian"`` (Pulse); ``n_gaussians`` for the Gaussian route
``slack_m``        occupant slack δ [m]; ``restraint_hz`` restraint natural frequency [Hz] (Occupant)
``allowable_a0_g`` allowable occupant deceleration for the Fig. 8 contour [g]; ``t_star_method``,
                   ``surface_kind`` (Occupant)
``kelvin_zeta``    Kelvin slider ζ [-]; ``kelvin_f_hz`` slider f [Hz]; ``kelvin_for`` the test and channel they
                   were seeded for (a new test or channel re-seeds them from method 1)
``maxwell_zeta``   Maxwell slider ζ [-]; ``maxwell_f_hz`` [Hz]; ``maxwell_shift_ms`` model contact shift [ms];
                   ``maxwell_for`` as above
``kelvin_live``    the live chart elements' own keys (``kelvin_live``, ``maxwell_live`` and their ``_settled``
                   listeners, ``pages/_live_chart.py``): the browser's latest setting; the values themselves live in
                   the slider keys above
``lab_for``        Model lab: the analysis key its state belongs to (a new analysis clears the rest); ``lab_effects``
                   the current model's effects, ``lab_fits`` every model fitted (name → fit), ``lab_diagnoses``
                   (model name → diagnosis), ``lab_history`` the models in the order tried, ``lab_entries`` each
                   visited model's nrmse and parameters (kept when its fit is evicted; bounds in
                   ``crashdash.lab.session``)
Severity           ``severity_protocol``: whose limits and verdicts the criteria carry (a
                   ``crashdash.severity.protocols`` key); the Report reads it too
=================  ============================================================================================
"""

from __future__ import annotations

import streamlit as st

from pages import _shelf, _state, _widgets

st.set_page_config(page_title="crashdash", page_icon=":material/car_crash:", layout="wide")

# The navigation list: one line per page (add new pages here).
PAGES = [
    st.Page("pages/test_data.py", title="Test data", icon=":material/upload_file:", url_path="test-data",
            default=True),
    st.Page("pages/crash_pulse.py", title="Pulse", icon=":material/show_chart:", url_path="pulse"),
    st.Page("pages/kelvin_model.py", title="Kelvin model", icon=":material/tune:", url_path="kelvin"),
    st.Page("pages/maxwell_model.py", title="Maxwell model", icon=":material/compare_arrows:", url_path="maxwell"),
    st.Page("pages/occupant_model.py", title="Occupant", icon=":material/airline_seat_recline_normal:",
            url_path="occupant"),
    st.Page("pages/severity_page.py", title="Severity", icon=":material/health_and_safety:", url_path="severity"),
    st.Page("pages/html_report.py", title="Report", icon=":material/description:", url_path="report"),
    st.Page("pages/compare_tests.py", title="Compare tests", icon=":material/stacked_line_chart:", url_path="compare"),
    st.Page("pages/model_lab.py", title="Model lab", icon=":material/science:", url_path="model-lab"),
]

_state.init_state()
_shelf.hold_session_uploads()  # a disconnect moves this session's upload bytes into the bounded cache
_shelf.load_first_sample()
page = st.navigation(PAGES)
_widgets.sidebar()
page.run()
