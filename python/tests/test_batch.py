"""`vfrcas.Batch`: many DMSs over numpy arrays, each element answering as its own `vfrcas.Dms`."""

import math

import numpy as np
import pytest

import vfrcas


def encounters(n, seed):
    """Ownships flying north at 25-80 m/s, each with an intruder on a collision course from a
    random direction (meeting in 40-80 s, missing by 0-400 m) and, in half of them, a second
    intruder that appears in the input only after 10 s."""
    rng = np.random.default_rng(seed)
    v_own = rng.uniform(25, 80, n)
    own_p = np.stack([np.zeros(n), np.zeros(n), np.full(n, 1000.0)], axis=1)
    own_v = np.stack([v_own, np.zeros(n), np.zeros(n)], axis=1)
    t_c = rng.uniform(40, 80, n)
    pos = np.zeros((n, 2, 3))
    vel = np.zeros((n, 2, 3))
    for s in range(2):
        h = rng.uniform(0, 2 * math.pi, n)
        v = rng.uniform(15, 100, n)
        miss = rng.uniform(0, 400, n)
        vel[:, s] = np.stack([v * np.cos(h), v * np.sin(h), np.zeros(n)], axis=1)
        meet = own_p + own_v * t_c[:, None] + np.stack([np.zeros(n), miss, np.zeros(n)], axis=1)
        pos[:, s] = meet - vel[:, s] * t_c[:, None]
    cat = rng.integers(0, len(vfrcas.CATEGORIES), (n, 2))
    return own_p, own_v, pos, vel, cat


def inputs_at(t, own_p, own_v, pos, vel):
    ip = pos + vel * t
    ip[1::2, 1] = np.nan if t < 10 else ip[1::2, 1]
    return own_p + own_v * t, own_v, ip, vel.copy()


def dms_step(dms, t, op, ov, ip, iv, cat):
    intr = [{"id": str(j), "pos_m": ip[j].tolist(), "vel_m_s": iv[j].tolist(),
             "category": vfrcas.CATEGORIES[cat[j]]}
            for j in range(ip.shape[0]) if not np.isnan(ip[j]).all()]
    return dms.step(t, {"pos_m": op.tolist(), "vel_m_s": ov.tolist()}, intr)


def test_each_element_answers_as_its_own_dms():
    n = 24
    own_p, own_v, pos, vel, cat = encounters(n, 7)
    batch = vfrcas.Batch(n, slots=2)
    single = [vfrcas.Dms() for _ in range(n)]
    seen = set()
    for k in range(40):
        t = 1.0 * k
        op, ov, ip, iv = inputs_at(t, own_p, own_v, pos, vel)
        out = batch.step(t, op, ov, ip, iv, cat)
        assert out.errors == []
        for i in range(n):
            a = dms_step(single[i], t, op[i], ov[i], ip[i], iv[i], cat[i])
            adv = a["advisory"]
            assert out.names("ra")[i] == adv["ra"]
            assert out.names("alert_level")[i] == adv["alert_level"]
            assert out.names("rule")[i] == adv["rule"]
            assert out.names("encounter")[i] == adv["encounter"]
            want = -1 if adv["intruder"] is None else int(adv["intruder"])
            assert out.intruder[i] == want
            m = a["manoeuvre"]
            if m is None:
                assert math.isnan(out.commanded_heading_rad[i])
            else:
                # to the last bits: the JSON path parses its numbers from text
                close = lambda x, y: x == pytest.approx(y, rel=1e-9, abs=1e-9)
                assert close(out.commanded_heading_rad[i], m["commanded_heading_rad"])
                assert close(out.commanded_heading_rate_rad_s[i], m["commanded_heading_rate_rad_s"])
                assert close(out.plan_heading_rate_rad_s[i], m["plan_heading_rate_rad_s"])
                assert close(out.cross_track_m[i], m["cross_track_m"])
                vs = m.get("commanded_vertical_speed_m_s")
                if vs is None:
                    assert math.isnan(out.commanded_vertical_speed_m_s[i])
                else:
                    assert close(out.commanded_vertical_speed_m_s[i], vs)
            seen.add(adv["ra"])
    # the set exercises turns and holds, not only quiet skies
    assert {"right_right", "hold"} <= seen, seen


def test_threads_change_nothing():
    n = 50
    own_p, own_v, pos, vel, cat = encounters(n, 11)
    one, two = vfrcas.Batch(n, 2), vfrcas.Batch(n, 2)
    for k in range(30):
        t = 1.0 * k
        args = inputs_at(t, own_p, own_v, pos, vel)
        a = one.step(t, *args, cat, threads=1)
        b = two.step(t, *args, cat, threads=3)
        for col in ("ra", "rule", "phase", "intruder"):
            assert (getattr(a, col) == getattr(b, col)).all()
        np.testing.assert_array_equal(a.commanded_heading_rad, b.commanded_heading_rad)


def test_a_bad_element_is_reported_and_the_others_step():
    n = 6
    own_p, own_v, pos, vel, cat = encounters(n, 3)
    batch = vfrcas.Batch(n, 2)
    ref = vfrcas.Batch(n, 2)
    for k in range(12):
        t = 1.0 * k
        op, ov, ip, iv = inputs_at(t, own_p, own_v, pos, vel)
        good = ref.step(t, op, ov, ip, iv, cat)
        if k == 5:
            op = op.copy()
            op[3, 0] = np.inf
            out = batch.step(t, op, ov, ip, iv, cat)
            assert len(out.errors) == 1 and out.errors[0].startswith("element 3: ownship"), out.errors
            assert out.ra[3] == -1 and np.isnan(out.commanded_heading_rad[3])
            others = [i for i in range(n) if i != 3]
            assert (out.ra[others] == good.ra[others]).all()
            # the reference skips that cycle for element 3 too: rebuild it
            continue
        out = batch.step(t, op, ov, ip, iv, cat)
        assert out.errors == []
        if k > 5:
            others = [i for i in range(n) if i != 3]
            assert (out.ra[others] == good.ra[others]).all()


def test_shapes_and_codes_are_checked():
    b = vfrcas.Batch(2, 1)
    z = np.zeros((2, 3))
    with pytest.raises(ValueError, match="own_pos_m: expected shape"):
        b.step(0.0, np.zeros((3, 3)), z, z, z)
    with pytest.raises(ValueError, match="categories"):
        b.step(0.0, z, z, z, z, categories=np.full((2, 1), 9))
    # one slot may be given as (n, 3)
    out = b.step(0.0, z, np.array([[40.0, 0, 0]] * 2), np.array([[3000.0, 0, 0]] * 2),
                 np.array([[-40.0, 0, 0]] * 2))
    assert out.names("ra") == ["right_right", "right_right"]
    assert len(b) == 2


def test_aircraft_that_come_and_go_keep_their_dms():
    """Three aircraft, each its own ownship and the others' intruder, in one batch named by
    id; one is deleted and a fourth created half way: the others' DMSs keep their state and
    each answers as its own `vfrcas.Dms` fed the same traffic."""
    start = {  # id: (north m, east m, heading rad, speed m/s)
        "A": (0.0, 0.0, 0.0, 50.0),
        "B": (5000.0, 100.0, math.pi, 50.0),
        "C": (2500.0, 2500.0, -math.pi / 2, 50.0),
        "D": (-4000.0, -300.0, 0.2, 60.0),
    }

    def state(a, t):
        n, e, h, v = start[a]
        vel = [v * math.cos(h), v * math.sin(h), 0.0]
        return [n + vel[0] * t, e + vel[1] * t, 1000.0], vel

    alive = lambda t: ["A", "B", "C"] if t < 20 else ["A", "C", "D"]
    batch = vfrcas.Batch(3, 3)
    single = {a: vfrcas.Dms() for a in start}
    ids_before = None
    advised = set()
    for k in range(60):
        t = 1.0 * k
        ids = alive(t)
        if ids_before is not None and ids != ids_before:
            where = {a: i for i, a in enumerate(ids_before)}
            batch.rearrange([where.get(a, -1) for a in ids])
        ids_before = ids
        n = len(ids)
        pos = np.array([state(a, t)[0] for a in ids])
        vel = np.array([state(a, t)[1] for a in ids])
        ip = np.broadcast_to(pos, (n, n, 3)).copy()
        ip[np.arange(n), np.arange(n)] = np.nan
        iv = np.broadcast_to(vel, (n, n, 3)).copy()
        out = batch.step(t, pos, vel, ip, iv, intruder_ids=ids)
        assert out.errors == []
        for i, a in enumerate(ids):
            others = [{"id": b, "pos_m": state(b, t)[0], "vel_m_s": state(b, t)[1]}
                      for b in ids if b != a]
            want = single[a].step(t, {"pos_m": state(a, t)[0], "vel_m_s": state(a, t)[1]},
                                  others)["advisory"]
            assert out.names("ra")[i] == want["ra"], (t, a)
            assert out.names("rule")[i] == want["rule"], (t, a)
            served = None if out.intruder[i] < 0 else ids[out.intruder[i]]
            assert served == want["intruder"] or want["intruder_coasting"], (t, a)
            advised.add((a, want["ra"]))
    assert len(batch) == 3
    assert any(ra != "none" for a, ra in advised if a == "A")
    with pytest.raises(ValueError, match="rearrange"):
        batch.rearrange([0, 0, 1])
