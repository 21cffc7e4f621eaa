"""The JSBSim flight model: 120 Hz integration, two steps per 60 Hz frame.

JSBSim is used through its Python bindings with everything it writes on its own turned off
(console banner, the CSV files and UDP sockets some shipped aircraft declare). Its failures
are translated into the exceptions of :mod:`aircraft.errors`.
"""

from __future__ import annotations

import math
import os
import shutil
import tempfile
from contextlib import contextmanager
from typing import Iterator

from aircraft import properties as prop
from aircraft.catalog import AircraftProfile, aircraft_profile
from aircraft.errors import FlightDiverged, InitialConditionError, TrimFailure
from aircraft.flight_model import (
    FRAME_DT,
    Controls,
    EngineFailure,
    FlightModel,
    InitialCondition,
)
from aircraft.phase import PhaseClassifier
from aircraft.sample import AircraftSample
from aircraft.units import FT, KT

STEPS_PER_FRAME = 2
"""JSBSim integration steps per frame: 120 Hz."""

_TRIM_FULL = 1
_TRIM_GROUND = 2


@contextmanager
def _quiet_stdout() -> Iterator[None]:
    """Silences what the C++ core prints on file descriptors 1 and 2 while loading."""
    saved = [os.dup(1), os.dup(2)]
    with open(os.devnull, "wb") as null:
        try:
            os.dup2(null.fileno(), 1)
            os.dup2(null.fileno(), 2)
            yield
        finally:
            os.dup2(saved[0], 1)
            os.dup2(saved[1], 2)
            for fd in saved:
                os.close(fd)


def _new_fdm(model: str, scratch: str):
    """A fresh FGFDMExec with ``model`` loaded and its own outputs disabled.

    Disabling stops the outputs an aircraft declares from writing or sending anything, but
    JSBSim still creates their files (with a header) at ``run_ic``: the output path points
    at ``scratch``, a private directory removed with the model, so nothing lands in the
    user's working directory.
    """
    import jsbsim  # imported here so that the mock model works without JSBSim

    jsbsim.FGJSBBase().debug_lvl = 0
    with _quiet_stdout():
        fdm = jsbsim.FGFDMExec(None)
        fdm.set_debug_level(0)
        fdm.set_output_path(scratch)
        loaded = fdm.load_model(model)
        fdm.disable_output()
    if not loaded:
        raise InitialConditionError(f"JSBSim could not load aircraft model '{model}'")
    return fdm


class JSBSimFlightModel(FlightModel):
    """A supported aircraft flown by JSBSim.

    aircraft: name of a supported aircraft (see :func:`aircraft.catalog.supported_aircraft`).
    """

    def __init__(self, aircraft: str):
        self.profile: AircraftProfile = aircraft_profile(aircraft)
        self.scratch = tempfile.mkdtemp(prefix="robocue-jsbsim-")
        try:
            self._fdm = _new_fdm(self.profile.jsbsim_model, self.scratch)
        except BaseException:
            shutil.rmtree(self.scratch, ignore_errors=True)
            raise
        self._fdm.set_dt(FRAME_DT / STEPS_PER_FRAME)
        self._phase = PhaseClassifier(FRAME_DT)
        self._failed: set[int] = set()
        self._t0 = 0.0
        self._trim = Controls(throttle=(0.0,) * self.engines)

    @property
    def engines(self) -> int:
        return self.profile.engines

    def property_exists(self, name: str) -> bool:
        """True when the loaded model has property ``name`` (used by the tests)."""
        return bool(self._fdm.get_property_manager().hasNode(name))

    def start(self, initial: InitialCondition) -> AircraftSample:
        if not initial.ground and initial.airspeed <= 0.0:
            raise InitialConditionError("an airborne start needs a positive airspeed")
        if not initial.ground and initial.alt_agl <= 0.0:
            raise InitialConditionError("an airborne start needs a height above the terrain")
        fdm = self._fdm
        fdm[prop.IC_LAT] = math.degrees(initial.lat)
        fdm[prop.IC_LON] = math.degrees(initial.lon)
        fdm[prop.IC_TERRAIN] = initial.terrain_msl / FT
        fdm[prop.IC_AGL] = 0.0 if initial.ground else initial.alt_agl / FT
        fdm[prop.IC_PSI] = math.degrees(initial.heading)
        fdm[prop.IC_PHI] = 0.0
        fdm[prop.IC_GAMMA] = 0.0 if initial.ground else math.degrees(initial.climb_angle)
        fdm[prop.IC_VC] = 0.0 if initial.ground else initial.airspeed / KT
        if self.profile.has_flaps:
            fdm[prop.FLAP_CMD] = initial.flaps
        if self.profile.retractable_gear:
            fdm[prop.GEAR_CMD] = 1.0 if initial.gear_down else 0.0
        with _quiet_stdout():
            if not fdm.run_ic():
                raise InitialConditionError("JSBSim rejected the initial condition")
        if initial.engines_running:
            self._start_engines()
        for i in range(self.engines):
            fdm[prop.MIXTURE_CMD.format(i=i)] = 1.0
        self._trim_at(initial)
        self._t0 = fdm[prop.SIM_TIME]
        self._phase.reset(airborne=not initial.ground, climb_rate=fdm[prop.CLIMB_RATE] * FT)
        self._trim = Controls(
            elevator=_clip(fdm[prop.ELEVATOR_CMD]),
            aileron=_clip(fdm[prop.AILERON_CMD]),
            rudder=_clip(fdm[prop.RUDDER_CMD]),
            throttle=tuple(_clip(fdm[prop.THROTTLE_CMD.format(i=i)], 0.0)
                           for i in range(self.engines)),
            flaps=initial.flaps,
            gear_down=initial.gear_down,
        )
        return self._sample()

    def _start_engines(self) -> None:
        fdm = self._fdm
        if self.profile.piston:
            fdm[prop.MAGNETOS] = 3
            fdm[prop.STARTER] = 1
        fdm[prop.ALL_ENGINES_RUNNING] = -1

    def _trim_at(self, initial: InitialCondition) -> None:
        import jsbsim

        fdm = self._fdm
        mode = _TRIM_GROUND if initial.ground else _TRIM_FULL
        if not initial.ground:
            for i in range(self.engines):
                fdm[prop.THROTTLE_CMD.format(i=i)] = 0.5
        try:
            with _quiet_stdout():
                fdm.do_trim(mode)
        except jsbsim.TrimFailureError:
            what = "on the ground" if initial.ground else (
                f"at {initial.airspeed / KT:.0f} kt, {initial.alt_agl / FT:.0f} ft AGL")
            raise TrimFailure(f"{self.profile.name} cannot be trimmed {what}") from None
        except RuntimeError as exc:
            raise TrimFailure(f"{self.profile.name}: trim failed: {exc}") from None

    def trim_controls(self) -> Controls:
        return self._trim

    def step(self, controls: Controls) -> AircraftSample:
        fdm = self._fdm
        fdm[prop.ELEVATOR_CMD] = controls.elevator
        fdm[prop.AILERON_CMD] = controls.aileron
        fdm[prop.RUDDER_CMD] = controls.rudder
        fdm[prop.STEER_CMD] = controls.steer
        fdm[prop.BRAKE_LEFT] = controls.brakes
        fdm[prop.BRAKE_RIGHT] = controls.brakes
        fdm[prop.BRAKE_CENTER] = controls.brakes
        for i, throttle in enumerate(controls.throttle[: self.engines]):
            fdm[prop.THROTTLE_CMD.format(i=i)] = 0.0 if i in self._failed else throttle
        if self.profile.has_flaps:
            fdm[prop.FLAP_CMD] = controls.flaps
        if self.profile.retractable_gear:
            fdm[prop.GEAR_CMD] = 1.0 if controls.gear_down else 0.0
        import jsbsim

        try:
            for _ in range(STEPS_PER_FRAME):
                fdm.run()
        except jsbsim.BaseError as exc:
            raise FlightDiverged(fdm[prop.SIM_TIME] - self._t0, "jsbsim", math.nan,
                                 f"JSBSim failed: {exc}") from None
        return self._sample()

    def fail_engine(self, failure: EngineFailure) -> None:
        if not 0 <= failure.index < self.engines:
            raise InitialConditionError(
                f"{self.profile.name} has no engine {failure.index} (engines 0..{self.engines - 1})")
        # Stopping the engine alone is not enough: a piston engine with its magnetos on and
        # fuel flowing restarts itself. Cutting its fuel (mixture) keeps it stopped.
        self._failed.add(failure.index)
        self._fdm[prop.MIXTURE_CMD.format(i=failure.index)] = 0.0
        self._fdm[prop.THROTTLE_CMD.format(i=failure.index)] = 0.0
        self._fdm[prop.ENGINE_SET_RUNNING.format(i=failure.index)] = 0

    def read(self, name: str) -> float:
        """Raw value of a JSBSim property (guidance uses sideslip and angle of attack)."""
        return self._fdm[name]

    def _sample(self) -> AircraftSample:
        fdm = self._fdm
        ft = FT
        wow = fdm[prop.WOW] > 0.5
        alt_agl = fdm[prop.ALT_AGL] * ft
        airspeed = fdm[prop.VC] * ft
        climb_rate = fdm[prop.CLIMB_RATE] * ft
        return AircraftSample(
            t=fdm[prop.SIM_TIME] - self._t0,
            fx=fdm[prop.A_PILOT_X] * ft,
            fy=fdm[prop.A_PILOT_Y] * ft,
            fz=fdm[prop.A_PILOT_Z] * ft,
            p=fdm[prop.P],
            q=fdm[prop.Q],
            r=fdm[prop.R],
            pdot=fdm[prop.PDOT],
            qdot=fdm[prop.QDOT],
            rdot=fdm[prop.RDOT],
            phi=fdm[prop.PHI],
            theta=fdm[prop.THETA],
            psi=fdm[prop.PSI],
            lat=fdm[prop.LAT],
            lon=fdm[prop.LON],
            alt_msl=fdm[prop.ALT_MSL] * ft,
            alt_agl=alt_agl,
            climb_rate=climb_rate,
            airspeed=airspeed,
            groundspeed=fdm[prop.VG] * ft,
            mach=fdm[prop.MACH],
            nz=fdm[prop.NZ],
            wow=wow,
            phase=self._phase.classify(wow, alt_agl, airspeed, climb_rate),
        )

    def close(self) -> None:
        self._fdm = None
        shutil.rmtree(self.scratch, ignore_errors=True)


def _clip(value: float, lo: float = -1.0, hi: float = 1.0) -> float:
    return min(hi, max(lo, float(value)))
