"""`scripts/encounter_sets.py`: the encounter files it writes hold what its help says, judged
from the rows alone, and `vfrcas eval --recorded` flies them."""

import json
import math
import subprocess
import sys

from conftest import ROOT

SCRIPT = ROOT / "scripts" / "encounter_sets.py"
FT = 0.3048


def write(kind, out, n=40, seed=5):
    subprocess.run([sys.executable, str(SCRIPT), kind, str(out), "--n", str(n), "--seed", str(seed)],
                   check=True, capture_output=True)
    return sorted(out.glob("*.txt"), key=lambda p: int(p.stem))


def rows(path):
    """{name: [(t, east, north, alt, trk, gs)]} in m, rad, m/s."""
    tracks = {}
    for line in path.read_text().splitlines()[2:]:
        f = [x.strip() for x in line.split(",")]
        e, n, z, trk, gs, vs, t = (float(x) for x in f[1:8])
        assert vs == 0.0
        tracks.setdefault(f[0], []).append((t, e * FT, n * FT, z * FT, trk, gs * FT))
    return tracks["OWNSHIP"], tracks["INTRUDER"]


def closest(own, intr, sub=20):
    """(time, horizontal distance, vertical distance) of the closest approach, the 1 s rows
    linearly interpolated `sub` times per second."""
    best = (math.inf, None, None)
    for k in range(len(own) - 1):
        for j in range(sub):
            f = j / sub
            pe = [a + (b - a) * f for a, b in zip(own[k][1:4], own[k + 1][1:4])]
            pi = [a + (b - a) * f for a, b in zip(intr[k][1:4], intr[k + 1][1:4])]
            d = math.hypot(pi[0] - pe[0], pi[1] - pe[1])
            if d < best[0]:
                best = (d, own[k][0] + f, abs(pi[2] - pe[2]))
    return best[1], best[0], best[2]


def wrap(a):
    return (a + math.pi) % (2 * math.pi) - math.pi


def steps_match_speed_and_track(track):
    """Each 1 s step is as long as the ground speed and goes the way of its rows' tracks: the
    mean of the two (the chord of a turn), within half their difference (a step the turn
    begins or ends in), at one altitude."""
    for a, b in zip(track, track[1:]):
        de, dn = b[1] - a[1], b[2] - a[2]
        assert abs(math.hypot(de, dn) - a[5]) < 0.02 * a[5] + 0.01, (a, b)
        turn = wrap(b[4] - a[4])
        mean = a[4] + 0.5 * turn
        assert abs(wrap(math.atan2(de, dn) - mean)) < 0.5 * abs(turn) + 1e-3, (a, b)
        assert b[3] == a[3], (a, b)


def test_straight_encounters_meet_within_600_m_45_to_90_s_after_the_start(tmp_path):
    files = write("straight", tmp_path)
    assert len(files) == 40
    courses = set()
    for p in files:
        own, intr = rows(p)
        steps_match_speed_and_track(own)
        steps_match_speed_and_track(intr)
        # both straight (and level: steps_match_speed_and_track)
        assert len({round(r[4], 6) for r in own}) == 1 and len({round(r[4], 6) for r in intr}) == 1
        t, miss, dz = closest(own, intr)
        assert 44.9 <= t <= 90.1, (p.name, t)
        assert miss <= 600.5 and dz <= 90.0 + 1e-6, (p.name, miss, dz)
        assert own[-1][0] >= t + 29.0
        assert 30 - 1e-6 <= own[0][5] <= 70 + 1e-6 and 20 - 1e-6 <= intr[0][5] <= 100 + 1e-6
        courses.add(int(math.degrees(wrap(intr[0][4] - own[0][4])) // 90))
    # from every quadrant of relative course
    assert courses == {-2, -1, 0, 1}


def test_turning_intruders_make_the_conflict_by_their_turn(tmp_path):
    files = write("turning", tmp_path)
    assert len(files) == 40
    for p in files:
        own, intr = rows(p)
        steps_match_speed_and_track(own)
        steps_match_speed_and_track(intr)
        rates = [wrap(b[4] - a[4]) for a, b in zip(intr, intr[1:])]
        turning = [k for k, r in enumerate(rates) if abs(r) > 1e-6]
        assert turning, p.name
        end = turning[-1] + 1
        # one turn (the steps between its first and last turn all the way), one way, at
        # 1.5-3 deg/s (trk has 4 decimals), of 30-120 degrees
        assert turning == list(range(turning[0], end)), p.name
        assert all(abs(r) <= math.radians(3.0) + 3e-4 for r in rates), p.name
        assert all(abs(r) >= math.radians(1.5) - 3e-4 for r in rates[turning[0] + 1:end - 1]), p.name
        assert len({math.copysign(1, rates[k]) for k in turning}) == 1
        change = abs(sum(rates))
        assert math.radians(29.0) <= change <= math.radians(121.0), (p.name, math.degrees(change))
        t, miss, dz = closest(own, intr)
        assert miss <= 300.5 and dz <= 90.0 + 1e-6, (p.name, miss)
        assert 59.9 <= t <= 100.1, (p.name, t)
        # the turn ends 15-60 s before the closest approach (rows every 1 s)
        assert 14.0 <= t - intr[end][0] <= 61.0, (p.name, t, intr[end][0])
        # at the rows until it ends the two are 1 km apart or more
        for o, i in zip(own[: end], intr[: end]):
            assert math.hypot(i[1] - o[1], i[2] - o[2]) >= 999.0, (p.name, o[0])


def test_a_seed_gives_the_same_files(tmp_path):
    a = write("turning", tmp_path / "a", n=5, seed=9)
    b = write("turning", tmp_path / "b", n=5, seed=9)
    c = write("turning", tmp_path / "c", n=5, seed=10)
    assert [p.read_text() for p in a] == [p.read_text() for p in b]
    assert [p.read_text() for p in a] != [p.read_text() for p in c]


def test_vfrcas_eval_flies_the_files(tmp_path, vfrcas_bin):
    files = write("turning", tmp_path / "set", n=12)
    out = tmp_path / "out"
    subprocess.run([vfrcas_bin, "eval", "--recorded", *map(str, files), "--out", str(out), "--quiet",
                    "--threads", "1"], check=True, capture_output=True)
    report = json.loads((out / "report.json").read_text())
    un = report["configurations"][0]
    assert un["name"] == "unequipped" and un["encounters"] == 12
    # the unequipped NMACs are those of the rows themselves (500 ft, 100 ft)
    nmacs = 0
    for p in files:
        _, miss, dz = closest(*rows(p))
        nmacs += miss < 500 * FT and dz < 100 * FT
    assert un["nmac_count"] == nmacs
