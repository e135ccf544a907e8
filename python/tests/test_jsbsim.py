"""Closed loops flown by JSBSim (python/harness/jsbsim_loop.py): a C172 on its own autopilot
following the DMS's `commanded_heading_rate_rad_s`, against JSBSim intruders."""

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
