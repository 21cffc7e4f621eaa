"""Joint commands in their publishers' numbering: which command is late (or a duplicate),
how many were lost before one, and the numbers of the publishers heard from most recently."""

from __future__ import annotations

SEQ_RESTART = 1000
"""A command numbered this far below the newest one taken from its publisher is not late:
the publisher started its numbering again."""
SOURCES = 16
"""Publishers whose numbering is remembered: a late command from one of them is recognised
even after the stream has switched to another, or stopped."""


class PublisherNumbers:
    """The newest command number taken from each of the SOURCES publishers heard from most
    recently (0 is no number: a publisher that does not number its commands)."""

    def __init__(self) -> None:
        self._seqs: dict[str, int] = {}

    def last(self, source: str) -> int | None:
        """The newest number taken from ``source`` (None if none is remembered)."""
        return self._seqs.get(source)

    def is_late(self, source: str, seq: int) -> bool:
        """Whether command ``seq`` of ``source`` is at or below its newest taken, and not so
        far below that the publisher must have started its numbering again."""
        last = self._seqs.get(source)
        return bool(seq and last and seq <= last and last - seq < SEQ_RESTART)

    def take(self, source: str, seq: int) -> None:
        """Remembers ``seq`` as the newest of ``source``, which becomes the most recent."""
        self._seqs.pop(source, None)
        self._seqs[source] = seq
        if len(self._seqs) > SOURCES:
            del self._seqs[next(iter(self._seqs))]  # the publisher heard from longest ago

    def refused(self, source: str, seq: int) -> None:
        """Command ``seq`` was refused: its number is taken unless an older one."""
        last = self._seqs.get(source)
        if seq and (last is None or seq > last):
            self.take(source, seq)
