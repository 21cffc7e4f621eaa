"""The progress bar draws only where asked, with its fraction, rate and note, and clears its
line when done."""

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
    drawn = stream.getvalue()
    assert "flight  50.0%|" in drawn and "5/10 s" in drawn and "cruise" in drawn
    bar.update(20.0)  # past the total: all of it
    assert "100.0%|" in stream.getvalue() and "10/10 s" in stream.getvalue()
    bar.close()
    drawn = stream.getvalue()
    assert drawn.endswith("\r") and drawn.rsplit("\r", 2)[-2].strip() == ""  # the line blanked
