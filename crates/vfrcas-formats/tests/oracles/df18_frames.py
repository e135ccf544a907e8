"""Builds the DF18 and TC 20 test frames of `tests/modes_df18.rs` and prints what two
independent decoders say of them: rs1090 0.7.0 (pip `rs1090`) and pyModeS 3.6.1 (pip
`pyModeS`). Run: python3 crates/vfrcas-formats/tests/oracles/df18_frames.py

The ME fields are those of The 1090 MHz Riddle's examples (the KLM1023 identification, the
40621D even position, the 485020 velocity), with the control field, the IMF bit or the type
code changed and the parity recomputed."""
import json

import pyModeS
import rs1090

GEN = 0x1FFF409  # the Mode S parity generator, 25 bits


def crc24(data: bytes) -> int:
    reg = int.from_bytes(data, "big") << 24
    n = len(data) * 8 + 24
    for i in range(n - 1, 23, -1):
        if reg >> i & 1:
            reg ^= GEN << (i - 24)
    return reg & 0xFFFFFF


def squitter(df: int, cf: int, aa: int, me: int) -> str:
    body = bytes([(df << 3) | cf]) + aa.to_bytes(3, "big") + me.to_bytes(7, "big")
    return (body + crc24(body).to_bytes(3, "big")).hex().upper()


def set_me_bit(me: int, bit: int) -> int:  # 1-based from the first ME bit
    return me | 1 << (56 - bit)


IDENT = 0x202CC371C32CE0
POS_EVEN = 0x58C382D690C8AC
VELOCITY = 0x99440994083817
TC20 = (20 << 51) | (POS_EVEN & ((1 << 51) - 1))

FRAMES = {
    "cf1_position": squitter(18, 1, 0x40621D, POS_EVEN),
    "cf5_ident": squitter(18, 5, 0x4840D6, IDENT),
    "cf2_position_imf0": squitter(18, 2, 0x40621D, POS_EVEN),
    "cf2_position_imf1": squitter(18, 2, 0x40621D, set_me_bit(POS_EVEN, 8)),
    "cf6_velocity_imf1": squitter(18, 6, 0x485020, set_me_bit(VELOCITY, 9)),
    "cf6_velocity_imf0": squitter(18, 6, 0x485020, VELOCITY),
    "cf0_ident": squitter(18, 0, 0x4840D6, IDENT),
    "tc20_position": squitter(17, 5, 0x40621D, TC20),
}

if __name__ == "__main__":
    for name, frame in FRAMES.items():
        rs = rs1090.decode(frame)
        pms = pyModeS.decode(frame)
        keep = ("df", "tisb", "icao24", "bds", "altitude", "source", "callsign", "groundspeed", "track", "vertical_rate")
        print(name, frame)
        print("  rs1090 ", json.dumps({k: rs[k] for k in keep if k in rs}))
        print("  pyModeS", json.dumps({k: pms.get(k) for k in ("df", "icao", "typecode", "altitude", "callsign", "groundspeed", "track", "vertical_rate") if pms.get(k) is not None}))
