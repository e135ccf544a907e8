"""vfrcas as a BlueSky conflict-resolution method (`RESO VFRCAS`), and a headless comparison
with BlueSky's MVP and with no resolution at all.

    python3 python/harness/bluesky_reso.py [--modes vfrcas mvp off] [SCENARIO ...]

Importing this module registers the method: `RESO VFRCAS` then selects it in any BlueSky
session; copied into BlueSky's plugin folder it is a plugin (`PLUGIN LOAD VFRCAS`). Each aircraft runs its own DMS (one element of a
`vfrcas.Batch`) against every other aircraft; a DMS that flies a manoeuvre hands its
`commanded_heading_rad` to BlueSky's autopilot as the ASAS track (BlueSky turns at its own bank,
25 degrees by default, which the DMS is configured with), and a vertical escape's
`commanded_vertical_speed_m_s` as the ASAS vertical speed; the aircraft is back on its own
autopilot once the DMS has captured its original track again.

The aircraft: BlueSky's OpenAP performance has no light aircraft (its C172 is an E190, with a
140 kt minimum speed), so the scenarios fly E190s at 150-220 kt and 3000 ft. The volume:
BlueSky's default protected zone (5 NM / 1000 ft) is airliner en-route scale; BlueSky's zone is
set to vfrcas's default `small_uas` well clear, 2000 ft (0.33 NM) and 250 ft, for every mode:
BlueSky's conflicts and losses of separation are counted on the volume vfrcas keeps.

Reported per scenario and mode: conflicts and losses of separation (BlueSky's own detection,
unique pairs), the closest approach, the extra distance flown (the path length beyond the
progress made along the initial track, summed over the aircraft), the rules of the air at
each aircraft's first turn as the evaluation's independent judge (`vfrcas.judge`) sees it
(give-way aircraft that turned right; stand-on aircraft that turned at all), and wall time
per simulated hour.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from dataclasses import dataclass
from typing import Dict, List, Optional, Tuple

import numpy as np

import bluesky as bs
from bluesky.traffic.asas import ConflictResolution

import vfrcas

R_EARTH_M = 6371000.0
FT = 0.3048
NM = 1852.0
KT = NM / 3600.0
LAT0, LON0 = 52.0, 4.0
#: The aircraft type (see the module's doc).
ACTYPE = "E190"
#: The DMS plans with BlueSky's default bank.
BANK_DEG = 25.0
DMS_CONFIG = {"ownship": {"limits": {"max_bank_rad": math.radians(BANK_DEG)}}}
#: BlueSky's protected zone: the small-UAS well clear.
ZONE_NM = 609.6 / NM
ZONE_FT = 250.0


def init_plugin():
    """BlueSky's plugin entry point: with this file in BlueSky's plugin folder, `PLUGIN LOAD
    VFRCAS` then `RESO VFRCAS` (importing the module is enough to register the method)."""
    return {"plugin_name": "VFRCAS", "plugin_type": "sim"}


class Vfrcas(ConflictResolution):
    """`RESO VFRCAS`: every aircraft's own vfrcas DMS against all the others."""

    def __init__(self):
        super().__init__()
        self._batch: Optional[vfrcas.Batch] = None
        self._ids: List[str] = []
        #: each aircraft's first advisory that turns: (time, ra, rule, encounter)
        self.first_turn: Dict[str, Tuple[float, str, str, str]] = {}

    def reset(self):
        super().reset()
        self._batch = None
        self._ids = []
        self.first_turn = {}

    def update(self, conf, ownship, intruder):
        n = ownship.ntraf
        if n == 0:
            return
        ids = list(ownship.id)
        if self._batch is None:
            self._batch = vfrcas.Batch(n, n, DMS_CONFIG)
        elif ids != self._ids:
            # aircraft created or deleted: each keeps its DMS, a new one gets a fresh DMS
            where = {a: k for k, a in enumerate(self._ids)}
            self._batch.rearrange([where.get(a, -1) for a in ids])
        self._ids = ids
        lat0 = math.radians(LAT0)
        pos = np.stack([np.radians(ownship.lat - LAT0) * R_EARTH_M,
                        np.radians(ownship.lon - LON0) * R_EARTH_M * math.cos(lat0),
                        ownship.alt], axis=1)
        vel = np.stack([ownship.gsnorth, ownship.gseast, ownship.vs], axis=1)
        ipos = np.broadcast_to(pos, (n, n, 3)).copy()
        ipos[np.arange(n), np.arange(n)] = np.nan  # an aircraft is not its own intruder
        ivel = np.broadcast_to(vel, (n, n, 3)).copy()
        out = self._batch.step(bs.sim.simt, pos, vel, ipos, ivel, intruder_ids=ids)
        if out.errors:
            raise RuntimeError("; ".join(out.errors))
        cmd = ~np.isnan(out.commanded_heading_rad)
        self.active[:] = cmd
        self.trk = np.where(cmd, np.degrees(out.commanded_heading_rad) % 360.0, ownship.ap.trk)
        self.tas = ownship.ap.tas.copy()
        # a vertical escape's climb or descent (NaN without one), towards an altitude a minute
        # of it away, for as long as it is commanded
        vz = out.commanded_vertical_speed_m_s
        climb = cmd & ~np.isnan(vz)
        self.vs = np.where(climb, vz, ownship.ap.vs)
        self.alt = np.where(climb, ownship.alt + np.nan_to_num(vz) * 60.0, ownship.ap.alt)
        ras, rules, encs = out.names("ra"), out.names("rule"), out.names("encounter")
        for i in np.nonzero(cmd)[0]:
            if ids[i] not in self.first_turn:
                self.first_turn[ids[i]] = (bs.sim.simt, ras[i], rules[i], encs[i])


@dataclass
class Aircraft:
    id: str
    north_m: float
    east_m: float
    heading_deg: float
    kts: float


def ll(north_m: float, east_m: float) -> Tuple[float, float]:
    return (LAT0 + math.degrees(north_m / R_EARTH_M),
            LON0 + math.degrees(east_m / (R_EARTH_M * math.cos(math.radians(LAT0)))))


def meeting(heading_deg: float, kts: float, t_s: float, at=(0.0, 0.0), offset_m=0.0):
    """Where an aircraft starts so that it is at `at` (plus `offset_m` to its right) in t_s."""
    h = math.radians(heading_deg)
    v = kts * KT
    n = at[0] - v * t_s * math.cos(h) - offset_m * math.sin(h)
    e = at[1] - v * t_s * math.sin(h) + offset_m * math.cos(h)
    return n, e


def pair(h1, v1, h2, v2, t_s, offset_m=0.0):
    a = meeting(h1, v1, t_s)
    b = meeting(h2, v2, t_s, offset_m=offset_m)
    return [Aircraft("A1", *a, h1, v1), Aircraft("A2", *b, h2, v2)]


def circle(n: int, radius_m: float, kts: float) -> List[Aircraft]:
    out = []
    for k in range(n):
        b = 2 * math.pi * k / n
        out.append(Aircraft(f"S{k}", radius_m * math.cos(b), radius_m * math.sin(b),
                            (math.degrees(b) + 180.0) % 360.0, kts))
    return out


def random_traffic(n: int, side_m: float, seed: int) -> List[Aircraft]:
    rng = np.random.default_rng(seed)
    return [Aircraft(f"R{k}", *rng.uniform(-side_m / 2, side_m / 2, 2),
                     float(rng.uniform(0, 360)), float(rng.uniform(150, 220)))
            for k in range(n)]


#: name -> (aircraft, simulated seconds)
SCENARIOS = {
    "head_on": (pair(0, 150, 180, 150, 120, offset_m=60.0), 300.0),
    "crossing": (pair(0, 150, 270, 150, 120), 300.0),
    "overtaking": ([Aircraft("A1", -3000.0, 0.0, 0.0, 220.0),
                    Aircraft("A2", 0.0, 40.0, 0.0, 150.0)], 300.0),
    "super_conflict_8": (circle(8, 8000.0, 150.0), 400.0),
    "random_20": (random_traffic(20, 30000.0, 1), 600.0),
    "random_40": (random_traffic(40, 30000.0, 2), 600.0),
}

_started = False


def start() -> None:
    global _started
    if not _started:
        bs.init(mode="sim", detached=True)
        _started = True


def judge(a: Aircraft, others: List[Aircraft], pos: Dict[str, Tuple[float, float, float]],
          t_s: float) -> Optional[str]:
    """The rules' duty of `a` at `t_s` towards the aircraft that comes closest to it flying
    straight from there, by the evaluation's independent judge (`vfrcas.judge`, SERA.3210,
    written from the rules and not from the DMS): `give_way` (head-on, converging from the
    right, overtaking) or `stand_on` (converging from the left, overtaken); None without a
    closing neighbour or when the rules give no duty."""
    def vel(h_deg: float, kts: float) -> np.ndarray:
        return np.array([math.cos(math.radians(h_deg)), math.sin(math.radians(h_deg))]) * kts * KT

    n0, e0, h0 = pos[a.id]
    va = vel(h0, a.kts)
    best = None
    for b in others:
        if b.id == a.id:
            continue
        n1, e1, h1 = pos[b.id]
        vb = vel(h1, b.kts)
        d = np.array([n1 - n0, e1 - e0])
        dv = vb - va
        t = max(0.0, -float(d @ dv) / max(float(dv @ dv), 1e-9))
        miss = float(np.linalg.norm(d + dv * t))
        if t > 0 and (best is None or miss < best[0]):
            best = (miss, b, vb)
    if best is None:
        return None
    _, b, vb = best
    n1, e1, _ = pos[b.id]
    verdict = vfrcas.judge({"pos_m": [n0, e0, 0.0], "vel_m_s": [va[0], va[1], 0.0]},
                           {"pos_m": [n1, e1, 0.0], "vel_m_s": [vb[0], vb[1], 0.0]})
    if verdict in ("head_on", "give_way", "overtaking"):
        return "give_way"
    if verdict in ("stand_on", "overtaken"):
        return "stand_on"
    return None


def run(name: str, mode: str) -> Dict:
    """Flies one scenario headless with `mode` ("vfrcas", "mvp" or "off")."""
    start()
    aircraft, duration = SCENARIOS[name]
    bs.sim.reset()
    bs.sim.step()  # the reset takes effect here: what is stacked before it is undone
    bs.stack.stack("ASAS ON")
    bs.stack.stack({"vfrcas": "RESO VFRCAS", "mvp": "RESO MVP", "off": "RESO OFF"}[mode])
    for a in aircraft:
        lat, lon = ll(a.north_m, a.east_m)
        bs.stack.stack(f"CRE {a.id} {ACTYPE} {lat:.7f} {lon:.7f} {a.heading_deg:.2f} 3000 {a.kts:.1f}")
    bs.stack.process()
    # the zone (as ZONER and ZONEDH would set it: stacked here they came too late)
    bs.traf.cd.setrpz(ZONE_NM)
    bs.traf.cd.sethpz(ZONE_FT)
    bs.sim.step()
    cd = bs.traf.cd
    want = {"vfrcas": Vfrcas, "mvp": "MVP", "off": ConflictResolution}[mode]
    got = ConflictResolution.selected()
    if got is not want and getattr(got, "__name__", "") != want:
        raise RuntimeError(f"{name}: RESO selected {got.__name__}, not {mode}")
    if bs.traf.ntraf != len(aircraft) or not np.allclose(cd.rpz, ZONE_NM * NM, rtol=1e-3):
        raise RuntimeError(f"{name}: {bs.traf.ntraf} aircraft, zone {cd.rpz} m: not set up")
    lat0 = math.radians(LAT0)

    def positions():
        t = bs.traf
        return {t.id[i]: (math.radians(t.lat[i] - LAT0) * R_EARTH_M,
                          math.radians(t.lon[i] - LON0) * R_EARTH_M * math.cos(lat0), t.trk[i])
                for i in range(t.ntraf)}

    start_pos = positions()
    path = {k: 0.0 for k in start_pos}
    last = dict(start_pos)
    turned: Dict[str, Tuple[float, float, Dict]] = {}
    closest = math.inf
    t0 = time.perf_counter()
    while bs.sim.simt < duration:
        bs.sim.step()
        p = positions()
        for k, (n, e, h) in p.items():
            path[k] += math.hypot(n - last[k][0], e - last[k][1])
            d = (h - start_pos[k][2] + 540.0) % 360.0 - 180.0
            if k not in turned and abs(d) > 5.0:
                turned[k] = (bs.sim.simt, d, dict(last))
        last = p
        xs = np.array([[v[0], v[1]] for v in p.values()])
        if len(xs) > 1:
            dd = np.linalg.norm(xs[:, None, :] - xs[None, :, :], axis=2)
            dd[np.arange(len(xs)), np.arange(len(xs))] = np.inf
            closest = min(closest, float(dd.min()))
    wall = time.perf_counter() - t0
    extra_by = {}
    for k, (n0, e0, h0) in start_pos.items():
        n1, e1, _ = last[k]
        along = (n1 - n0) * math.cos(math.radians(h0)) + (e1 - e0) * math.sin(math.radians(h0))
        extra_by[k] = path[k] - along
    extra = sum(extra_by.values())
    gw_right = gw = so = so_turned = 0
    for a in aircraft:
        if a.id in turned:
            t, d, where = turned[a.id]
            duty = judge(a, aircraft, where, t)
        else:
            d, duty = 0.0, None
        if duty == "give_way":
            gw += 1
            gw_right += d > 0
        elif duty == "stand_on":
            so += 1
            so_turned += 1
    return {
        "scenario": name,
        "mode": mode,
        "aircraft": len(aircraft),
        "conflicts": len(cd.confpairs_all),
        "losses": len(cd.lospairs_all),
        "closest_m": closest,
        "extra_distance_km": extra / 1000.0,
        "turned": len(turned),
        "give_way_turns": gw,
        "give_way_right": gw_right,
        "stand_on_turns": so_turned,
        "wall_s_per_sim_hour": wall / duration * 3600.0,
        "extra_distance_by_aircraft_m": extra_by,
        "first_turns": getattr(ConflictResolution.selected(), "first_turn", None)
        if mode == "vfrcas" else None,
    }


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--modes", nargs="+", default=["off", "mvp", "vfrcas"])
    p.add_argument("scenarios", nargs="*", default=list(SCENARIOS))
    a = p.parse_args(argv)
    for s in a.scenarios:
        if s not in SCENARIOS:
            print(f"no scenario {s!r}; there are {', '.join(SCENARIOS)}", file=sys.stderr)
            return 2
    print("| scenario | mode | aircraft | conflicts | losses of separation | closest m | "
          "extra distance km | first turns: give-way right / give-way | stand-on turns | "
          "wall s per sim hour |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for s in a.scenarios:
        for m in a.modes:
            r = run(s, m)
            print(f"| {s} | {m} | {r['aircraft']} | {r['conflicts']} | {r['losses']} | "
                  f"{r['closest_m']:.0f} | {r['extra_distance_km']:.2f} | "
                  f"{r['give_way_right']} / {r['give_way_turns']} | {r['stand_on_turns']} | "
                  f"{r['wall_s_per_sim_hour']:.0f} |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
