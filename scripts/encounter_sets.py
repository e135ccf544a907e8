#!/usr/bin/env python3
"""Write encounter sets in the MIT LL pairing tool's text format, for closed-loop harnesses
that fly `vfrcas advise` from encounter files (such as the team's `advise_eval.py`).

Usage: encounter_sets.py {straight,turning} OUT_DIR [--n N] [--seed S]

Every file holds one encounter: OWNSHIP and INTRUDER rows every 1 s (east, north, alt in ft;
trk in rad clockwise from north; gs and vs in ft/s; time in s), both aircraft level.

- straight: both fly straight; the closest approach comes 45-90 s after the start, with a
  horizontal miss of 0-600 m and a vertical one of -90 to +90 m, from any relative course.
- turning: the intruder flies another heading first and turns (1.5-3 deg/s, 30-120 degrees,
  either way) onto a straight leg that passes 0-300 m from the ownship; the turn ends
  15-60 s before the closest approach, which comes 60-100 s after the start, and at every
  1 s row until it ends the two are at least 1 km apart (the conflict is made by the turn).

The ownship flies 30-70 m/s, the intruder 20-100 m/s; each file runs 30 s past the closest
approach. Only the standard library is used, and a seed gives the same files everywhere.
"""
import argparse
import math
import os
import random

FT = 0.3048
AFTER_CPA_S = 30


def row(name, t, e, n, z, trk, gs):
    return "%s, %.3f, %.3f, %.3f, %.4f, %.3f, 0.000, %.1f" % (
        name, e / FT, n / FT, z / FT, trk % (2 * math.pi), gs / FT, t)


def velocities(rng):
    """The two aircraft's speeds and headings, and their velocities (east, north), m/s; `None`
    when their relative speed is under 3 m/s."""
    vo, vi = rng.uniform(30, 70), rng.uniform(20, 100)
    ho, hi = rng.uniform(0, 2 * math.pi), rng.uniform(0, 2 * math.pi)
    own = (vo, ho, vo * math.sin(ho), vo * math.cos(ho))
    intr = (vi, hi, vi * math.sin(hi), vi * math.cos(hi))
    if math.hypot(intr[2] - own[2], intr[3] - own[3]) < 3.0:
        return None
    return own, intr


def meeting(rng, own, intr, t_cpa, max_miss_m):
    """Where the intruder is at the closest approach (east, north, m): `miss` across the
    relative velocity from the ownship; with the vertical miss and the ownship's altitude, m."""
    miss = rng.uniform(0, max_miss_m) * rng.choice((-1, 1))
    dz = rng.uniform(-90, 90)
    z0 = rng.uniform(300, 900)
    re, rn = intr[2] - own[2], intr[3] - own[3]
    vr = math.hypot(re, rn)
    return (own[2] * t_cpa + miss * rn / vr, own[3] * t_cpa - miss * re / vr), dz, z0


def straight(rng):
    """(ownship rows, intruder rows, duration) of one straight encounter: rows as functions
    of t giving (east, north, alt, trk, gs) in m, rad, m/s."""
    pair = velocities(rng)
    if pair is None:
        return None
    (vo, ho, oe, on), (vi, hi, ie, in_) = pair
    t_cpa = rng.uniform(45, 90)
    (pe, pn), dz, z0 = meeting(rng, pair[0], pair[1], t_cpa, 600)

    def own(t):
        return oe * t, on * t, z0, ho, vo

    def intr(t):
        return pe + ie * (t - t_cpa), pn + in_ * (t - t_cpa), z0 + dz, hi, vi

    return own, intr, int(math.ceil(t_cpa)) + AFTER_CPA_S


def turning(rng):
    """One encounter whose intruder turns onto its final leg 15-60 s before the closest
    approach."""
    pair = velocities(rng)
    if pair is None:
        return None
    (vo, ho, oe, on), (vi, hf, ie, in_) = pair
    t_cpa = rng.uniform(60, 100)
    final_s = rng.uniform(15, 60)
    rate = math.radians(rng.uniform(1.5, 3.0)) * rng.choice((-1, 1))
    change = math.radians(rng.uniform(30, 120))
    turn_s = change / abs(rate)
    t_end = t_cpa - final_s
    t_start = t_end - turn_s
    if t_start < 5.0:
        return None
    (pe, pn), dz, z0 = meeting(rng, pair[0], pair[1], t_cpa, 300)
    # the end of the turn, and the turn's centre (heading rate `rate`, clockwise positive)
    ee, en = pe - ie * final_s, pn - in_ * final_s
    radius = vi / abs(rate)
    side = 1 if rate > 0 else -1
    # the centre is to the right of the track for a right (clockwise) turn
    ce, cn = ee + side * radius * math.cos(hf), en - side * radius * math.sin(hf)
    h0 = hf - rate * turn_s

    def on_turn(t):
        h = hf - rate * (t_end - t)
        return ce - side * radius * math.cos(h), cn + side * radius * math.sin(h), h

    se, sn, _ = on_turn(t_start)

    def own(t):
        return oe * t, on * t, z0, ho, vo

    def intr(t):
        if t >= t_end:
            return ee + ie * (t - t_end), en + in_ * (t - t_end), z0 + dz, hf, vi
        if t >= t_start:
            e, n, h = on_turn(t)
            return e, n, z0 + dz, h, vi
        dt = t - t_start
        return se + vi * math.sin(h0) * dt, sn + vi * math.cos(h0) * dt, z0 + dz, h0, vi

    # the conflict is made by the turn: at the rows before it ends the two are 1 km apart
    for t in range(int(t_end) + 1):
        (e, n, *_), (oe_t, on_t, *_) = intr(t), own(t)
        if math.hypot(e - oe_t, n - on_t) < 1000.0:
            return None
    return own, intr, int(math.ceil(t_cpa)) + AFTER_CPA_S


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("kind", choices=["straight", "turning"])
    ap.add_argument("out_dir")
    ap.add_argument("--n", type=int, default=2000)
    ap.add_argument("--seed", type=int, default=2026)
    a = ap.parse_args()
    rng = random.Random(f"{a.kind}-{a.seed}")
    make = straight if a.kind == "straight" else turning
    os.makedirs(a.out_dir, exist_ok=True)
    k = 0
    while k < a.n:
        enc = make(rng)
        if enc is None:
            continue
        k += 1
        own, intr, duration = enc
        lines = ["NAME, east, north, alt, trk, gs, vs, time",
                 "unitless, [ft], [ft], [ft], [rad], [ftps], [ftps], [s]"]
        for t in range(duration + 1):
            lines.append(row("OWNSHIP", t, *own(t)))
            lines.append(row("INTRUDER", t, *intr(t)))
        with open(os.path.join(a.out_dir, f"{k}.txt"), "w") as f:
            f.write("\n".join(lines) + "\n")
    print(f"{a.n} {a.kind} encounters in {a.out_dir}")


if __name__ == "__main__":
    main()
