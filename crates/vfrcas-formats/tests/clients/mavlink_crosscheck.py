#!/usr/bin/env python3
"""pymavlink's side of tests/mavlink_pymavlink.rs.

`produce KEYHEX`: prints JSON {name: {"hex": frame, "fields": what pymavlink packed}} for
frames pymavlink writes (v1, v2, signed v2 with KEYHEX, extension tails, every message the
Rust codec decodes).

`consume`: reads JSON {"key": KEYHEX, "frames": [{"name", "hex", "dialect": "v10"|"v20",
"signed": bool}]} on stdin, decodes each frame with pymavlink (checking the signature with
the key when "signed"), and prints JSON {"decoded": {name: {"type", "fields", "error"}},
"specs": {msg_id: [crc_extra, v1_len, v2_len]}}.
"""
import json
import struct
import sys

from pymavlink.dialects.v10 import common as mavlink1
from pymavlink.dialects.v20 import common as mavlink2


class Sink:
    def __init__(self):
        self.data = b""

    def write(self, b):
        self.data += b


def fields(msg):
    d = msg.to_dict()
    d.pop("mavpackettype", None)
    for k, v in list(d.items()):
        if isinstance(v, bytes):
            d[k] = v.decode("latin-1")
        elif isinstance(v, float) and v != v:
            d[k] = "nan"
    return d


def frame_with(payload, msg_id, crc_extra, incompat=0, compat=0, seq=0, sysid=1, compid=1):
    """A v2 frame built by hand, its CRC computed with pymavlink's x25crc."""
    hdr = struct.pack("<BBBBBBBHB", 0xFD, len(payload), incompat, compat, seq, sysid, compid,
                      msg_id & 0xFFFF, msg_id >> 16)
    crc = mavlink2.x25crc(hdr[1:] + payload)
    crc.accumulate(struct.pack("B", crc_extra))
    return hdr + payload + struct.pack("<H", crc.crc)


def produce(key_hex):
    out = {}
    m2 = mavlink2.MAVLink(Sink(), 42, 1)
    m1 = mavlink1.MAVLink(Sink(), 42, 1)

    def put(name, mav, msg, **kw):
        b = msg.pack(mav, **kw)
        mav.seq = (mav.seq + 1) % 256
        out[name] = {"hex": b.hex(), "fields": fields(msg)}

    hb = dict(type=1, autopilot=3, base_mode=0x89, custom_mode=15, system_status=4, mavlink_version=3)
    put("heartbeat_v1", m1, mavlink1.MAVLink_heartbeat_message(**hb))
    put("heartbeat_v2", m2, mavlink2.MAVLink_heartbeat_message(**hb))
    put("statustext_v1", m1, mavlink1.MAVLink_statustext_message(4, b"VFRCAS TEST"))
    # pymavlink's v2 dialect forced to v1 keeps the extension fields (54 bytes).
    put("statustext_v1_full", m2,
        mavlink2.MAVLink_statustext_message(4, b"FORCED V1", 7, 0), force_mavlink1=True)
    put("gps_raw_int_ext", m2, mavlink2.MAVLink_gps_raw_int_message(
        time_usec=1_700_000_000_123_456, fix_type=3, lat=485_012_345, lon=-22_512_345,
        alt=123_456, eph=121, epv=65535, vel=5050, cog=35_999, satellites_visible=12,
        alt_ellipsoid=170_000, h_acc=1500, v_acc=2500, vel_acc=300, hdg_acc=1000, yaw=9000))
    put("attitude", m2, mavlink2.MAVLink_attitude_message(5000, 0.1, -0.2, 3.0, 0.01, 0.0, -0.05))
    put("vfr_hud", m2, mavlink2.MAVLink_vfr_hud_message(30.5, 28.25, 271, 64, 1500.25, -1.5))
    put("command_int", m2, mavlink2.MAVLink_command_int_message(
        1, 1, 6, 192, 0, 0, -1.0, 1.0, 0.0, float("nan"), 485_000_000, 22_500_000, 300.0))
    put("command_long", m2, mavlink2.MAVLink_command_long_message(
        1, 0, 511, 1, 33.0, 200000.0, 0.0, 0.0, 0.0, 0.0, 1.0))
    put("command_ack", m2, mavlink2.MAVLink_command_ack_message(511, 4, 255, -7, 255, 190))
    put("global_position_int", m2, mavlink2.MAVLink_global_position_int_message(
        123456, 485_000_000, 22_500_000, 1_000_500, 250_500, 5000, -100, 50, 9025))
    put("global_position_int_no_hdg", m2, mavlink2.MAVLink_global_position_int_message(
        1, 0, 0, 0, 0, 0, 0, 0, 65535))
    flags = 1 | 2 | 4 | 8 | 16 | 32 | 64 | 128 | 256 | 32768
    put("adsb_vehicle", m2, mavlink2.MAVLink_adsb_vehicle_message(
        0x4840D6, 485_000_000, 22_500_000, 1, 1_234_500, 9000, 5125, -250, b"KLM1023",
        2, 1, flags, 7700))
    put("adsb_vehicle_v1", m1, mavlink1.MAVLink_adsb_vehicle_message(
        0x3C6444, 480_000_000, 20_000_000, 0, 900_000, 18000, 4000, 0, b"DLH1", 1, 3, 1 | 2, 0))

    # Signed with the test's key.
    s = mavlink2.MAVLink(Sink(), 7, 8)
    s.signing.secret_key = bytes.fromhex(key_hex)
    s.signing.link_id = 5
    s.signing.timestamp = 123_456_789
    s.signing.sign_outgoing = True
    put("heartbeat_signed", s, mavlink2.MAVLink_heartbeat_message(**hb))
    put("attitude_signed", s, mavlink2.MAVLink_attitude_message(1, 0.5, 0.25, -1.0, 0.0, 0.0, 0.0))
    out["heartbeat_signed"]["timestamp"] = 123_456_789
    out["attitude_signed"]["timestamp"] = 123_456_790
    # Signed with another key.
    w = mavlink2.MAVLink(Sink(), 7, 8)
    w.signing.secret_key = bytes(32)
    w.signing.link_id = 5
    w.signing.timestamp = 999_999_999
    w.signing.sign_outgoing = True
    put("heartbeat_wrong_key", w, mavlink2.MAVLink_heartbeat_message(**hb))

    # A known message with bytes appended, as a newer dialect's extension fields would be.
    hb_msg = mavlink2.MAVLink_heartbeat_message(**hb)
    payload = struct.pack("<IBBBBB", 15, 1, 3, 0x89, 4, 3) + b"\x01\x02\x03\x04"
    out["heartbeat_tail"] = {"hex": frame_with(payload, 0, hb_msg.crc_extra).hex(),
                             "fields": fields(hb_msg)}
    # An incompat flag nobody defines.
    out["heartbeat_incompat_2"] = {"hex": frame_with(payload[:9], 0, hb_msg.crc_extra,
                                                     incompat=0x02).hex(), "fields": {}}
    out["heartbeat_compat_ff"] = {"hex": frame_with(payload[:9], 0, hb_msg.crc_extra,
                                                    compat=0xFF).hex(), "fields": fields(hb_msg)}
    print(json.dumps(out))


def consume():
    req = json.load(sys.stdin)
    key = bytes.fromhex(req["key"])
    decoded = {}
    for f in req["frames"]:
        dialect = mavlink1 if f.get("dialect") == "v10" else mavlink2
        mav = dialect.MAVLink(Sink(), 255, 190)
        if f.get("signed"):
            mav.signing.secret_key = key
            mav.signing.allow_unsigned_callback = None
        try:
            msg = mav.decode(bytearray(bytes.fromhex(f["hex"])))
            r = {"type": msg.get_type(), "fields": fields(msg),
                 "seq": msg.get_seq(), "src": [msg.get_srcSystem(), msg.get_srcComponent()]}
            if f.get("signed"):
                r["goodsig"] = mav.signing.goodsig_count
        except Exception as e:  # pymavlink raises MAVError (and struct.error) on bad input
            r = {"error": str(e)}
        decoded[f["name"]] = r
    specs = {}
    for msg_id in req.get("spec_ids", []):
        c2 = mavlink2.mavlink_map[msg_id]
        c1 = mavlink1.mavlink_map.get(msg_id)
        specs[str(msg_id)] = [c2.crc_extra, c1.unpacker.size if c1 else None, c2.unpacker.size,
                              c1.crc_extra if c1 else None]
    print(json.dumps({"decoded": decoded, "specs": specs}))


if __name__ == "__main__":
    if sys.argv[1] == "produce":
        produce(sys.argv[2])
    else:
        consume()
