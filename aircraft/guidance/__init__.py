"""Guidance phases: what the autopilot flies, phase after phase, during a scenario.

A scenario is a list of phases; each phase turns the current sample into the controls of the
next frame and says when it is finished.

- :class:`TakeoffPhase`: roll on the centre line, rotate, climb out at a set speed.
- :class:`LegsPhase`: fly a path through waypoints, heights interpolated along each leg.
- :class:`ApproachPhase`: centre line and glide path to an aim point, flare, touchdown.
- :class:`RolloutPhase`: brakes and centre line until the aircraft stops.
- :class:`TimedPhase`: timed targets (pitch, load factor, bank, heading, speed, open-loop
  control inputs, configuration changes) for a set duration.
"""

from aircraft.guidance.approach import ApproachPhase
from aircraft.guidance.base import GuidanceContext, Phase, Slew
from aircraft.guidance.legs import LegsPhase, Waypoint
from aircraft.guidance.rollout import RolloutPhase
from aircraft.guidance.sequencer import Guidance
from aircraft.guidance.takeoff import TakeoffPhase
from aircraft.guidance.timed import TimedPhase

__all__ = ["ApproachPhase", "Guidance", "GuidanceContext", "LegsPhase", "Phase", "RolloutPhase",
           "Slew", "TakeoffPhase", "TimedPhase", "Waypoint"]
