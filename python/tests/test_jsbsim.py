"""Closed loops flown by JSBSim (python/harness/jsbsim_loop.py): a C172 on its own autopilot,
a T-6 and a J-3 Cub on the harness's PID hold following the DMS's
`commanded_heading_rate_rad_s`, the F450 on its velocity controller following the hovering
ownship's moves, against JSBSim intruders."""

import pytest


@pytest.fixture(scope="module")
def harness(harness_loader):
    return harness_loader("jsbsim_loop", "jsbsim", "jsbsim")


@pytest.mark.parametrize("name", ["head_on_glider", "converging_left_c172", "balloon"])
def test_the_c172_keeps_well_clear_by_the_rules(harness, name):
    r = harness.fly(name)
    ra, rule, level, _ = r["first_advisory"]
    if r["rules"] == "right":
        assert ra in ("right", "right_right"), r["first_advisory"]
    else:
        # the stand-on aircraft holds first, and turns only at its last resort
        assert (ra, rule) == ("hold", "stand_on"), r["first_advisory"]
    # well clear by the small-UAS volume (2000 ft), flown by JSBSim, not only predicted
    assert r["min_separation_m"] > 609.6, r["min_separation_m"]
    # the C172's autopilot does fly the turns: the ownship leaves its track and comes back
    assert r["max_cross_track_m"] > 300.0
    end = r["flown"][-1]
    assert abs(end[2]) < r["max_cross_track_m"]


def test_the_plot_and_the_table(harness, tmp_path):
    assert harness.main(["--out", str(tmp_path), "overtaking_glider"]) == 0
    svg = (tmp_path / "overtaking_glider.svg").read_text()
    assert svg.startswith("<svg") and svg.count("<polyline") == 3
    assert harness.main(["--out", str(tmp_path), "nonesuch"]) == 2


@pytest.mark.parametrize("name", ["paper_6_1_t6", "paper_6_2_t6"])
def test_the_papers_geometries_fly_the_papers_manoeuvre(harness, name):
    """Section 6.1 and 6.2 at the paper's speeds, a T-6 on the harness's PID hold."""
    r = harness.fly(name)
    ra, rule, _, _ = r["first_advisory"]
    assert (ra, rule) == ("right_right", "give_way_right"), r["first_advisory"]
    # the DMS chooses the paper's manoeuvre: RSL in 6.1, the circle in 6.2
    assert r["manoeuvre_kinds"][0] == r["paper_kind"], r["manoeuvre_kinds"]
    # the paper's clearance, flown: 500 m (6.1); 6.2's point-mass scenario expects 300 m
    assert r["min_separation_m"] > (500.0 if name == "paper_6_1_t6" else 300.0)
    # the PID hold follows the commanded rate: within 200 m of the ideal follower, and level
    assert r["max_path_deviation_m"] < 200.0, r["max_path_deviation_m"]
    assert all(abs(p[3] - 1000.0) < 30.0 for p in r["flown"])
    # it leaves its track to the right and comes back
    assert max(p[2] for p in r["flown"]) > 300.0
    assert abs(r["flown"][-1][2]) < 50.0


@pytest.mark.parametrize("name", ["j3_head_on_glider", "j3_converging_right_c172"])
def test_the_j3_cub_turns_right_and_keeps_well_clear(harness, name):
    r = harness.fly(name)
    assert r["first_advisory"][0] in ("right", "right_right"), r["first_advisory"]
    assert r["min_separation_m"] > 609.6, r["min_separation_m"]
    assert r["max_path_deviation_m"] < 100.0, r["max_path_deviation_m"]
    assert r["max_cross_track_m"] > 300.0
    assert abs(r["flown"][-1][2]) < 50.0


def test_the_f450_moves_out_of_the_gliders_way(harness):
    """The F450 as a hovering ownship: its resolutions are velocity moves, flown by the
    harness's velocity controller through JSBSim's rate loop."""
    r = harness.fly("f450_glider_right")
    ra, rule, _, _ = r["first_advisory"]
    assert rule == "hover", r["first_advisory"]
    assert r["manoeuvre_kinds"] and all(k.startswith("move_") for k in r["manoeuvre_kinds"])
    assert r["min_separation_m"] > 609.6, r["min_separation_m"]
    # the velocity controller follows the commanded velocity within tens of metres
    assert r["max_path_deviation_m"] < 60.0, r["max_path_deviation_m"]
    assert all(abs(p[3] - 1000.0) < 5.0 for p in r["flown"])
