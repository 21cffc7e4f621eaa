"""How long the suite's soaks run: bounded by default, longer with ROBOCUE_SOAK_SECONDS."""

from __future__ import annotations

import math
import os


def soak_seconds(bounded: float) -> float:
    """The soak's length [s]: ``bounded``, or ROBOCUE_SOAK_SECONDS where that is longer (a
    positive number of seconds; anything else is an error, not a silent default)."""
    text = os.environ.get("ROBOCUE_SOAK_SECONDS")
    if text is None:
        return bounded
    try:
        seconds = float(text)
    except ValueError:
        raise ValueError(f"ROBOCUE_SOAK_SECONDS={text!r} is not a number of seconds") from None
    if not math.isfinite(seconds) or seconds <= 0:
        raise ValueError(f"ROBOCUE_SOAK_SECONDS={text!r} is not a positive number of seconds")
    return max(seconds, bounded)
