"""Physical constants and unit conversions (SI inside crashdash)."""

from __future__ import annotations

G_MPS2: float = 9.80665
"""Standard gravity [m/s²]."""

KMH_PER_MPS: float = 3.6
"""km/h in one m/s."""
