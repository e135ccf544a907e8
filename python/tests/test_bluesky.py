"""`RESO VFRCAS` in BlueSky (python/harness/bluesky_reso.py), run headless beside MVP and no
resolution at all, with BlueSky's zone set to the small-UAS well clear (2000 ft / 250 ft)."""

import pytest


@pytest.fixture(scope="module")
def harness(harness_loader):
    return harness_loader("bluesky_reso", "bluesky", "bluesky-simulator")


def test_a_head_on_pair_in_each_mode(harness):
    off = harness.run("head_on", "off")
    mvp = harness.run("head_on", "mvp")
    vf = harness.run("head_on", "vfrcas")
    # unresolved, the pair loses separation: one conflict, one loss
    assert (off["conflicts"], off["losses"]) == (1, 1)
    assert off["closest_m"] < 152.4
    # resolved by MVP and by vfrcas: no loss of the 2000 ft zone
    assert mvp["losses"] == 0 and mvp["closest_m"] > 609.6
    assert vf["losses"] == 0 and vf["closest_m"] > 609.6
    # vfrcas: both aircraft turn right, as the rules want of a head-on pair
    assert (vf["give_way_right"], vf["give_way_turns"], vf["stand_on_turns"]) == (2, 2, 0)


def test_a_crossing_pair_gives_way_by_the_rules(harness):
    vf = harness.run("crossing", "vfrcas")
    assert vf["losses"] == 0 and vf["closest_m"] > 609.6
    # the aircraft with the other on its right turns right; the other holds
    assert (vf["give_way_right"], vf["give_way_turns"], vf["stand_on_turns"]) == (1, 1, 0)
    assert vf["turned"] == 1
