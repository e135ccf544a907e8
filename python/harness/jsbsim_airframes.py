"""The JSBSim airframes of `jsbsim_loop.py` and the small controllers the harness flies them
with where JSBSim has no autopilot for them.

- `c172`: the Cessna 172 (`c172x`) on JSBSim's own heading and altitude hold.
- `FixedWingPilot`: a PID heading, altitude and airspeed hold for an aeroplane without one
  (the T-6 Texan II `t6texan2`, the J-3 Cub `J3Cub`): the bank it asks for is the coordinated
  bank of the commanded heading rate plus a proportional term on the heading error,
  `atan(V (rate + K_psi e_psi) / g)`, clipped to its bank limit, flown by an inner bank loop on
  the ailerons (bank error and roll-rate damping); the elevator holds a pitch that holds the
  altitude (altitude and vertical-speed feedback, an integrator, and the load factor of the
  bank); the throttle holds the true airspeed (PI).
- `MultirotorPilot`: a velocity controller for the F450 quadcopter. Its `FlightControl.xml`
  takes the pilot's roll, pitch and yaw inputs as body-rate demands (0.75 rad/s at full
  deflection; its attitude loop is commented out) into a rate loop of its own, engaged by
  `fcs/ScasEngage`, and the throttle straight into all four motors. The pilot here closes
  the rest: a horizontal velocity error (PI) asks for an acceleration, i.e. a pitch and a roll
  (35 degrees at most), flown by an attitude loop on those rate inputs; the heading is held by
  the yaw input, the altitude by the throttle (PID, divided by the tilt's cosine).

The pilots run at JSBSim's own rate (120 Hz) between the DMS's cycles.
"""

from __future__ import annotations

import contextlib
import math
import os
import sys
import tempfile
from typing import List, Tuple

import jsbsim

FT = 0.3048
KT = 1852.0 / 3600.0
G = 9.80665
R_EARTH_M = 6371000.0
LAT0, LON0 = 47.0, 8.0


def clip(x: float, lo: float, hi: float) -> float:
    return max(lo, min(hi, x))


def wrap(a: float) -> float:
    """An angle in [-pi, pi)."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def to_latlon(north_m: float, east_m: float) -> Tuple[float, float]:
    lat = LAT0 + math.degrees(north_m / R_EARTH_M)
    lon = LON0 + math.degrees(east_m / (R_EARTH_M * math.cos(math.radians(LAT0))))
    return lat, lon


def local(fdm) -> Tuple[List[float], List[float]]:
    """Position (north, east, up m) and velocity (m/s) of a JSBSim aircraft in the frame: a
    flat-earth local frame at (LAT0, LON0), x north, y east, z up."""
    lat = fdm["position/lat-geod-deg"]
    lon = fdm["position/long-gc-deg"]
    n = math.radians(lat - LAT0) * R_EARTH_M
    e = math.radians(lon - LON0) * R_EARTH_M * math.cos(math.radians(LAT0))
    pos = [n, e, fdm["position/h-sl-ft"] * FT]
    vel = [fdm["velocities/v-north-fps"] * FT, fdm["velocities/v-east-fps"] * FT,
           -fdm["velocities/v-down-fps"] * FT]
    return pos, vel


@contextlib.contextmanager
def quiet():
    """JSBSim's banner and the F450's load warnings (its files are a newer version than
    JSBSim 1.3 reads, and its sensors' malfunction properties do not tie) kept off the
    table: the process's stdout and stderr go to /dev/null meanwhile."""
    sys.stdout.flush()
    sys.stderr.flush()
    saved = [os.dup(1), os.dup(2)]
    null = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(null, 1)
        os.dup2(null, 2)
        yield
    finally:
        os.dup2(saved[0], 1)
        os.dup2(saved[1], 2)
        for fd in saved + [null]:
            os.close(fd)


def aircraft(model: str, north_m: float, east_m: float, h_m: float, heading_deg: float,
             kts: float = 0.0, tas_m_s: float = None):
    """A JSBSim aircraft at its initial conditions: calibrated airspeed `kts`, or true
    airspeed `tas_m_s` when given."""
    with quiet():
        fdm = jsbsim.FGFDMExec(None)
        fdm.set_debug_level(0)
        # the c172x asks for a CSV log: into the temporary folder, not the working directory
        fdm.set_output_path(tempfile.gettempdir())
        loaded = fdm.load_model(model)
    if not loaded:
        raise RuntimeError(f"JSBSim has no model {model}")
    fdm.disable_output()
    lat, lon = to_latlon(north_m, east_m)
    fdm["ic/h-sl-ft"] = h_m / FT
    if tas_m_s is not None:
        fdm["ic/vt-kts"] = tas_m_s / KT
    else:
        fdm["ic/vc-kts"] = kts
    fdm["ic/psi-true-deg"] = heading_deg
    fdm["ic/lat-geod-deg"] = lat
    fdm["ic/long-gc-deg"] = lon
    fdm.run_ic()
    fdm.disable_output()
    return fdm


def c172(north_m: float, east_m: float, h_m: float, heading_deg: float, kts: float):
    """A C172 (`c172x`) with its engine running, trimmed, on its heading and altitude hold."""
    fdm = aircraft("c172x", north_m, east_m, h_m, heading_deg, kts)
    fdm["propulsion/starter_cmd"] = 1
    fdm["propulsion/magneto_cmd"] = 3
    fdm["fcs/throttle-cmd-norm"] = 0.8
    fdm["fcs/mixture-cmd-norm"] = 0.9
    fdm["propulsion/engine/set-running"] = 1
    fdm["simulation/do_simple_trim"] = 1
    fdm["ap/altitude_setpoint"] = h_m / FT
    fdm["ap/altitude_hold"] = 1
    fdm["ap/heading_setpoint"] = heading_deg
    fdm["ap/heading_hold"] = 1
    return fdm


class FixedWingPilot:
    """A PID heading, altitude and airspeed hold (see the module's doc). `psi` is the heading
    setpoint (rad), `rate` the heading rate it turns at (rad/s, the bank's feed-forward)."""

    K_PSI = 0.5      # 1/s: heading error to turn rate
    K_PHI = 2.0      # aileron per rad of bank error
    K_P = 0.3        # aileron per rad/s of roll rate
    K_H = 0.01       # pitch rad per m of altitude error
    K_VS = 0.03      # pitch rad per m/s of vertical speed
    K_HI = 0.002     # pitch rad per m s of altitude error
    K_TH = 3.0       # elevator per rad of pitch error
    K_Q = 0.8        # elevator per rad/s of pitch rate
    K_NZ = 0.3       # elevator per g of the bank's extra load factor
    K_V, K_VI = 0.05, 0.01   # throttle per m/s of airspeed error, and per m

    def __init__(self, fdm, h_m: float, v_m_s: float, heading_rad: float, max_bank_rad: float):
        self.fdm = fdm
        self.h, self.v, self.psi, self.rate = h_m, v_m_s, heading_rad, 0.0
        self.max_bank = max_bank_rad
        self.theta0 = fdm["attitude/theta-rad"]
        self.elev0 = fdm["fcs/elevator-cmd-norm"]  # the trim sits in fcs/pitch-trim-cmd-norm
        self.thr = fdm["fcs/throttle-cmd-norm"]
        self.h_int = 0.0

    def step(self, dt: float) -> None:
        f = self.fdm
        v = f["velocities/vt-fps"] * FT
        phi, theta = f["attitude/phi-rad"], f["attitude/theta-rad"]
        e_psi = wrap(self.psi - f["attitude/psi-rad"])
        bank = clip(math.atan(v * (self.rate + self.K_PSI * e_psi) / G),
                    -self.max_bank, self.max_bank)
        f["fcs/aileron-cmd-norm"] = clip(
            self.K_PHI * (bank - phi) - self.K_P * f["velocities/p-rad_sec"], -1.0, 1.0)
        e_h = self.h - f["position/h-sl-ft"] * FT
        vs = -f["velocities/v-down-fps"] * FT
        self.h_int = clip(self.h_int + self.K_HI * e_h * dt, -0.1, 0.1)
        theta_cmd = self.theta0 + clip(self.K_H * e_h - self.K_VS * vs, -0.2, 0.2) + self.h_int
        nz = 1.0 / max(math.cos(phi), 0.3) - 1.0
        f["fcs/elevator-cmd-norm"] = clip(
            self.elev0 - self.K_TH * (theta_cmd - theta) + self.K_Q * f["velocities/q-rad_sec"]
            - self.K_NZ * nz, -1.0, 1.0)
        self.thr = clip(self.thr + self.K_VI * (self.v - v) * dt, 0.0, 1.0)
        f["fcs/throttle-cmd-norm"] = clip(self.thr + self.K_V * (self.v - v), 0.0, 1.0)


def pid_aeroplane(model: str, north_m: float, east_m: float, h_m: float, heading_deg: float,
                  tas_m_s: float, max_bank_rad: float):
    """An aeroplane without an autopilot (`t6texan2`, `J3Cub`): engine running, trimmed at its
    true airspeed, gear up, on a `FixedWingPilot`. Returns (fdm, pilot)."""
    fdm = aircraft(model, north_m, east_m, h_m, heading_deg, tas_m_s=tas_m_s)
    fdm["propulsion/starter_cmd"] = 1
    fdm["propulsion/magneto_cmd"] = 3
    fdm["fcs/throttle-cmd-norm"] = 0.8
    fdm["fcs/mixture-cmd-norm"] = 1.0
    fdm["propulsion/set-running"] = -1
    fdm["gear/gear-cmd-norm"] = 0
    fdm["simulation/do_simple_trim"] = 1
    return fdm, FixedWingPilot(fdm, h_m, tas_m_s, math.radians(heading_deg), max_bank_rad)


class MultirotorPilot:
    """A velocity controller for the F450 (see the module's doc). `vel` is the horizontal
    velocity it holds (north, east m/s), `h` the altitude, `psi` the heading of its nose."""

    K_VEL, K_VEL_I = 0.8, 0.2   # m/s^2 per m/s of velocity error, and per m
    K_ATT = 4.0                 # body rate rad/s per rad of attitude error
    K_YAW = 2.0
    MAX_TILT = math.radians(35.0)
    RATE_PER_INPUT = 0.75       # FlightControl.xml: rad/s at a full pilot input
    HOVER_THROTTLE = 0.43
    K_H, K_VZ, K_HI = 0.05, 0.08, 0.02

    def __init__(self, fdm, h_m: float, vel: Tuple[float, float], heading_rad: float):
        self.fdm = fdm
        self.h, self.vel, self.psi = h_m, vel, heading_rad
        self.v_int = [0.0, 0.0]
        self.h_int = 0.0

    def step(self, dt: float) -> None:
        f = self.fdm
        (_, _, h), (vn, ve, vz) = local(f)
        psi, phi, theta = f["attitude/psi-rad"], f["attitude/phi-rad"], f["attitude/theta-rad"]
        acc = []
        for k, v in enumerate((vn, ve)):
            e = self.vel[k] - v
            self.v_int[k] = clip(self.v_int[k] + e * dt, -10.0, 10.0)
            acc.append(self.K_VEL * e + self.K_VEL_I * self.v_int[k])
        fwd = acc[0] * math.cos(psi) + acc[1] * math.sin(psi)
        right = -acc[0] * math.sin(psi) + acc[1] * math.cos(psi)
        theta_cmd = clip(-math.atan2(fwd, G), -self.MAX_TILT, self.MAX_TILT)
        phi_cmd = clip(math.atan2(right, G), -self.MAX_TILT, self.MAX_TILT)
        f["fcs/elevator-cmd-norm"] = clip(
            self.K_ATT * (theta_cmd - theta) / self.RATE_PER_INPUT, -1.0, 1.0)
        f["fcs/aileron-cmd-norm"] = clip(
            self.K_ATT * (phi_cmd - phi) / self.RATE_PER_INPUT, -1.0, 1.0)
        f["fcs/rudder-cmd-norm"] = clip(self.K_YAW * wrap(self.psi - psi), -1.0, 1.0)
        e_h = self.h - h
        self.h_int = clip(self.h_int + self.K_HI * e_h * dt, -0.3, 0.3)
        tilt = max(math.cos(phi) * math.cos(theta), 0.5)
        f["fcs/throttle-cmd-norm"] = clip(
            (self.HOVER_THROTTLE + self.h_int + self.K_H * e_h - self.K_VZ * vz) / tilt, 0.0, 1.0)


def f450(north_m: float, east_m: float, h_m: float, heading_deg: float,
         vel: Tuple[float, float]):
    """The F450 quadcopter hovering at its position, its rate loop engaged, on a
    `MultirotorPilot` that accelerates it to `vel`. Returns (fdm, pilot)."""
    fdm = aircraft("F450", north_m, east_m, h_m, heading_deg, tas_m_s=0.0)
    fdm["propulsion/set-running"] = -1
    fdm["fcs/ScasEngage"] = 1
    return fdm, MultirotorPilot(fdm, h_m, vel, math.radians(heading_deg))
