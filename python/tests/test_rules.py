"""`vfrcas.judge`: the evaluation's independent judge of the rules of the air (SERA.3210), as the
BlueSky harness and `vfrcas eval` score the DMS with it."""

import math

import pytest

import vfrcas

OWN = {"pos_m": [0, 0, 1000], "vel_m_s": [50, 0, 0]}  # north at 50 m/s


def at(bearing_deg, range_m, heading_deg, speed):
    b, h = math.radians(bearing_deg), math.radians(heading_deg)
    return {"pos_m": [range_m * math.cos(b), range_m * math.sin(b), 1000],
            "vel_m_s": [speed * math.cos(h), speed * math.sin(h), 0]}


@pytest.mark.parametrize("intruder, want", [
    (at(0, 3000, 180, 50), "head_on"),
    (at(45, 2800, 270, 50), "give_way"),        # converging from the right
    (at(-45, 2800, 90, 50), "stand_on"),        # converging from the left
    (at(0, 1000, 0, 20), "overtaking"),         # slower traffic ahead on the same track
    (at(180, 1000, 0, 90), "overtaken"),        # faster traffic behind
    (at(50, 1500, 180, 50), "no_duty"),         # reciprocal, passing 1.1 km abeam
])
def test_the_encounters_of_sera_3210(intruder, want):
    assert vfrcas.judge(OWN, intruder) == want


def test_the_right_of_way_by_category():
    left = at(-45, 2800, 90, 30)
    assert vfrcas.judge(OWN, left) == "stand_on"
    # a powered aircraft gives way to a balloon or a glider whatever the side
    assert vfrcas.judge(OWN, left, intruder_category="balloon") == "give_way"
    assert vfrcas.judge(OWN, left, "glider", "powered") == "stand_on"
    # the overtaken aircraft has the right of way whatever its category
    assert vfrcas.judge(OWN, at(180, 1000, 0, 90), "powered", "glider") == "overtaken"


def test_bad_input_says_what():
    with pytest.raises(ValueError, match='intruder_category: unknown category "ufo"'):
        vfrcas.judge(OWN, at(0, 3000, 180, 50), intruder_category="ufo")
    with pytest.raises(ValueError, match="intruder: a value is not finite"):
        vfrcas.judge(OWN, {"pos_m": [float("nan"), 0, 0], "vel_m_s": [0, 0, 0]})
