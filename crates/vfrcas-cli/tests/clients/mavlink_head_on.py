"""A real MAVLink client for `vfrcas serve`: pymavlink plays the ownship's autopilot and an
ADS-B receiver. It sends HEARTBEAT, GLOBAL_POSITION_INT (the ownship, flying north at 50 m/s)
and ADSB_VEHICLE (traffic 2500 m ahead, flying south at 50 m/s, at the same altitude) at 10 Hz,
reads what vfrcas sends back, and prints it as one JSON object on standard output.

usage: mavlink_head_on.py PORT SECONDS [QUIET_SECONDS]

After SECONDS it stops sending (a feed that stops) and only listens for QUIET_SECONDS more.
"""

import json
import math
import sys
import time

from pymavlink import mavutil

port, seconds = int(sys.argv[1]), float(sys.argv[2])
quiet = float(sys.argv[3]) if len(sys.argv) > 3 else 0.0
conn = mavutil.mavlink_connection(
    f"udpout:127.0.0.1:{port}", source_system=1, source_component=1, dialect="common"
)
lat0, lon0, alt_m = 48.0, 2.0, 1000.0
m_per_deg = 111_195.0  # spherical earth: the decoder's WGS84 differs by 0.2 %, harmless here
own_icao, intruder_icao = 0x3C6444, 0x4840D6
statustext, targets, heartbeats, collisions = [], [], [], []


def listen(end):
    while time.monotonic() < end:
        m = conn.recv_match(blocking=True, timeout=0.02)
        if m is None:
            continue
        kind = m.get_type()
        if kind == "STATUSTEXT":
            statustext.append({"severity": m.severity, "text": m.text})
        elif kind == "SET_POSITION_TARGET_GLOBAL_INT":
            targets.append({
                "lat_deg": m.lat_int * 1e-7, "lon_deg": m.lon_int * 1e-7, "alt_m": m.alt,
                "vx": m.vx, "vy": m.vy, "vz": m.vz, "yaw_rate": m.yaw_rate,
                "type_mask": m.type_mask, "frame": m.coordinate_frame,
                "target_system": m.target_system,
            })
        elif kind == "COLLISION":
            collisions.append({"src": m.src, "id": m.id, "action": m.action,
                               "threat_level": m.threat_level,
                               "time_to_minimum_delta": m.time_to_minimum_delta,
                               "horizontal_minimum_delta": m.horizontal_minimum_delta})
        elif kind == "HEARTBEAT":
            heartbeats.append({"type": m.type, "autopilot": m.autopilot,
                               "component": m.get_srcComponent()})
        elif kind == "BAD_DATA":
            print(f"bad data from vfrcas: {m}", file=sys.stderr)
            sys.exit(3)


start = time.monotonic()
while time.monotonic() - start < seconds:
    t = time.monotonic() - start
    # A generic autopilot (MAV_AUTOPILOT_GENERIC) that flies position targets: vfrcas sends it
    # SET_POSITION_TARGET_GLOBAL_INT. ArduPilot and PX4 get the messages they fly
    # (tests/autopilots.rs).
    conn.mav.heartbeat_send(mavutil.mavlink.MAV_TYPE_FIXED_WING, mavutil.mavlink.MAV_AUTOPILOT_GENERIC, 0, 0, 0)
    own_north = 50.0 * t
    conn.mav.global_position_int_send(
        int(t * 1000),
        int(round((lat0 + own_north / m_per_deg) * 1e7)),
        int(round(lon0 * 1e7)),
        int(alt_m * 1000),
        int(alt_m * 1000),
        5000, 0, 0, 0,
    )
    intruder_north = 2500.0 - 50.0 * t
    flags = 1 | 2 | 4 | 8 | 16 | 128  # coords, altitude, heading, velocity, callsign, vertical velocity
    conn.mav.adsb_vehicle_send(
        ICAO_address=intruder_icao,
        lat=int(round((lat0 + intruder_north / m_per_deg) * 1e7)),
        lon=int(round(lon0 * 1e7)),
        altitude_type=mavutil.mavlink.ADSB_ALTITUDE_TYPE_GEOMETRIC,
        altitude=int(alt_m * 1000),
        heading=18000,
        hor_velocity=5000,
        ver_velocity=0,
        callsign=b"KLM1023",
        emitter_type=mavutil.mavlink.ADSB_EMITTER_TYPE_LIGHT,
        tslc=1,
        flags=flags,
        squawk=7000,
    )
    # The ownship's own transponder, heard by the receiver: vfrcas must filter it out.
    conn.mav.adsb_vehicle_send(
        ICAO_address=own_icao,
        lat=int(round((lat0 + own_north / m_per_deg) * 1e7)),
        lon=int(round(lon0 * 1e7)),
        altitude_type=1, altitude=int(alt_m * 1000), heading=0, hor_velocity=5000,
        ver_velocity=0, callsign=b"OWN", emitter_type=1, tslc=1, flags=flags, squawk=7000,
    )
    listen(time.monotonic() + 0.1)
listen(time.monotonic() + quiet)
print(json.dumps({"statustext": statustext, "targets": targets, "heartbeats": heartbeats,
                  "collisions": collisions}))
