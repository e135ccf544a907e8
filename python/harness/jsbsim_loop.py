"""Closed loops flown by JSBSim: the DMS (`vfrcas.Dms`) commanding a JSBSim ownship that
follows its commands, against intruders that are JSBSim aircraft too.

    python3 python/harness/jsbsim_loop.py [--out DIR] [SCENARIO ...]

The ownships (their controllers are in `jsbsim_airframes.py`):

- a Cessna 172 (`c172x`) on JSBSim's own heading and altitude hold, whose heading setpoint
  turns at `commanded_heading_rate_rad_s`;
- a T-6 Texan II (`t6texan2`) flying the paper's Section 6.1 and 6.2 geometries at the
  paper's speeds (75 and 60 m/s) and 60 degree bank, which a C172 cannot fly. JSBSim has no
  autopilot for it: a PID heading, altitude and airspeed hold of the harness follows the
  commanded heading rate (its bank limit 5 degrees above the bank the DMS plans with, so it
  can catch up a lag). Nothing is scaled. The DMS is configured as in the point-mass
  scenarios (`scenarios/paper-6-1-rsl.toml`, `paper-6-2-circle.toml`): `well_clear =
  "paper"`, the paper's manoeuvre style and times, the default UAV limits (60 degrees, a fast
  roll), and the T-6's stall speed (48 m/s), which at 6.2's 60 m/s limits the usable bank to
  50 degrees -- the T-6 is a stand-in that can fly the paper's numbers, not the paper's UAV;
  the intruder is another T-6 on the same PID hold, holding its heading;
- a J-3 Cub (`J3Cub`, 35 m/s) on the same PID hold, its DMS configured for it (30 degrees of
  bank, a slow roll, an 18 m/s stall);
- the F450 quadcopter at 12 m/s on a velocity controller of the harness, its DMS configured
  as a hovering ownship (`hover.enabled`): its resolutions are velocity moves
  (`hover.velocity_m_s`), not turns.

The intruders: the Schweizer SGS 1-26 glider gliding unpowered, the weather balloon rising,
a C172 on its autopilot, a T-6 on the PID hold.

For each scenario it writes `DIR/NAME.svg` (top view: the path flown, the path of an ideal
follower of the same commands, the intruder) and `DIR/NAME.json`, and prints a table:

- `min sep`: the closest horizontal approach flown (m), with the vertical distance then;
- `ideal sep`: the same encounter with the ownship an ideal follower of the published
  commands (a kinematic point that turns at exactly `commanded_heading_rate_rad_s`, or for
  the F450 flies exactly the commanded velocity), the prediction the DMS's plans are made on,
  flown against the same recorded intruder;
- `path dev`: the largest distance between the flown path and that ideal path while a
  manoeuvre (a move) is flown (m), and `max xtrk`, the largest cross-track distance from the
  original track that the DMS reported (m; for the F450, which has no track to return to,
  its largest distance east of its northbound line, flown).

Frames: a flat-earth local frame at the ownship's start, x north, y east, z up.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
from dataclasses import dataclass
from typing import Dict, List, Optional, Tuple

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))  # jsbsim_airframes beside it

import vfrcas  # noqa: E402
from jsbsim_airframes import (  # noqa: E402
    KT, aircraft, c172, f450, local, pid_aeroplane)

DMS_PERIOD_S = 0.2
H0_M = 1000.0

#: The C172's limits as the DMS plans with them: the autopilot's bank, a slower roll, the
#: clean stall speed.
C172_CONFIG = {
    "ownship": {
        "limits": {
            "max_bank_rad": math.radians(25.0),
            "max_bank_rate_rad_s": math.radians(15.0),
            "bank_time_constant_s": 1.0,
            "stall_speed_m_s": 24.0,
        }
    }
}

#: The J-3 Cub's: 30 degrees of bank on the harness's hold, a slow roll, its stall speed.
J3_CONFIG = {
    "ownship": {
        "limits": {
            "max_bank_rad": math.radians(30.0),
            "max_bank_rate_rad_s": math.radians(15.0),
            "bank_time_constant_s": 1.0,
            "stall_speed_m_s": 18.0,
        }
    }
}

#: The T-6's stall speed (JSBSim's `t6texan2` trims level at 50 m/s true at 1000 m, not at
#: 46): at the 60 m/s of Section 6.2 it limits the usable bank to 50 degrees (eq. 6), and a
#: 55 degree turn there is at the stall.
T6_STALL_M_S = 48.0

#: The paper's settings of `scenarios/paper-6-1-rsl.toml` and `paper-6-2-circle.toml`, with
#: the T-6's stall speed.
PAPER_6_1_CONFIG = {
    "well_clear": "paper",
    "manoeuvre": {"converging": "rsl", "style": "exaggerated", "manoeuvre_time_s": 50.0},
    "ownship": {"limits": {"stall_speed_m_s": T6_STALL_M_S}},
}
PAPER_6_2_CONFIG = {
    "well_clear": "paper",
    "manoeuvre": {"style": "exaggerated", "heading_rate_fraction": 0.8,
                  "manoeuvre_time_s": 40.0},
    "ownship": {"limits": {"stall_speed_m_s": T6_STALL_M_S}},
}

#: The F450 as a hovering ownship: below 15 m/s its resolutions are moves, of at most 14 m/s
#: (its cruise is 12), climbing or descending at most 2 m/s; its velocity loop's time
#: constant is about 1.5 s.
F450_CONFIG = {
    "hover": {"enabled": True, "below_speed_m_s": 15.0, "max_speed_m_s": 14.0,
              "max_vertical_speed_m_s": 2.0, "response_time_s": 1.5},
}


@dataclass
class Ownship:
    """An ownship: its airframe (`c172`, `t6texan2`, `J3Cub`, `F450`), its true airspeed (the
    C172 flies 100 kt calibrated), the DMS's configuration for it, and for the PID hold its
    bank limit (deg)."""

    model: str
    config: Dict
    speed_m_s: float = 0.0
    max_bank_deg: float = 0.0


OWNSHIPS = {
    "c172": Ownship("c172", C172_CONFIG),
    "t6_6_1": Ownship("t6texan2", PAPER_6_1_CONFIG, 75.0, 65.0),
    "t6_6_2": Ownship("t6texan2", PAPER_6_2_CONFIG, 60.0, 55.0),
    "j3": Ownship("J3Cub", J3_CONFIG, 35.0, 30.0),
    "f450": Ownship("F450", F450_CONFIG, 12.0),
}


@dataclass
class Intruder:
    """An intruder: its JSBSim model, where it starts relative to the ownship (north, east,
    up, m) -- or, with `meet_s`, on a collision course meeting the ownship then --, its heading
    (deg) and calibrated airspeed (kt) or true airspeed (m/s), its category, and what flies it
    (`pilot`: None for a glider or a balloon, "c172" for the C172's autopilot, "pid" for the
    harness's PID hold)."""

    model: str
    start_m: Tuple[float, float, float]
    heading_deg: float
    kts: float
    category: str
    pilot: Optional[str] = None
    tas_m_s: Optional[float] = None
    meet_s: Optional[float] = None


@dataclass
class Scenario:
    name: str
    what: str
    intruder: Intruder
    duration_s: float = 120.0
    #: the ownship's side by the rules: "right", "hold" (stand-on) or None (any)
    rules: Optional[str] = None
    ownship: str = "c172"
    #: the manoeuvre kind the paper flies in this geometry (`manoeuvre.kind`), if any
    paper_kind: Optional[str] = None


SCENARIOS: Dict[str, Scenario] = {
    s.name: s
    for s in [
        Scenario(
            "head_on_glider",
            "head-on with an SGS 1-26 glider, 300 m to the left of the nose",
            Intruder("SGS", (4000.0, -300.0, 0.0), 180.0, 55.0, "glider"),
            rules="right",
        ),
        Scenario(
            "converging_right_c172",
            "a C172 on its autopilot converging from the right, meeting in 45 s",
            Intruder("c172x", (2295.0, 2295.0, 0.0), 270.0, 100.0, "powered", pilot="c172"),
            rules="right",
        ),
        Scenario(
            "converging_left_c172",
            "a C172 on its autopilot converging from the left: the ownship stands on, then acts at its last resort",
            Intruder("c172x", (2295.0, -2295.0, 0.0), 90.0, 100.0, "powered", pilot="c172"),
            rules="hold",
        ),
        Scenario(
            "overtaking_glider",
            "overtaking an SGS 1-26 glider flying the same way 1200 m ahead",
            Intruder("SGS", (1200.0, 0.0, 0.0), 0.0, 50.0, "glider"),
            duration_s=150.0,
            rules="right",
        ),
        Scenario(
            "balloon",
            "a weather balloon 2500 m ahead rising through the ownship's level",
            Intruder("weather-balloon", (2500.0, 50.0, -300.0), 0.0, 0.0, "balloon"),
            rules="right",
        ),
        Scenario(
            "paper_6_1_t6",
            "the paper's Section 6.1: a T-6 at 75 m/s, a T-6 from the right at 75 m/s, meeting in 20 s (RSL)",
            Intruder("t6texan2", (0.0, 0.0, 0.0), 300.0, 0.0, "powered", pilot="pid",
                     tas_m_s=75.0, meet_s=20.0),
            duration_s=90.0, rules="right", ownship="t6_6_1", paper_kind="rsl",
        ),
        Scenario(
            "paper_6_2_t6",
            "the paper's Section 6.2: a T-6 at 60 m/s, a T-6 from the right at 75 m/s, meeting in 25 s (circle)",
            Intruder("t6texan2", (0.0, 0.0, 0.0), math.degrees(2 * math.pi - 0.89), 0.0,
                     "powered", pilot="pid", tas_m_s=75.0, meet_s=25.0),
            duration_s=70.0, rules="right", ownship="t6_6_2", paper_kind="circle",
        ),
        Scenario(
            "j3_head_on_glider",
            "a J-3 Cub head-on with an SGS 1-26 glider, 200 m to the left of the nose",
            Intruder("SGS", (3000.0, -200.0, 0.0), 180.0, 50.0, "glider"),
            duration_s=150.0, rules="right", ownship="j3",
        ),
        Scenario(
            "j3_converging_right_c172",
            "a J-3 Cub, a C172 on its autopilot converging from the right, meeting in 50 s",
            Intruder("c172x", (0.0, 0.0, 0.0), 270.0, 100.0, "powered", pilot="c172",
                     meet_s=50.0),
            duration_s=150.0, rules="right", ownship="j3",
        ),
        Scenario(
            "f450_glider_right",
            "the F450 at 12 m/s, an SGS 1-26 glider converging from the right, meeting in 60 s",
            Intruder("SGS", (0.0, 0.0, 0.0), 270.0, 0.0, "glider", tas_m_s=25.0, meet_s=60.0),
            duration_s=120.0, ownship="f450",
        ),
    ]
}


def start_of(it: Intruder, own_speed_m_s: float) -> Tuple[float, float, float]:
    """Where the intruder starts: `start_m`, or with `meet_s` the point from which its
    heading and true airspeed meet the northbound ownship then."""
    if it.meet_s is None:
        return it.start_m
    psi = math.radians(it.heading_deg)
    v = it.tas_m_s if it.tas_m_s is not None else tas_of(it.kts)
    return (own_speed_m_s * it.meet_s - v * math.cos(psi) * it.meet_s,
            -v * math.sin(psi) * it.meet_s, it.start_m[2])


def make_intruder(it: Intruder, own_speed_m_s: float):
    """The intruder's JSBSim model and the pilot to step (or None)."""
    n, e, dz = start_of(it, own_speed_m_s)
    if it.pilot == "c172":
        return c172(n, e, H0_M + dz, it.heading_deg, it.kts), None
    if it.pilot == "pid":
        return pid_aeroplane(it.model, n, e, H0_M + dz, it.heading_deg, it.tas_m_s,
                             math.radians(30.0))
    if it.tas_m_s is not None:
        return aircraft(it.model, n, e, H0_M + dz, it.heading_deg, tas_m_s=it.tas_m_s), None
    return aircraft(it.model, n, e, H0_M + dz, it.heading_deg, it.kts), None


def tas_of(kts: float) -> float:
    """The true airspeed (m/s) of a calibrated airspeed (kt) at H0_M, standard atmosphere."""
    return kts * KT / math.sqrt(0.9075)  # the density ratio at 1000 m


def run_until(fdm, t_s: float, pilot=None) -> None:
    dt = fdm["simulation/dt"]
    while fdm["simulation/sim-time-sec"] < t_s - 1e-9:
        if pilot is not None:
            pilot.step(dt)
        fdm.run()


def fly(name: str) -> Dict:
    """Flies one scenario; returns its result (see the module's doc) with the paths."""
    sc = SCENARIOS[name]
    os_ = OWNSHIPS[sc.ownship]
    pilot = None
    hover = os_.model == "F450"
    if os_.model == "c172":
        own = c172(0.0, 0.0, H0_M, 0.0, 100.0)
        own_speed = tas_of(100.0)
    elif hover:
        own, pilot = f450(0.0, 0.0, H0_M, 0.0, (os_.speed_m_s, 0.0))
        own_speed = os_.speed_m_s
    else:
        own, pilot = pid_aeroplane(os_.model, 0.0, 0.0, H0_M, 0.0, os_.speed_m_s,
                                   math.radians(os_.max_bank_deg))
        own_speed = os_.speed_m_s
    it = sc.intruder
    intr, intr_pilot = make_intruder(it, own_speed)
    dms = vfrcas.Dms(os_.config)
    setpoint = 0.0  # the heading setpoint, rad (continuous)
    ideal: Optional[List[float]] = None  # the ideal follower: [n, e, heading rad]
    flown, ideal_path, intr_path = [], [], []
    first_ra = None
    kinds: List[str] = []
    prev_move = None  # the F450's move in the previous cycle
    max_dev = 0.0
    max_xtrk = 0.0
    t = 0.0
    while t <= sc.duration_s + 1e-9:
        op, ov = local(own)
        ip, iv = local(intr)
        ownship = {"pos_m": op, "vel_m_s": ov}
        if hover:
            ownship["heading_rad"] = own["attitude/psi-rad"]
        out = dms.step(t, ownship,
                       [{"id": "B", "pos_m": ip, "vel_m_s": iv, "category": it.category}])
        ra = out["advisory"]["ra"]
        if first_ra is None and ra != "none":
            first_ra = (ra, out["advisory"]["rule"], out["advisory"]["alert_level"], t)
        m = out["manoeuvre"]
        gs = math.hypot(ov[0], ov[1])
        rate = 0.0
        cmd_v = None
        if hover:
            mv = out.get("hover")
            # between moves the F450 cruises north again
            cmd_v = tuple(mv["velocity_m_s"]) if mv else (os_.speed_m_s, 0.0, 0.0)
            # one entry per move: a new one after a cycle without, or a change of side
            if mv and (prev_move is None or prev_move["side"] != mv["side"]):
                kinds.append("move_" + mv["side"])
            prev_move = mv
            pilot.vel = cmd_v[:2]
            pilot.h += cmd_v[2] * DMS_PERIOD_S
            max_xtrk = max(max_xtrk, abs(op[1]))
            if mv is None:
                ideal = None
            elif ideal is None:
                ideal = [op[0], op[1], 0.0]
        else:
            if m is not None:
                rate = m["commanded_heading_rate_rad_s"]
                max_xtrk = max(max_xtrk, abs(m["cross_track_m"]))
                if not kinds or kinds[-1] != m["kind"]:
                    kinds.append(m["kind"])
                if ideal is None:
                    ideal = [op[0], op[1], math.atan2(ov[1], ov[0])]
                    setpoint = ideal[2]
            else:
                ideal = None
            # the rate follower: the heading setpoint turns at the commanded rate
            setpoint += rate * DMS_PERIOD_S
            if pilot is None:
                own["ap/heading_setpoint"] = math.degrees(setpoint) % 360.0
            else:
                pilot.psi, pilot.rate = setpoint, rate
        if ideal is not None:
            dev = math.hypot(op[0] - ideal[0], op[1] - ideal[1])
            max_dev = max(max_dev, dev)
            ideal_path.append((t, ideal[0], ideal[1]))
            advance(ideal, gs, rate, cmd_v)
        flown.append((t, op[0], op[1], op[2], gs, rate, cmd_v))
        intr_path.append((t, ip[0], ip[1], ip[2]))
        t = round(t + DMS_PERIOD_S, 9)
        run_until(own, t, pilot)
        run_until(intr, t, intr_pilot)
    sep = min(((math.hypot(a[1] - b[1], a[2] - b[2]), abs(a[3] - b[3]), a[0])
               for a, b in zip(flown, intr_path)))
    ideal_sep = ideal_separation(flown, intr_path)
    return {
        "name": name,
        "what": sc.what,
        "ownship": os_.model,
        "intruder_model": it.model,
        "first_advisory": first_ra,
        "rules": sc.rules,
        "manoeuvre_kinds": kinds,
        "paper_kind": sc.paper_kind,
        "min_separation_m": sep[0],
        "vertical_at_min_m": sep[1],
        "t_min_s": sep[2],
        "ideal_min_separation_m": ideal_sep,
        "max_path_deviation_m": max_dev,
        "max_cross_track_m": max_xtrk,
        "flown": flown,
        "ideal": ideal_path,
        "intruder": intr_path,
    }


def advance(p: List[float], gs: float, rate: float, cmd_v) -> None:
    """One DMS period of the ideal follower `p` = [n, e, heading]: a turn at `rate` at ground
    speed `gs`, or with `cmd_v` that horizontal velocity."""
    if cmd_v is not None:
        p[0] += cmd_v[0] * DMS_PERIOD_S
        p[1] += cmd_v[1] * DMS_PERIOD_S
        return
    mid = p[2] + 0.5 * rate * DMS_PERIOD_S
    p[0] += gs * math.cos(mid) * DMS_PERIOD_S
    p[1] += gs * math.sin(mid) * DMS_PERIOD_S
    p[2] += rate * DMS_PERIOD_S


def ideal_separation(flown, intr_path) -> float:
    """The closest horizontal approach of an ideal follower of the recorded commands (its
    ground speed the one flown) to the recorded intruder, m."""
    p = [flown[0][1], flown[0][2], 0.0]
    best = math.inf
    for (_, _, _, _, gs, rate, cmd_v), b in zip(flown, intr_path):
        best = min(best, math.hypot(p[0] - b[1], p[1] - b[2]))
        advance(p, gs, rate, cmd_v)
    return best


def svg(r: Dict) -> str:
    """A top view: north up, east right."""
    pts = [(p[1], p[2]) for p in r["flown"]] + [(p[1], p[2]) for p in r["intruder"]]
    pts += [(p[1], p[2]) for p in r["ideal"]]
    ns = [p[0] for p in pts]
    es = [p[1] for p in pts]
    span = max(max(ns) - min(ns), max(es) - min(es), 1.0) * 1.1
    cn, ce = (max(ns) + min(ns)) / 2, (max(es) + min(es)) / 2
    size = 520.0

    def xy(n, e):
        return (size / 2 + (e - ce) / span * size, size / 2 - (n - cn) / span * size)

    def line(path, colour, dash=""):
        d = " ".join(f"{x:.1f},{y:.1f}" for x, y in (xy(p[1], p[2]) for p in path))
        return (f'<polyline points="{d}" fill="none" stroke="{colour}" stroke-width="1.6"'
                f'{dash}/>')

    fr = r["first_advisory"]
    title = (f'{r["name"]}: min separation {r["min_separation_m"]:.0f} m flown, '
             f'{r["ideal_min_separation_m"]:.0f} m ideal; first advisory '
             f'{fr[0] if fr else "none"}')
    return "\n".join([
        f'<svg xmlns="http://www.w3.org/2000/svg" width="{size:.0f}" height="{size + 40:.0f}">',
        '<rect width="100%" height="100%" fill="white"/>',
        f'<text x="8" y="{size + 18:.0f}" font-family="sans-serif" font-size="12">{title}</text>',
        f'<text x="8" y="{size + 34:.0f}" font-family="sans-serif" font-size="11">'
        f'blue: {r["ownship"]} flown by JSBSim; dashed: ideal follower; red: {r["intruder_model"]} '
        f'(JSBSim); manoeuvres {"-".join(r["manoeuvre_kinds"]) or "none"}; north up, {span:.0f} m across</text>',
        line(r["flown"], "#1f4e9c"),
        *(line(seg, "#1f4e9c", ' stroke-dasharray="5,4"') for seg in segments(r["ideal"])),
        line(r["intruder"], "#c0392b"),
        "</svg>",
    ])


def segments(path) -> List[List]:
    """The ideal path cut where it restarts (one piece per manoeuvre or move flown)."""
    out: List[List] = []
    for p in path:
        if not out or p[0] - out[-1][-1][0] > 1.5 * DMS_PERIOD_S:
            out.append([])
        out[-1].append(p)
    return out


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", default="out/jsbsim")
    p.add_argument("scenarios", nargs="*", default=list(SCENARIOS))
    a = p.parse_args(argv)
    os.makedirs(a.out, exist_ok=True)
    print(f"{'scenario':26} {'first advisory':34} {'min sep m':>10} {'dz m':>6} "
          f"{'ideal sep m':>11} {'path dev m':>10} {'max xtrk m':>10}  manoeuvres")
    for name in a.scenarios:
        if name not in SCENARIOS:
            print(f"no scenario {name!r}; there are {', '.join(SCENARIOS)}", file=sys.stderr)
            return 2
        r = fly(name)
        with open(os.path.join(a.out, f"{name}.svg"), "w") as f:
            f.write(svg(r))
        with open(os.path.join(a.out, f"{name}.json"), "w") as f:
            json.dump(r, f)
        fr = r["first_advisory"]
        first = f"{fr[0]} {fr[1]} at {fr[3]:.0f} s" if fr else "none"
        print(f"{name:26} {first:34} {r['min_separation_m']:10.0f} "
              f"{r['vertical_at_min_m']:6.0f} {r['ideal_min_separation_m']:11.0f} "
              f"{r['max_path_deviation_m']:10.0f} {r['max_cross_track_m']:10.0f}  "
              f"{'-'.join(r['manoeuvre_kinds']) or 'none'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
