"""A simulated autopilot for `vfrcas serve --mode guidance`, over MAVLink with pymavlink.

It plays the ownship's autopilot and its ADS-B receiver: HEARTBEAT (MAV_TYPE, MAV_AUTOPILOT,
custom_mode) at 1 Hz, GLOBAL_POSITION_INT (with hdg and relative_alt), GPS_RAW_INT and ATTITUDE
at the stream rates of the autopilot (changed by MAV_CMD_SET_MESSAGE_INTERVAL), and
ADSB_VEHICLE of a head-on intruder at 5 Hz. It flies a point-mass vehicle in real time by what
the real autopilot does with what vfrcas sends it (see /work/autopilots-research.md, from
ArduPilot's GCS_MAVLink_Plane/Copter/Rover.cpp, mode_guided.cpp, GCS_Common.cpp and PX4's
navigator / commander), answers commands with COMMAND_ACK as the real one does, and at the end
prints one JSON object: what it flew, the separations to the intruder, what it received and
what it answered.

usage: autopilot_sim.py KIND PORT [--seconds S] [--range-m R] [--intruder-speed V] ...

KIND: arduplane, arducopter, arducopter-loiter, px4-plane, px4-copter, arduplane-guided.
"""

import argparse
import json
import math
import os
import sys
import time

os.environ["MAVLINK20"] = "1"
from pymavlink import mavutil  # noqa: E402

MAV = mavutil.mavlink
G = 9.80665

# MAV_RESULT
ACCEPTED, TEMPORARILY_REJECTED, DENIED, UNSUPPORTED, FAILED = 0, 1, 2, 3, 4
COMMAND_INT_ONLY = 8

CMD_DO_REPOSITION = 192
CMD_DO_SET_MODE = 176
CMD_GUIDED_CHANGE_HEADING = 43002
CMD_SET_MESSAGE_INTERVAL = 511

# Frames that ArduPilot's mavlink_coordinate_frame_to_location_alt_frame knows.
AP_FRAMES_AMSL = (0, 5)
AP_FRAMES_RELATIVE = (3, 6)
AP_FRAMES_TERRAIN = (10, 11)

# ArduPlane modes (ArduPlane/mode.h)
PLANE_AUTO, PLANE_LOITER, PLANE_GUIDED = 10, 12, 15
PLANE_MODES = {0, 1, 2, 3, 4, 5, 6, 7, 8, 10, 11, 12, 14, 15}
# ArduCopter modes (ArduCopter/mode.h)
COPTER_GUIDED, COPTER_LOITER = 4, 5
COPTER_MODES = {0, 1, 2, 3, 4, 5, 6, 7, 9, 11, 13, 14, 15, 16, 17, 18, 19, 20, 21, 22, 23, 24}
# PX4 custom modes (px4_custom_mode.h): main mode in bits 16-23, sub mode in 24-31
PX4_HOLD = (4 << 16) | (3 << 24)
PX4_MISSION = (4 << 16) | (4 << 24)
PX4_OFFBOARD = 6 << 16

# WGS84 local tangent plane about the reference point
LAT0, LON0 = 48.0, 2.0
A_WGS, E2 = 6378137.0, 6.69437999014e-3
_s = math.sin(math.radians(LAT0))
M_N = A_WGS * (1 - E2) / (1 - E2 * _s * _s) ** 1.5  # metres per radian of latitude
M_E = A_WGS / math.sqrt(1 - E2 * _s * _s) * math.cos(math.radians(LAT0))


def to_lat_lon(n, e):
    return LAT0 + math.degrees(n / M_N), LON0 + math.degrees(e / M_E)


def to_local(lat, lon):
    return math.radians(lat - LAT0) * M_N, math.radians(lon - LON0) * M_E


def wrap_pi(a):
    return (a + math.pi) % (2 * math.pi) - math.pi


def clamp(x, lo, hi):
    return max(lo, min(hi, x))


p = argparse.ArgumentParser()
p.add_argument("kind")
p.add_argument("port", type=int)
p.add_argument("--seconds", type=float, default=40.0, help="the longest it runs")
p.add_argument("--range-m", type=float, default=3000.0, help="the intruder starts this far north")
p.add_argument("--intruder-speed", type=float, default=30.0, help="m/s, flying south")
p.add_argument("--own-speed", type=float, default=None)
p.add_argument("--start-mode", type=int, default=None, help="custom_mode at the start")
p.add_argument("--end-when-back", action="store_true",
               help="stop once the intruder is past and the start mode is back (or guidance over)")
p.add_argument("--zero-position", action="store_true",
               help="GLOBAL_POSITION_INT at latitude 0, longitude 0 (an autopilot without a fix)")
p.add_argument("--gps-fix", type=int, default=3, help="GPS_RAW_INT fix_type")
p.add_argument("--no-altitude", action="store_true", help="ADSB_VEHICLE without VALID_ALTITUDE")
p.add_argument("--roll-limit-deg", type=float, default=None,
               help="the fixed wing's bank limit (ArduPlane ROLL_LIMIT_DEG 45, PX4 FW_R_LIM 50)")
p.add_argument("--stream-hz", type=float, default=None,
               help="the stream rate before any SET_MESSAGE_INTERVAL (SRn_POSITION etc. set); "
               "default: ArduCopter 0, ArduPlane 1, PX4 5")
p.add_argument("--no-fix-after", type=float, default=0.0,
               help="--zero-position and --gps-fix apply from this time on (a fix lost)")
p.add_argument("--no-gps-raw", action="store_true", help="no GPS_RAW_INT stream")
p.add_argument("--own-silent-after", type=float, default=None,
               help="the autopilot stops sending (but keeps listening) after this many seconds")
args = p.parse_args()

KIND = args.kind
if KIND in ("arduplane", "arduplane-guided"):
    mav_type, autopilot, start_mode, speed = 1, 3, PLANE_AUTO, 25.0
    if KIND == "arduplane-guided":
        start_mode = PLANE_GUIDED
elif KIND in ("arducopter", "arducopter-loiter"):
    mav_type, autopilot, speed = 2, 3, 0.0
    start_mode = COPTER_GUIDED if KIND == "arducopter" else COPTER_LOITER
elif KIND == "px4-plane":
    mav_type, autopilot, start_mode, speed = 1, 12, PX4_MISSION, 22.0
elif KIND == "px4-copter":
    # a PX4 quadrotor hovering in Hold: DO_REPOSITION (param2 = 1) flies it to the point at
    # param1 m/s (<= 0: its cruise speed) and holds there; param4 NaN keeps its yaw
    mav_type, autopilot, start_mode, speed = 2, 12, PX4_HOLD, 0.0
else:
    sys.exit(f"unknown kind {KIND}")
if args.own_speed is not None:
    speed = args.own_speed
if args.start_mode is not None:
    start_mode = args.start_mode
FIXED_WING = mav_type == 1
ARDUPILOT = autopilot == 3

conn = mavutil.mavlink_connection(
    f"udpout:127.0.0.1:{args.port}", source_system=1, source_component=1
)
conn.mav.srcSystem, conn.mav.srcComponent = 1, 1

HOME_ALT = 950.0 if not FIXED_WING else 900.0

# ---- the vehicle -------------------------------------------------------------------------
st = {
    "n": 0.0, "e": 0.0, "alt": 1000.0,
    "psi": 0.0,  # course = heading (no wind), rad
    "bank": 0.0,
    "v": [0.0, 0.0, 0.0],  # north, east, up (multirotor)
    "mode": start_mode,
}
if FIXED_WING:
    st["v"] = [speed, 0.0, 0.0]
# what the mode flies
nav = {
    "target_alt": 1000.0,
    "heading": None,  # ArduPlane GUIDED_CHANGE_HEADING: (course rad, bank limit rad)
    "point": None,  # guided / reposition point: (n, e, alt, radius, ccw)
    "sp": None,  # multirotor setpoint: dict
    "hold": None,  # multirotor LOITER hold point
}
ROLL_LIMIT = math.radians(args.roll_limit_deg or (45.0 if ARDUPILOT else 50.0))
ROLL_RATE = math.radians(60.0)
LOITER_RADIUS = 60.0 if ARDUPILOT else 80.0  # WP_LOITER_RAD / NAV_LOITER_RAD
L1_DIST = (1 / math.pi) * 0.75 * 17.0 * max(speed, 1.0)  # NAVL1_DAMPING, NAVL1_PERIOD
COPTER_ACCEL = 3.0  # m/s^2, horizontal
COPTER_SPEED = 10.0  # WPNAV_SPEED
COPTER_UP, COPTER_DOWN = 2.5, 1.5  # WPNAV_SPEED_UP / _DN
GUID_TIMEOUT = 3.0

intruder = {"n": args.range_m, "e": 0.0, "alt": 1000.0, "v": args.intruder_speed}

# ---- the log -----------------------------------------------------------------------------
t0 = time.monotonic()
log = {
    "kind": KIND, "mav_type": mav_type, "autopilot": autopilot, "start_mode": start_mode,
    "messages": {}, "commands": [], "setpoints": [], "acks": [], "modes": [[0.0, start_mode]],
    "statustext": [], "collisions": [], "track": [], "intervals": [],
    "setpoints_used": 0, "setpoints_ignored": 0,
}


def now():
    return time.monotonic() - t0


def set_mode(m, why):
    if st["mode"] != m:
        st["mode"] = m
        log["modes"].append([round(now(), 2), m, why])
        on_mode_entry(m)


def on_mode_entry(m):
    nav["heading"] = None
    if FIXED_WING:
        if not ARDUPILOT and m == PX4_HOLD and nav["point"] is None:
            nav["point"] = (st["n"], st["e"], st["alt"], LOITER_RADIUS, False)
        if m in (PLANE_AUTO, PX4_MISSION):
            nav["point"] = None
    else:
        nav["sp"] = None
        if m == COPTER_LOITER:
            nav["hold"] = None  # brake, then hold where it stopped
        if m == COPTER_GUIDED:
            # GUIDED entered without a target: hold position
            nav["point"] = (st["n"], st["e"], st["alt"], 0.0, False)


def ack(msg, command, result):
    if not silent_now():
        conn.mav.command_ack_send(command, result, 0, 0, msg.get_srcSystem(), msg.get_srcComponent())
    log["acks"].append({"t": round(now(), 2), "command": command, "result": result})
    return result


def silent_now():
    return args.own_silent_after is not None and now() > args.own_silent_after


def alt_from_frame(frame, z):
    """The altitude AMSL of a target, as ArduPilot reads its frame; None if refused."""
    if z != z or abs(z) > 83000:
        return None
    if frame in AP_FRAMES_AMSL:
        return z
    if frame in AP_FRAMES_RELATIVE:
        return HOME_ALT + z
    if frame in AP_FRAMES_TERRAIN:
        return HOME_ALT + z  # flat terrain at home
    return None


def in_guided():
    if ARDUPILOT:
        return st["mode"] == (COPTER_GUIDED if not FIXED_WING else PLANE_GUIDED)
    return st["mode"] & 0x00FF0000 == PX4_OFFBOARD


# ---- streams -----------------------------------------------------------------------------
# Default stream rates, Hz: ArduCopter streams nothing until asked, ArduPlane 1 Hz, PX4 5 Hz.
default_rate = 0.0 if (ARDUPILOT and not FIXED_WING) else (1.0 if ARDUPILOT else 5.0)
if args.stream_hz is not None:
    default_rate = args.stream_hz
rates = {
    MAV.MAVLINK_MSG_ID_GLOBAL_POSITION_INT: default_rate,
    MAV.MAVLINK_MSG_ID_GPS_RAW_INT: 0.0 if args.no_gps_raw else min(default_rate, 1.0),
    MAV.MAVLINK_MSG_ID_ATTITUDE: default_rate,
}
next_send = {k: 0.0 for k in rates}


def handle_command(msg, is_int):
    c = msg.command
    params = [msg.param1, msg.param2, msg.param3, msg.param4]
    entry = {
        "t": round(now(), 2), "msg": "COMMAND_INT" if is_int else "COMMAND_LONG", "command": c,
        "params": [None if x != x else x for x in params], "mode": st["mode"],
    }
    if is_int:
        entry.update({"frame": msg.frame, "x": msg.x, "y": msg.y, "z": msg.z})
    else:
        entry["params"] += [msg.param5, msg.param6, msg.param7]
    entry["result"] = command_result(msg, is_int, c, params)
    ack(msg, c, entry["result"])
    log["commands"].append(entry)


def command_result(msg, is_int, c, params):
    if c == CMD_SET_MESSAGE_INTERVAL:
        mid, us = int(params[0]), params[1]
        log["intervals"].append([mid, us])
        if mid in rates and not (args.no_gps_raw and mid == MAV.MAVLINK_MSG_ID_GPS_RAW_INT):
            rates[mid] = 0.0 if us < 0 else (default_rate if us == 0 else 1e6 / us)
        return ACCEPTED
    if c == CMD_DO_SET_MODE:
        if not int(params[0]) & MAV.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED:
            return UNSUPPORTED
        if ARDUPILOT:
            m = int(params[1])
            if m not in (PLANE_MODES if FIXED_WING else COPTER_MODES):
                return FAILED
        else:
            m = (int(params[1]) << 16) | (int(params[2]) << 24)
            if m not in (PX4_HOLD, PX4_MISSION, PX4_OFFBOARD):
                return DENIED
            if m == PX4_OFFBOARD:  # no offboard setpoint stream
                return DENIED
        set_mode(m, "DO_SET_MODE")
        return ACCEPTED
    if c == CMD_DO_REPOSITION:
        if ARDUPILOT and not is_int:
            # try_command_long_as_command_int: DO_REPOSITION carries a location, no frame
            return COMMAND_INT_ONLY
        if is_int:
            lat, lon, frame, z = msg.x * 1e-7, msg.y * 1e-7, msg.frame, msg.z
        else:
            lat, lon, frame, z = msg.param5, msg.param6, 0, msg.param7
        if ARDUPILOT:
            alt = alt_from_frame(frame, z)
            if alt is None or abs(lat) > 90 or abs(lon) > 180 or (lat == 0 and lon == 0):
                return DENIED
        else:
            # PX4: AMSL altitude (the old receiver ignores the frame); NaN keeps it
            alt = st["alt"] if z != z else z
            if int(params[1]) != 1:
                return UNSUPPORTED  # newer Commander: only CHANGE_MODE
        n, e = to_local(lat, lon)
        if ARDUPILOT and FIXED_WING:
            if not (int(params[1]) & 1 or in_guided()):
                return FAILED
            radius = abs(params[2]) if params[2] == params[2] and params[2] > 0 else LOITER_RADIUS
            ccw = params[3] == params[3] and params[3] != 0
            nav["point"] = (n, e, alt, radius, ccw)
            set_mode(PLANE_GUIDED, "DO_REPOSITION")
            nav["heading"] = None  # DO_REPOSITION clears GUIDED_CHANGE_HEADING
            nav["target_alt"] = alt
            return ACCEPTED
        if ARDUPILOT:  # Copter
            if not (int(params[1]) & 1 or in_guided()):
                return DENIED
            set_mode(COPTER_GUIDED, "DO_REPOSITION")
            nav["sp"] = {"kind": "pos", "pos": (n, e, alt), "t": now()}
            return ACCEPTED
        # PX4: a LOITER triplet at the point, in AUTO_LOITER (Hold)
        if not FIXED_WING:
            nav["sp"] = {"kind": "pos", "pos": (n, e, alt), "t": now(),
                         "speed": params[0] if params[0] > 0 else COPTER_SPEED}
            nav["yaw_kept"] = params[3] != params[3]
            set_mode(PX4_HOLD, "DO_REPOSITION")
            return ACCEPTED
        nav["point"] = (n, e, alt, LOITER_RADIUS, False)
        nav["target_alt"] = alt
        set_mode(PX4_HOLD, "DO_REPOSITION")
        nav["point"] = (n, e, alt, LOITER_RADIUS, False)
        return ACCEPTED
    if c == CMD_GUIDED_CHANGE_HEADING:
        if not (ARDUPILOT and FIXED_WING):
            return UNSUPPORTED
        if not in_guided():
            return FAILED
        kind = int(params[0])
        if kind == 2:
            nav["heading"] = None
            return ACCEPTED
        if kind not in (0, 1):
            return DENIED
        if not (0 <= params[1] < 360):
            return DENIED
        accel = max(params[2], 0.05)
        nav["heading"] = (math.radians(params[1]), min(math.atan(accel / G), ROLL_LIMIT))
        return ACCEPTED
    return UNSUPPORTED


POS_BITS, VEL_BITS, ACC_BITS, FORCE_BIT, YAW_BIT, YAW_RATE_BIT = 0x7, 0x38, 0x1C0, 0x200, 0x400, 0x800


def handle_setpoint(m):
    tm = m.type_mask
    entry = {"t": round(now(), 2), "type_mask": tm, "frame": m.coordinate_frame,
             "lat": m.lat_int * 1e-7, "lon": m.lon_int * 1e-7, "alt": m.alt,
             "v": [m.vx, m.vy, m.vz], "yaw_rate": m.yaw_rate, "mode": st["mode"]}
    used = False
    if ARDUPILOT and FIXED_WING:
        # handle_set_position_target_global_int: GUIDED only, the altitude only
        if in_guided() and not tm & 0x4:
            alt = alt_from_frame(m.coordinate_frame, m.alt)
            if alt is not None:
                nav["target_alt"] = alt
                used = "altitude only"
    elif ARDUPILOT:
        if in_guided():
            used = copter_setpoint(m, tm)
    else:
        used = False  # PX4: trajectory_setpoint only in OFFBOARD
    entry["used"] = used
    log["setpoints_used" if used else "setpoints_ignored"] += 1
    if len(log["setpoints"]) < 400:
        log["setpoints"].append(entry)


def copter_setpoint(m, tm):
    """ArduCopter's handle_message_set_position_target_global_int, in GUIDED."""
    def group(bits):
        v = tm & bits
        return "ignored" if v == bits else ("used" if v == 0 else "partial")
    pos, vel, acc = group(POS_BITS), group(VEL_BITS), group(ACC_BITS)
    frame = m.coordinate_frame
    stop = {"kind": "stop", "t": now()}
    alt = alt_from_frame(frame, m.alt)
    if alt is None and pos == "used":
        nav["sp"] = stop
        return "refused: frame, stopping"
    v = (m.vx, m.vy, -m.vz)  # NED -> north, east, up
    if any(x != x or abs(x) > 1000 for x in v) and vel == "used":
        nav["sp"] = stop
        return "refused: velocity, stopping"
    yaw_rate = None if tm & YAW_RATE_BIT else m.yaw_rate
    n, e = to_local(m.lat_int * 1e-7, m.lon_int * 1e-7)
    if tm & FORCE_BIT and acc == "used":
        nav["sp"] = stop
        return "refused: force, stopping"
    if pos == "used" and vel == "used":
        if frame in AP_FRAMES_TERRAIN:
            nav["sp"] = stop
            return "refused: terrain frame with pos+vel, stopping"
        nav["sp"] = {"kind": "posvel", "pos": (n, e, alt), "vel": v, "t": now(),
                     "yaw_rate": yaw_rate}
        return "position+velocity"
    if pos == "ignored" and vel == "used":
        nav["sp"] = {"kind": "vel", "vel": v, "t": now(), "yaw_rate": yaw_rate}
        return "velocity"
    if pos == "ignored" and vel == "ignored" and acc == "used":
        nav["sp"] = {"kind": "accel", "t": now()}
        return "acceleration"
    if pos == "used" and vel == "ignored" and acc == "ignored":
        nav["sp"] = {"kind": "pos", "pos": (n, e, alt), "t": now()}
        return "position"
    nav["sp"] = stop
    return "refused: mask, stopping"


def receive():
    while True:
        m = conn.recv_match(blocking=False)
        if m is None:
            return
        kind = m.get_type()
        if kind == "BAD_DATA":
            log.setdefault("bad_data", 0)
            log["bad_data"] += 1
            continue
        t = round(now(), 2)
        r = log["messages"].setdefault(kind, {"count": 0, "first_t": t})
        r["count"] += 1
        r["last_t"] = t
        if kind == "COMMAND_INT":
            handle_command(m, True)
        elif kind == "COMMAND_LONG":
            handle_command(m, False)
        elif kind == "SET_POSITION_TARGET_GLOBAL_INT":
            handle_setpoint(m)
        elif kind == "STATUSTEXT":
            log["statustext"].append({"t": t, "severity": m.severity, "text": m.text})
        elif kind == "COLLISION":
            log["collisions"].append({"t": t, "id": m.id, "action": m.action,
                                      "threat_level": m.threat_level,
                                      "time_to_minimum_delta": m.time_to_minimum_delta,
                                      "horizontal_minimum_delta": m.horizontal_minimum_delta})


# ---- flight ------------------------------------------------------------------------------
def fly_course(course, bank_limit, dt):
    err = wrap_pi(course - st["psi"])
    v = max(speed, 1.0)
    rate = 0.6 * err  # heading loop, 1/s
    bank_cmd = clamp(math.atan(rate * v / G), -bank_limit, bank_limit)
    st["bank"] += clamp(bank_cmd - st["bank"], -ROLL_RATE * dt, ROLL_RATE * dt)
    st["psi"] = (st["psi"] + G * math.tan(st["bank"]) / v * dt) % (2 * math.pi)


def course_to_point(pt):
    n, e, _alt, radius, ccw = pt
    dn, de = n - st["n"], e - st["e"]
    d = math.hypot(dn, de)
    bearing = math.atan2(de, dn)
    if d > radius + L1_DIST:
        return bearing, "capture"
    # on the loiter circle: the centre on the right (clockwise) or the left
    side = 1.0 if ccw else -1.0
    correction = clamp((d - radius) / radius, -1.0, 1.0) * math.radians(60)
    return bearing + side * (math.pi / 2 - correction), "loiter"


def fly_fixed_wing(dt):
    m = st["mode"]
    course, bank_limit = st["psi"], ROLL_LIMIT
    if (ARDUPILOT and m == PLANE_AUTO) or (not ARDUPILOT and m == PX4_MISSION):
        # the mission leg: north along e = 0 (L1-like, 300 m lookahead)
        course = math.atan2(-st["e"], 300.0)
    elif nav["heading"] is not None:
        course, bank_limit = nav["heading"]
    elif nav["point"] is not None:
        course, phase = course_to_point(nav["point"])
        nav["phase"] = phase
    fly_course(course, bank_limit, dt)
    st["v"] = [speed * math.cos(st["psi"]), speed * math.sin(st["psi"]), 0.0]
    climb = clamp((nav["target_alt"] - st["alt"]) / 5.0, -5.0, 5.0)
    st["v"][2] = climb
    st["n"] += st["v"][0] * dt
    st["e"] += st["v"][1] * dt
    st["alt"] += climb * dt


def fly_copter(dt):
    sp = nav["sp"]
    cmd = [0.0, 0.0, 0.0]
    pos = None
    if not ARDUPILOT:
        # PX4 Hold: to the reposition point at its speed, then hold there
        if sp is not None and sp["kind"] == "pos":
            pos = sp["pos"]
        elif nav["hold"] is None:
            nav["hold"] = (st["n"], st["e"], st["alt"])
        pos = pos or nav["hold"]
    elif st["mode"] == COPTER_LOITER:
        if nav["hold"] is None and math.hypot(st["v"][0], st["v"][1]) < 0.2:
            nav["hold"] = (st["n"], st["e"], st["alt"])
        pos = nav["hold"]
    elif st["mode"] == COPTER_GUIDED:
        if sp is None and nav["point"] is not None:
            pos = nav["point"][:3]
        elif sp is not None:
            age = now() - sp["t"]
            if sp["kind"] == "vel":
                cmd = list(sp["vel"]) if age <= GUID_TIMEOUT else [0.0, 0.0, 0.0]
                if age > GUID_TIMEOUT:
                    nav["timeouts"] = nav.get("timeouts", 0) + (0 if sp.get("timed_out") else 1)
                    sp["timed_out"] = True
            elif sp["kind"] == "posvel":
                pos = sp["pos"]
                if age <= GUID_TIMEOUT:
                    cmd = list(sp["vel"])
            elif sp["kind"] == "pos":
                pos = sp["pos"]
    if pos is not None:
        kp = 1.0
        for k, x in enumerate((st["n"], st["e"], st["alt"])):
            cmd[k] += kp * (pos[k] - x)
    h = math.hypot(cmd[0], cmd[1])
    limit = sp.get("speed", COPTER_SPEED) if (sp is not None and not ARDUPILOT) else COPTER_SPEED
    limit = min(limit, COPTER_SPEED)
    if h > limit:
        cmd[0] *= limit / h
        cmd[1] *= limit / h
    cmd[2] = clamp(cmd[2], -COPTER_DOWN, COPTER_UP)
    dv = [cmd[0] - st["v"][0], cmd[1] - st["v"][1]]
    dvh = math.hypot(*dv)
    if dvh > COPTER_ACCEL * dt:
        dv = [x * COPTER_ACCEL * dt / dvh for x in dv]
    st["v"][0] += dv[0]
    st["v"][1] += dv[1]
    st["v"][2] += clamp(cmd[2] - st["v"][2], -2.5 * dt, 2.5 * dt)
    st["n"] += st["v"][0] * dt
    st["e"] += st["v"][1] * dt
    st["alt"] += st["v"][2] * dt


# ---- sending -----------------------------------------------------------------------------
def base_mode():
    b = MAV.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | MAV.MAV_MODE_FLAG_SAFETY_ARMED
    b |= MAV.MAV_MODE_FLAG_STABILIZE_ENABLED
    if in_guided() or st["mode"] in ((PLANE_AUTO, PLANE_LOITER) if FIXED_WING else ()):
        b |= MAV.MAV_MODE_FLAG_GUIDED_ENABLED | MAV.MAV_MODE_FLAG_AUTO_ENABLED
    return b


def send_own(t, kind):
    ms = int(t * 1000) + 1
    lost = t >= args.no_fix_after
    if kind == MAV.MAVLINK_MSG_ID_GLOBAL_POSITION_INT:
        zero = args.zero_position and lost
        lat, lon = (0.0, 0.0) if zero else to_lat_lon(st["n"], st["e"])
        hdg = int(round(math.degrees(st["psi"]) * 100)) % 36000
        conn.mav.global_position_int_send(
            ms, int(round(lat * 1e7)), int(round(lon * 1e7)), int(round(st["alt"] * 1000)),
            int(round((st["alt"] - HOME_ALT) * 1000)),
            int(round(st["v"][0] * 100)), int(round(st["v"][1] * 100)),
            int(round(-st["v"][2] * 100)), hdg)
    elif kind == MAV.MAVLINK_MSG_ID_GPS_RAW_INT:
        lat, lon = to_lat_lon(st["n"], st["e"])
        fix = args.gps_fix if lost else 3
        if fix < 2 and args.zero_position:
            lat, lon = 0.0, 0.0
        gs = math.hypot(st["v"][0], st["v"][1])
        cog = int(round(math.degrees(math.atan2(st["v"][1], st["v"][0])) * 100)) % 36000
        conn.mav.gps_raw_int_send(
            ms * 1000, fix, int(round(lat * 1e7)), int(round(lon * 1e7)),
            int(round(st["alt"] * 1000)), 80, 120, int(round(gs * 100)),
            cog if gs > 0.5 else 65535, 14 if fix >= 3 else 3)
    elif kind == MAV.MAVLINK_MSG_ID_ATTITUDE:
        yaw = wrap_pi(st["psi"])
        conn.mav.attitude_send(ms, st["bank"], 0.0, yaw, 0.0, 0.0, 0.0)


def send_intruder():
    log["own_last_sent_t"] = log.get("own_last_sent_t")
    lat, lon = to_lat_lon(intruder["n"], intruder["e"])
    flags = (MAV.ADSB_FLAGS_VALID_COORDS | MAV.ADSB_FLAGS_VALID_HEADING
             | MAV.ADSB_FLAGS_VALID_VELOCITY | MAV.ADSB_FLAGS_VERTICAL_VELOCITY_VALID
             | MAV.ADSB_FLAGS_VALID_CALLSIGN)
    if not args.no_altitude:
        flags |= MAV.ADSB_FLAGS_VALID_ALTITUDE
    conn.mav.adsb_vehicle_send(
        ICAO_address=0x4840D6, lat=int(round(lat * 1e7)), lon=int(round(lon * 1e7)),
        altitude_type=MAV.ADSB_ALTITUDE_TYPE_GEOMETRIC,
        altitude=int(round(intruder["alt"] * 1000)) if not args.no_altitude else 0,
        heading=18000, hor_velocity=int(round(intruder["v"] * 100)), ver_velocity=0,
        callsign=b"KLM1023", emitter_type=MAV.ADSB_EMITTER_TYPE_LIGHT, tslc=0, flags=flags,
        squawk=7000)


# ---- the run -----------------------------------------------------------------------------
on_mode_entry(start_mode)
dt = 0.02
step = 0
next_hb = next_adsb = next_track = 0.0
min_h, t_min_h, v_at_min, min_v = float("inf"), None, None, float("inf")
nmac = False
max_e = min_e = 0.0
passed_at = None
while True:
    t = now()
    if t > args.seconds:
        break
    receive()
    silent = args.own_silent_after is not None and t > args.own_silent_after
    if not silent:
        if t >= next_hb:
            next_hb += 1.0
            conn.mav.heartbeat_send(mav_type, autopilot, base_mode(), st["mode"],
                                    MAV.MAV_STATE_ACTIVE)
        for kind, rate in rates.items():
            if rate > 0 and t >= next_send[kind]:
                next_send[kind] = max(next_send[kind] + 1.0 / rate, t)
                send_own(t, kind)
                if kind == MAV.MAVLINK_MSG_ID_GLOBAL_POSITION_INT:
                    log["own_last_sent_t"] = round(t, 2)
    if t >= next_adsb:
        next_adsb += 0.2
        send_intruder()
    if FIXED_WING:
        fly_fixed_wing(dt)
    else:
        fly_copter(dt)
    intruder["n"] -= intruder["v"] * dt
    dh = math.hypot(intruder["n"] - st["n"], intruder["e"] - st["e"])
    dv = abs(intruder["alt"] - st["alt"])
    if dh < min_h:
        min_h, t_min_h, v_at_min = dh, t, dv
    min_v = min(min_v, dv)
    nmac = nmac or (dh < 152.4 and dv < 30.48)
    max_e, min_e = max(max_e, st["e"]), min(min_e, st["e"])
    if passed_at is None and intruder["n"] < st["n"] - 300.0:
        passed_at = t
    if t >= next_track:
        next_track += 1.0
        log["track"].append([round(t, 1), round(st["n"], 1), round(st["e"], 1),
                             round(st["alt"], 1), round(math.degrees(st["psi"]), 1),
                             round(math.hypot(st["v"][0], st["v"][1]), 2), st["mode"],
                             round(dh, 1)])
    if args.end_when_back and passed_at is not None and t > passed_at + 2.0:
        back = st["mode"] == start_mode and any(c["command"] == CMD_DO_SET_MODE
                                                for c in log["commands"])
        if start_mode == st["mode"] and in_guided():
            # already guided at the start: nothing to give back; stop when guidance stopped
            last = max([c["t"] for c in log["commands"]] + [0.0] + [
                log["messages"].get("SET_POSITION_TARGET_GLOBAL_INT", {}).get("last_t", 0.0)])
            back = t > last + 8.0  # the 3 s timeout and the braking seen
        if back and t > passed_at + 4.0:
            break
    step += 1
    nxt = t0 + step * dt
    wait = nxt - time.monotonic()
    if wait > 0:
        time.sleep(wait)
    elif wait < -1.0:
        step = int((time.monotonic() - t0) / dt)  # fell behind: do not race to catch up

log.update({
    "duration_s": round(now(), 2),
    "min_horizontal_m": round(min_h, 1), "t_min_horizontal_s": round(t_min_h or 0.0, 2),
    "vertical_at_min_horizontal_m": round(v_at_min or 0.0, 1), "min_vertical_m": round(min_v, 1),
    "nmac": nmac, "max_east_m": round(max_e, 1), "min_east_m": round(min_e, 1),
    "final": {"n": round(st["n"], 1), "e": round(st["e"], 1), "alt": round(st["alt"], 1),
              "heading_deg": round(math.degrees(st["psi"]), 1), "mode": st["mode"]},
    "passed_at_s": passed_at, "guided_timeouts": nav.get("timeouts", 0),
})
print(json.dumps(log))
