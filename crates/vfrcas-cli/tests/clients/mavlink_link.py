"""A real MAVLink client for `vfrcas serve` on any of its links: pymavlink plays the ownship's
autopilot and an ADS-B receiver, as `mavlink_head_on.py` does (the ownship flying north at
50 m/s, traffic 2500 m ahead flying south at 50 m/s at the same altitude, 10 Hz), in MAVLink v1
or v2, over the connection given; it prints what vfrcas sent back as one JSON object on
standard output, with the first byte (0xFE v1, 0xFD v2) of every frame it decoded.

usage: mavlink_link.py CONNECTION VERSION SECONDS [KEY]

CONNECTION is a pymavlink connection string (`udpin:127.0.0.1:PORT`, `tcp:127.0.0.1:PORT`,
`tcpin:127.0.0.1:PORT`) or `pty`: a pseudo-terminal pair is opened, the path of its slave end
is printed on the first line of standard output (for vfrcas to open as a serial device) and
pymavlink talks on the master end. VERSION is 1 or 2: pymavlink speaks v2 only when MAVLINK20
is set before it is imported; in v1 its switch to v2 on a first v2 byte is turned off, so that
it stays a v1 peer (a v2 frame is then BAD_DATA to it, counted). The client first waits (up to
8 s) for vfrcas to send something, then plays SECONDS of the encounter and listens 0.5 s more.
With KEY (64 hex digits) it signs what it sends and, as pymavlink does with a key, refuses
unsigned or badly signed frames; each STATUSTEXT says whether it came signed.
"""

import json
import os
import select
import sys
import time

conn_str, version, seconds = sys.argv[1], int(sys.argv[2]), float(sys.argv[3])
key = sys.argv[4] if len(sys.argv) > 4 else None
if version == 2:
    os.environ["MAVLINK20"] = "1"
else:
    os.environ.pop("MAVLINK20", None)

from pymavlink import mavutil  # noqa: E402  (after MAVLINK20 is set)


class mavpty(mavutil.mavfile):
    """pymavlink on the master end of a pseudo-terminal (a serial line without pyserial)."""

    def __init__(self, fd, **kw):
        self.pty_fd = fd
        mavutil.mavfile.__init__(self, fd, "pty", **kw)

    def recv(self, n=None):
        if n is None:
            n = self.mav.bytes_needed()
        r, _, _ = select.select([self.pty_fd], [], [], 0)
        if not r:
            return b""
        try:
            return os.read(self.pty_fd, max(n, 1))
        except OSError:
            return b""

    def write(self, buf):
        os.write(self.pty_fd, buf)


if conn_str == "pty":
    import tty

    master, slave = os.openpty()
    tty.setraw(slave)
    print(os.ttyname(slave), flush=True)
    conn = mavpty(master, source_system=1, source_component=1)
else:
    conn = mavutil.mavlink_connection(conn_str, source_system=1, source_component=1,
                                      dialect="common")
if key:
    conn.setup_signing(bytes.fromhex(key), sign_outgoing=True, link_id=7)
if version == 1:
    conn.first_byte = False  # no switch to v2 on a first v2 frame: a v1 peer
lat0, lon0, alt_m = 48.0, 2.0, 1000.0
m_per_deg = 111_195.0
own_icao, intruder_icao = 0x3C6444, 0x4840D6
out = {"statustext": [], "heartbeats": [], "collisions": [], "bad_data": 0, "waited_s": None}


def listen(end):
    got = False
    while time.monotonic() < end:
        m = conn.recv_match(blocking=True, timeout=0.02)
        if m is None:
            continue
        got = True
        kind = m.get_type()
        if kind == "BAD_DATA":
            out["bad_data"] += 1
            continue
        magic = m.get_msgbuf()[0]
        if kind == "STATUSTEXT":
            out["statustext"].append({"severity": m.severity, "text": m.text, "magic": magic,
                                      "signed": m.get_signed()})
        elif kind == "COLLISION":
            out["collisions"].append({"id": m.id, "action": m.action, "magic": magic})
        elif kind == "HEARTBEAT":
            out["heartbeats"].append({"type": m.type, "magic": magic,
                                      "component": m.get_srcComponent()})
    return got


t0 = time.monotonic()
while time.monotonic() - t0 < 8.0:
    if listen(time.monotonic() + 0.05):
        break
out["waited_s"] = round(time.monotonic() - t0, 2)

start = time.monotonic()
while time.monotonic() - start < seconds:
    t = time.monotonic() - start
    conn.mav.heartbeat_send(mavutil.mavlink.MAV_TYPE_FIXED_WING,
                            mavutil.mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA, 0, 0, 0)
    own_north = 50.0 * t
    conn.mav.global_position_int_send(
        int(t * 1000) + 1,
        int(round((lat0 + own_north / m_per_deg) * 1e7)),
        int(round(lon0 * 1e7)),
        int(alt_m * 1000), int(alt_m * 1000), 5000, 0, 0, 0)
    intruder_north = 2500.0 - 50.0 * t
    conn.mav.adsb_vehicle_send(
        ICAO_address=intruder_icao,
        lat=int(round((lat0 + intruder_north / m_per_deg) * 1e7)),
        lon=int(round(lon0 * 1e7)),
        altitude_type=mavutil.mavlink.ADSB_ALTITUDE_TYPE_GEOMETRIC,
        altitude=int(alt_m * 1000), heading=18000, hor_velocity=5000, ver_velocity=0,
        callsign=b"KLM1023", emitter_type=mavutil.mavlink.ADSB_EMITTER_TYPE_LIGHT, tslc=1,
        flags=1 | 2 | 4 | 8 | 16 | 128, squawk=7000)
    listen(time.monotonic() + 0.1)
listen(time.monotonic() + 0.5)
print(json.dumps(out), flush=True)
