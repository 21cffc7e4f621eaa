"""Every JSBSim property name robocue reads or writes, in one place.

JSBSim silently creates any property that is written, so a typo here would turn a control
into a no-op. ``tests/aircraft/test_properties.py`` loads every supported aircraft and checks
that each name below exists in it (per-engine names for each of its engines; flap and gear
names only where the aircraft has them).
"""

from __future__ import annotations

# --- read every frame (JSBSim units: ft, ft/s, ft/s², deg where named) -------------------
SIM_TIME = "simulation/sim-time-sec"
A_PILOT_X = "accelerations/a-pilot-x-ft_sec2"
A_PILOT_Y = "accelerations/a-pilot-y-ft_sec2"
A_PILOT_Z = "accelerations/a-pilot-z-ft_sec2"
P = "velocities/p-rad_sec"
Q = "velocities/q-rad_sec"
R = "velocities/r-rad_sec"
PDOT = "accelerations/pdot-rad_sec2"
QDOT = "accelerations/qdot-rad_sec2"
RDOT = "accelerations/rdot-rad_sec2"
PHI = "attitude/phi-rad"
THETA = "attitude/theta-rad"
PSI = "attitude/psi-rad"
LAT = "position/lat-geod-rad"
LON = "position/long-gc-rad"
ALT_MSL = "position/h-sl-ft"
ALT_AGL = "position/h-agl-ft"
CLIMB_RATE = "velocities/h-dot-fps"
VC = "velocities/vc-fps"
VG = "velocities/vg-fps"
MACH = "velocities/mach"
NZ = "accelerations/Nz"
WOW = "gear/wow"

SAMPLE_PROPERTIES: tuple[str, ...] = (
    SIM_TIME, A_PILOT_X, A_PILOT_Y, A_PILOT_Z, P, Q, R, PDOT, QDOT, RDOT, PHI, THETA, PSI,
    LAT, LON, ALT_MSL, ALT_AGL, CLIMB_RATE, VC, VG, MACH, NZ, WOW,
)

# --- written every frame: controls (normalised) --------------------------------------------
ELEVATOR_CMD = "fcs/elevator-cmd-norm"  # + nose down
AILERON_CMD = "fcs/aileron-cmd-norm"  # + roll right
RUDDER_CMD = "fcs/rudder-cmd-norm"  # + yaw left
STEER_CMD = "fcs/steer-cmd-norm"  # + turn right
BRAKE_LEFT = "fcs/left-brake-cmd-norm"
BRAKE_RIGHT = "fcs/right-brake-cmd-norm"
BRAKE_CENTER = "fcs/center-brake-cmd-norm"
FLAP_CMD = "fcs/flap-cmd-norm"  # 0 up ... 1 full
GEAR_CMD = "gear/gear-cmd-norm"  # 0 up, 1 down

CONTROL_PROPERTIES: tuple[str, ...] = (
    ELEVATOR_CMD, AILERON_CMD, RUDDER_CMD, STEER_CMD, BRAKE_LEFT, BRAKE_RIGHT, BRAKE_CENTER,
)

# --- per engine (format with the engine index) ---------------------------------------------
THROTTLE_CMD = "fcs/throttle-cmd-norm[{i}]"
MIXTURE_CMD = "fcs/mixture-cmd-norm[{i}]"
ENGINE_SET_RUNNING = "propulsion/engine[{i}]/set-running"
ENGINE_THRUST = "propulsion/engine[{i}]/thrust-lbs"

PER_ENGINE_PROPERTIES: tuple[str, ...] = (THROTTLE_CMD, MIXTURE_CMD, ENGINE_SET_RUNNING, ENGINE_THRUST)

# --- engine start (piston engines need magnetos and starter) --------------------------------
ALL_ENGINES_RUNNING = "propulsion/set-running"  # write -1 to start every engine
MAGNETOS = "propulsion/magneto_cmd"
STARTER = "propulsion/starter_cmd"

PISTON_START_PROPERTIES: tuple[str, ...] = (MAGNETOS, STARTER)

# --- initial conditions (JSBSim units) ------------------------------------------------------
IC_LAT = "ic/lat-geod-deg"
IC_LON = "ic/long-gc-deg"
IC_TERRAIN = "ic/terrain-elevation-ft"
IC_AGL = "ic/h-agl-ft"
IC_PSI = "ic/psi-true-deg"
IC_PHI = "ic/phi-deg"
IC_GAMMA = "ic/gamma-deg"
IC_VC = "ic/vc-kts"

# Order matters: position, terrain and altitude, heading, airspeed last (writing the
# position after the airspeed changes the airspeed).
IC_PROPERTIES: tuple[str, ...] = (IC_LAT, IC_LON, IC_TERRAIN, IC_AGL, IC_PSI, IC_PHI, IC_GAMMA, IC_VC)



def engine_properties(engines: int) -> tuple[str, ...]:
    """Per-engine property names for engines 0 .. engines-1."""
    return tuple(name.format(i=i) for i in range(engines) for name in PER_ENGINE_PROPERTIES)
