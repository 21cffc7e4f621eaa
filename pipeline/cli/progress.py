"""A one-line progress bar on standard error for long offline work (tqdm's: rate, elapsed
and remaining time), drawn only when standard error is a terminal (or when forced), so that
a script capturing the output gets no control characters, and cleared when done."""

from __future__ import annotations

import sys
from typing import TextIO

from tqdm import tqdm


class ProgressBar:
    """Progress toward ``total`` units (for a flight: simulated seconds, ``unit`` "s").

    label: shown before the bar. stream: where to draw (stderr). enabled: None to draw only
    on a terminal. hz: redraws per second at most.
    """

    def __init__(self, total: float, label: str, stream: TextIO | None = None,
                 enabled: bool | None = None, hz: float = 8.0, unit: str = "s"):
        stream = stream or sys.stderr
        self.total = max(total, 1e-9)
        self.enabled = stream.isatty() if enabled is None else enabled
        self._bar = tqdm(total=self.total, desc=label, file=stream, disable=not self.enabled,
                         mininterval=1.0 / hz, leave=False, unit=unit, dynamic_ncols=True,
                         bar_format="{desc} {percentage:5.1f}%|{bar:30}| {n:.0f}/{total:.0f} {unit} "
                                    "[{elapsed}<{remaining}, {rate_fmt}] {postfix}")

    def update(self, done: float, note: str = "") -> None:
        """Progress is now ``done`` units (past ``total`` counts as all), ``note`` beside it."""
        if not self.enabled:
            return
        done = min(max(done, 0.0), self.total)
        self._bar.set_postfix_str(note, refresh=False)
        self._bar.update(done - self._bar.n)

    def close(self) -> None:
        self._bar.close()
