"""Closed loops flown by JSBSim: the DMS (`vfrcas.Dms`) commanding a Cessna 172 whose own
autopilot (JSBSim's `c172x` heading and altitude hold) follows `commanded_heading_rate_rad_s`,
against intruders that are JSBSim aircraft too: the Schweizer SGS 1-26 glider, the weather
balloon, and another C172 on its autopilot.

    python3 python/harness/jsbsim_loop.py [--out DIR] [SCENARIO ...]

For each scenario it writes `DIR/NAME.svg` (top view: the path flown, the path of an ideal
follower of the same commands, the intruder) and `DIR/NAME.json`, and prints a table:

- `min sep`: the closest horizontal approach flown (m), with the vertical distance then;
- `ideal sep`: the same encounter with the ownship an ideal follower of the published
  commands (a kinematic point that turns at exactly `commanded_heading_rate_rad_s`), the
  prediction the DMS's plans are made on, flown against the same recorded intruder;
- `path dev`: the largest distance between the flown path and that ideal path while a
  manoeuvre is flown (m), and `max xtrk`, the largest cross-track distance from the
  original track that the DMS reported (m).

The ownship's DMS is configured for the airframe: the C172 autopilot banks up to about 25
degrees (`ownship.limits.max_bank_rad`), its roll is slower than a UAV's, and it stalls at 24
m/s clean. Frames: a flat-earth local frame at the ownship's start, x north, y east, z up.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import tempfile
from dataclasses import dataclass
from typing import Dict, List, Optional, Tuple

import jsbsim

import vfrcas

FT = 0.3048
KT = 1852.0 / 3600.0
R_EARTH_M = 6371000.0
LAT0, LON0 = 47.0, 8.0
DMS_PERIOD_S = 0.2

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


@dataclass
class Intruder:
    """An intruder: its JSBSim model, where it starts relative to the ownship (north, east,
    up, m), its heading (deg) and calibrated airspeed (kt), its category, and for a powered one
    whether it holds heading and altitude on its autopilot."""

    model: str
    start_m: Tuple[float, float, float]
    heading_deg: float
    kts: float
    category: str
    autopilot: bool = False


@dataclass
class Scenario:
    name: str
    what: str
    intruder: Intruder
    duration_s: float = 120.0
    #: the ownship's side by the rules: "right", "hold" (stand-on) or None (any)
    rules: Optional[str] = None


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
            Intruder("c172x", (2295.0, 2295.0, 0.0), 270.0, 100.0, "powered", autopilot=True),
            rules="right",
        ),
        Scenario(
            "converging_left_c172",
            "a C172 on its autopilot converging from the left: the ownship stands on, then acts at its last resort",
            Intruder("c172x", (2295.0, -2295.0, 0.0), 90.0, 100.0, "powered", autopilot=True),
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
    ]
}


def to_latlon(north_m: float, east_m: float) -> Tuple[float, float]:
    lat = LAT0 + math.degrees(north_m / R_EARTH_M)
    lon = LON0 + math.degrees(east_m / (R_EARTH_M * math.cos(math.radians(LAT0))))
    return lat, lon


def local(fdm) -> Tuple[List[float], List[float]]:
    """Position (north, east, up m) and velocity (m/s) of a JSBSim aircraft in the frame."""
    lat = fdm["position/lat-geod-deg"]
    lon = fdm["position/long-gc-deg"]
    n = math.radians(lat - LAT0) * R_EARTH_M
    e = math.radians(lon - LON0) * R_EARTH_M * math.cos(math.radians(LAT0))
    pos = [n, e, fdm["position/h-sl-ft"] * FT]
    vel = [fdm["velocities/v-north-fps"] * FT, fdm["velocities/v-east-fps"] * FT,
           -fdm["velocities/v-down-fps"] * FT]
    return pos, vel


def aircraft(model: str, north_m: float, east_m: float, h_m: float, heading_deg: float,
             kts: float):
    fdm = jsbsim.FGFDMExec(None)
    fdm.set_debug_level(0)
    # the c172x asks for a CSV log: into the temporary folder, not the working directory
    fdm.set_output_path(tempfile.gettempdir())
    if not fdm.load_model(model):
        raise RuntimeError(f"JSBSim has no model {model}")
    fdm.disable_output()
    lat, lon = to_latlon(north_m, east_m)
    fdm["ic/h-sl-ft"] = h_m / FT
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


def run_until(fdm, t_s: float) -> None:
    while fdm["simulation/sim-time-sec"] < t_s - 1e-9:
        fdm.run()


def fly(name: str) -> Dict:
    """Flies one scenario; returns its result (see the module's doc) with the paths."""
    sc = SCENARIOS[name]
    h0 = 1000.0
    own = c172(0.0, 0.0, h0, 0.0, 100.0)
    it = sc.intruder
    n, e, dz = it.start_m
    if it.autopilot:
        intr = c172(n, e, h0 + dz, it.heading_deg, it.kts)
    else:
        intr = aircraft(it.model, n, e, h0 + dz, it.heading_deg, it.kts)
    dms = vfrcas.Dms(C172_CONFIG)
    setpoint = 0.0  # the autopilot's heading setpoint, rad (continuous)
    ideal: Optional[List[float]] = None  # the ideal follower: [n, e, heading rad]
    flown, ideal_path, intr_path, ras = [], [], [], []
    first_ra = None
    max_dev = 0.0
    max_xtrk = 0.0
    t = 0.0
    while t <= sc.duration_s + 1e-9:
        op, ov = local(own)
        ip, iv = local(intr)
        out = dms.step(t, {"pos_m": op, "vel_m_s": ov},
                       [{"id": "B", "pos_m": ip, "vel_m_s": iv, "category": it.category}])
        ra = out["advisory"]["ra"]
        if first_ra is None and ra != "none":
            first_ra = (ra, out["advisory"]["rule"], out["advisory"]["alert_level"], t)
        ras.append(ra)
        m = out["manoeuvre"]
        if m is not None:
            rate = m["commanded_heading_rate_rad_s"]
            max_xtrk = max(max_xtrk, abs(m["cross_track_m"]))
            if ideal is None:
                ideal = [op[0], op[1], math.atan2(ov[1], ov[0])]
                setpoint = ideal[2]
        else:
            rate = 0.0
            ideal = None
        # the rate follower: the autopilot's setpoint turns at the commanded rate
        setpoint += rate * DMS_PERIOD_S
        own["ap/heading_setpoint"] = math.degrees(setpoint) % 360.0
        gs = math.hypot(ov[0], ov[1])
        if ideal is not None:
            dev = math.hypot(op[0] - ideal[0], op[1] - ideal[1])
            max_dev = max(max_dev, dev)
            ideal_path.append((t, ideal[0], ideal[1]))
            mid = ideal[2] + 0.5 * rate * DMS_PERIOD_S
            ideal[0] += gs * math.cos(mid) * DMS_PERIOD_S
            ideal[1] += gs * math.sin(mid) * DMS_PERIOD_S
            ideal[2] += rate * DMS_PERIOD_S
        flown.append((t, op[0], op[1], op[2], gs, rate))
        intr_path.append((t, ip[0], ip[1], ip[2]))
        t = round(t + DMS_PERIOD_S, 9)
        run_until(own, t)
        run_until(intr, t)
    sep = min(((math.hypot(a[1] - b[1], a[2] - b[2]), abs(a[3] - b[3]), a[0])
               for a, b in zip(flown, intr_path)))
    ideal_sep = ideal_separation(flown, intr_path)
    return {
        "name": name,
        "what": sc.what,
        "first_advisory": first_ra,
        "rules": sc.rules,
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


def ideal_separation(flown, intr_path) -> float:
    """The closest horizontal approach of an ideal follower of the recorded commands (its
    ground speed the one flown) to the recorded intruder, m."""
    n, e = flown[0][1], flown[0][2]
    psi = 0.0
    best = math.inf
    for (t, _, _, _, gs, rate), b in zip(flown, intr_path):
        best = min(best, math.hypot(n - b[1], e - b[2]))
        mid = psi + 0.5 * rate * DMS_PERIOD_S
        n += gs * math.cos(mid) * DMS_PERIOD_S
        e += gs * math.sin(mid) * DMS_PERIOD_S
        psi += rate * DMS_PERIOD_S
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
        f'blue: C172 flown by JSBSim; dashed: ideal follower; red: {r["name"].split("_")[-1]} '
        f'(JSBSim); north up, {span:.0f} m across</text>',
        line(r["flown"], "#1f4e9c"),
        line(r["ideal"], "#1f4e9c", ' stroke-dasharray="5,4"') if r["ideal"] else "",
        line(r["intruder"], "#c0392b"),
        "</svg>",
    ])


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", default="out/jsbsim")
    p.add_argument("scenarios", nargs="*", default=list(SCENARIOS))
    a = p.parse_args(argv)
    os.makedirs(a.out, exist_ok=True)
    print(f"{'scenario':24} {'first advisory':34} {'min sep m':>10} {'dz m':>6} "
          f"{'ideal sep m':>11} {'path dev m':>10} {'max xtrk m':>10}")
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
        print(f"{name:24} {first:34} {r['min_separation_m']:10.0f} "
              f"{r['vertical_at_min_m']:6.0f} {r['ideal_min_separation_m']:11.0f} "
              f"{r['max_path_deviation_m']:10.0f} {r['max_cross_track_m']:10.0f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
