"""`vfrcas.Planner`: the Section 7 planner flown in a loop written in Python, the way a user
puts it on an aircraft of their own.

The world here is a point mass that flies the commanded bank and load factor with a perfect
speed hold (the airspeed stays what it was); it is the test's simulator, not the planner's
model, so the planner meets a plant a little different from the one it plans with."""

import math

import pytest

import vfrcas

G = 9.80665
DT = 0.05


def fly(state, u, dt):
    """One Euler step of the world: the heading and flight-path rates of the commanded bank
    and load factor at constant airspeed."""
    v, gam, chi = state["speed_m_s"], state.get("flight_path_rad", 0.0), state["heading_rad"]
    x, y, z = state["pos_m"]
    return {
        "pos_m": [x + v * math.cos(gam) * math.cos(chi) * dt,
                  y + v * math.cos(gam) * math.sin(chi) * dt,
                  z + v * math.sin(gam) * dt],
        "speed_m_s": v,
        "heading_rad": chi + G * u["load_factor"] * math.sin(u["bank_rad"]) / (v * math.cos(gam)) * dt,
        "flight_path_rad": gam + G * (u["load_factor"] * math.cos(u["bank_rad"]) - math.cos(gam)) / v * dt,
    }


def run(planner, state, mission, duration_s, obstacles=lambda t, s: [], intruders=None):
    """Flies `duration_s`: the DMS every 0.2 s, a re-plan every 2 s, commands every step.
    Returns the states flown and the largest bank commanded."""
    path, max_bank, reports = [], 0.0, []
    steps = round(duration_s / DT)
    for k in range(steps + 1):
        t = k * DT
        if intruders is not None and k % 4 == 0:
            planner.dms_cycle(t, state, intruders(t))
        if k % 40 == 0:
            reports.append(planner.replan(t, state, mission, obstacles(t, state)))
        u = planner.command(t, DT)
        max_bank = max(max_bank, abs(u["bank_rad"]))
        path.append((t, state))
        state = fly(state, u, DT)
    return path, max_bank, reports


MISSION = {"start_m": [0, 0, 1000], "vel_m_s": [30, 0, 0]}


def test_the_pop_up_obstacle_of_section_8_1():
    centre, radius = (2200.0, 0.0, 1000.0), 100.0
    start = {"pos_m": [0, 0, 1060], "speed_m_s": 30, "heading_rad": 0}

    def known(t, s):
        # a pop-up obstacle: seen only within 1000 m of its surface
        d = math.dist(s["pos_m"], centre) - radius
        return [{"center_m": centre, "radius_m": radius}] if d <= 1000 else []

    planner = vfrcas.Planner(start)
    path, max_bank, reports = run(planner, start, MISSION, 150.0, known)
    surface = min(math.dist(s["pos_m"], centre) - radius for _, s in path)
    assert surface > 0.0, surface
    # it went round the obstacle, not through it, and is back on the mission line
    assert max(abs(s["pos_m"][1]) for _, s in path) > 50.0
    end = path[-1][1]
    assert abs(end["pos_m"][1]) < 10.0 and abs(end["pos_m"][2] - 1000.0) < 10.0, end
    assert max_bank <= planner.aircraft["bank_max_rad"] + 1e-9
    # a re-plan that breaks a hard limit is not flown: the previous plan goes on. In this world
    # (no speed dynamics) one re-plan, 2 s before a candidate turns the UAV off the dead-ahead
    # obstacle, is such a case; the planner's own model (`vfrcas.simulate`) has none.
    assert all(r["kept"] == "previous" for r in reports if not r["feasible"])
    assert sum(r["feasible"] for r in reports) >= 0.9 * len(reports)
    assert {"solver", "start", "kept", "solve_time_s", "min_obstacle_distance_m"} <= set(reports[0])
    assert planner.aircraft["name"] == "Aerosonde" and planner.config["replan_period_s"] == 2.0


def test_the_dms_manoeuvre_is_the_planners_reference_head_on():
    start = {"pos_m": [0, 0, 1000], "speed_m_s": 30, "heading_rad": 0}
    planner = vfrcas.Planner(start, dms=True)

    def intruder_at(t):
        return [2200.0 - 25.0 * t, 0.0, 1000.0]

    def intruders(t):
        return [{"id": "intruder", "pos_m": intruder_at(t), "vel_m_s": [-25, 0, 0]}]

    def zone(t, s):
        return [{"center_m": intruder_at(t), "vel_m_s": [-25, 0, 0], "radius_m": 150}]

    path, _, _ = run(planner, start, MISSION, 200.0, zone, intruders)
    kinds = [k for _, k, _ in planner.manoeuvres]
    assert "head_on" in kinds, planner.manoeuvres
    first = next(a for a in planner.advisories if a[3] != "none")
    assert first[1:] == ("intruder", "head_on", "right_right"), planner.advisories
    # by the rules: the UAV passed the intruder on its left, i.e. it went right (east, y > 0)
    closest = min(path, key=lambda p: math.dist(p[1]["pos_m"], intruder_at(p[0])))
    assert closest[1]["pos_m"][1] > 0.0
    assert math.dist(closest[1]["pos_m"], intruder_at(closest[0])) > 150.0
    assert not planner.following_manoeuvre
    end = path[-1][1]
    assert abs(end["pos_m"][1]) < 10.0


def test_bad_input_names_the_field():
    start = {"pos_m": [0, 0, 1000], "speed_m_s": 30, "heading_rad": 0}
    with pytest.raises(ValueError, match="initial: missing field `speed_m_s`"):
        vfrcas.Planner({"pos_m": [0, 0, 1000], "heading_rad": 0})
    with pytest.raises(ValueError, match="config: unknown field `horizon`"):
        vfrcas.Planner(start, config={"horizon": 10})
    with pytest.raises(ValueError, match="planner.horizon_s"):
        vfrcas.Planner(start, config={"horizon_s": -1})
    with pytest.raises(ValueError, match="unknown aircraft \"cessna\""):
        vfrcas.Planner(start, aircraft="cessna")
    with pytest.raises(ValueError, match="aircraft: missing field"):
        vfrcas.Planner(start, aircraft={"name": "x"})
    with pytest.raises(ValueError, match="stall_speed"):
        vfrcas.Planner(start, dms={"ownship": {"limits": {"stall_speed": 3}}})
    p = vfrcas.Planner(start, dms=True)
    with pytest.raises(ValueError, match=r"intruders\[0\].category: unknown category \"ufo\""):
        p.dms_cycle(0.0, start, [{"id": "a", "pos_m": [1, 0, 0], "vel_m_s": [0, 0, 0],
                                  "category": "ufo"}])
    with pytest.raises(ValueError, match="obstacles: missing field `radius_m`"):
        p.replan(0.0, start, MISSION, [{"center_m": [1, 2, 3]}])
    with pytest.raises(ValueError, match="state: a state value is not finite|speed"):
        p.replan(0.0, dict(start, speed_m_s=1.0), MISSION)
    with pytest.raises(ValueError, match="dt_s"):
        p.command(0.0, 0.0)
    # none of that changed the planner: it plans and commands as a fresh one
    assert p.replan(0.0, start, MISSION)["feasible"]
