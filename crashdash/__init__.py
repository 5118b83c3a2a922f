"""crashdash: a crash-test workbench.

Readers for crash-test files, SAE J211-1 CFC filtering, integration to velocity and crush, the pulse metrics of
Pawlus et al., lumped-parameter vehicle models (Kelvin, Maxwell and richer ones), occupant severity and reports.
SI units throughout. Never imports Streamlit.
"""

from crashdash.errors import CrashDataError

__version__ = "0.1.0"

__all__ = ["CrashDataError", "__version__"]
