"""The one source of joint commands the bridge follows.

The first source heard is followed. Another is refused while the followed one streams; once
the followed one has been silent beyond the watchdog (the bridge has stopped the robot, or
is stopping it), the next source heard takes over: a hand-over, said as an event. Each
source refused is said once.
"""

from __future__ import annotations


class CommandSource:
    """The source followed under a ``watchdog`` [s]."""

    def __init__(self, watchdog: float):
        self.watchdog = watchdog
        self.followed: str | None = None
        """The source followed (None before the first command)."""
        self.refused = 0
        """Commands refused as from a second source."""
        self._said: set[str] = set()

    def admits(self, source: str, silence: float) -> tuple[bool, str | None]:
        """Whether a command of ``source`` is taken, the followed one having been silent for
        ``silence`` [s]; and the event to record (None for none)."""
        if self.followed is None or source == self.followed or silence > self.watchdog:
            event = None
            if self.followed is not None and source != self.followed:
                event = (f"commands handed over from {self.followed} to {source or '?'} "
                         "after its silence")
            self.followed = source
            return True, event
        self.refused += 1
        if source in self._said:
            return False, None
        self._said.add(source)
        return False, (f"refused joint commands from a second source {source or '?'} while "
                       f"following {self.followed or '?'}")
