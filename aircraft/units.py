"""Physical constants and the unit conversions robocue needs at its edges (SI inside)."""

from __future__ import annotations

G0 = 9.80665
"""Standard gravity [m/s²]."""
FT = 0.3048
"""Metres per foot."""
KT = 1852.0 / 3600.0
"""Metres per second per knot."""
