"""The progress bar draws only where asked and clears its line when done."""

import io

from pipeline.cli.progress import ProgressBar


class Terminal(io.StringIO):
    def isatty(self):
        return True


def test_silent_when_not_a_terminal():
    stream = io.StringIO()
    bar = ProgressBar(10.0, "flight", stream=stream)
    bar.update(5.0, "cruise")
    bar.close()
    assert stream.getvalue() == ""


def test_draws_fraction_and_note_on_a_terminal():
    stream = Terminal()
    bar = ProgressBar(10.0, "flight", stream=stream, hz=1e9)
    bar.update(5.0, "cruise")
    assert "[###############---------------]  50.0%  cruise" in stream.getvalue()
    bar.update(20.0)
    assert "100.0%" in stream.getvalue()
    bar.close()
    assert stream.getvalue().endswith("\r\033[K")
