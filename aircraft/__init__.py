"""The aircraft side of robocue: flight models, scenarios, guidance and recording.

Everything here speaks SI units (m, s, rad, m/s², rad/s). The public value type is
:class:`aircraft.sample.AircraftSample`, one per 60 Hz frame.
"""
