"""``robocue live``: a pilot-in-the-loop flight in real time, the pilot's control sources, the
scripted pilot the tests fly with, and the live flight's recording."""
