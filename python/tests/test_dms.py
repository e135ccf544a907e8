"""`vfrcas.Dms`: the advise contract through Python, and the CLI's messages for bad input."""

import json
import subprocess

import numpy as np
import pytest

import vfrcas

ENCOUNTERS = {"head_on", "converging_right", "converging_left", "overtaking", "overtaken", "none"}


def own(t):
    return {"pos_m": [40.0 * t, 0, 500], "vel_m_s": [40.0, 0, 0]}


def intruder(t, pos, vel, id="T1"):
    return {"id": id, "pos_m": [pos[0] + vel[0] * t, pos[1] + vel[1] * t, 500],
            "vel_m_s": [vel[0], vel[1], 0]}


def line(t, pos, vel):
    return json.dumps({"t_s": t, "ownship": own(t), "intruders": [intruder(t, pos, vel)]})


@pytest.mark.parametrize(
    "pos, vel, want",
    [((1800, 0), (-40, 0), {"right", "right_right"}), ((-30000, 20000), (-40, 20), {"none"})],
    ids=["head-on", "far away"],
)
def test_the_advise_contract(pos, vel, want):
    dms = vfrcas.Dms()
    for t in (0.0, 1.0, 2.0):
        a = dms.step(t, own(t), [intruder(t, pos, vel)])
    assert set(a) >= {"t_s", "intruders", "advisory", "manoeuvre"}
    i = a["intruders"][0]
    assert set(i) >= {"id", "priority", "flags", "encounter", "range_m", "closure_rate_m_s",
                      "time_to_collision_s"}
    assert set(i["flags"]) == {"af1", "af2", "cf", "nf", "rf"}
    assert i["encounter"] in ENCOUNTERS
    assert a["advisory"]["ra"] in want
    assert a["advisory"]["alert_level"] in vfrcas.CODES["alert_level"]


def test_the_contract_example_has_the_clis_numbers():
    a = vfrcas.Dms().step(12.0, {"pos_m": [0, 0, 1000], "vel_m_s": [50, 0, 0]},
                          [{"id": "N123", "pos_m": [3000, 0, 1000], "vel_m_s": [-50, 0, 0],
                            "category": "powered"}])
    i = a["intruders"][0]
    assert (i["range_m"], i["closure_rate_m_s"], i["time_to_collision_s"]) == (3000.0, 100.0, 30.0)
    assert a["advisory"] == {"intruder": "N123", "intruder_coasting": False, "ra": "right_right",
                             "encounter": "head_on", "rule": "head_on_right",
                             "alert_level": "resolution", "vertical": None,
                             "vertical_reason": None}


def test_numpy_values_are_accepted():
    a = vfrcas.Dms().step(np.float64(0.0), {"pos_m": np.array([0.0, 0, 500]),
                                            "vel_m_s": np.array([40.0, 0, 0])},
                          [intruder(0.0, (1800, 0), (-40, 0))])
    assert a["advisory"]["ra"] in {"right", "right_right"}


BAD = [
    "not json",
    "{}",
    '{"t_s": 1, "ownship": {"pos_m": [0, 0], "vel_m_s": [1, 0, 0]}, "intruders": []}',
    '{"t_s": 1e308, "ownship": {"pos_m": [0, 0, 0], "vel_m_s": [1, 0, 0]}, "intruders": []}',
    '{"t_s": 1, "ownship": {"pos_m": [0, 0, 0], "vel_m_s": [1, 0, 0]}, '
    '"intruders": [{"id": "A", "pos_m": [1, 2, 3], "vel_m_s": [0, 0, 0], "category": "ufo"}]}',
]


def test_bad_lines_are_errors_and_change_nothing():
    dms = vfrcas.Dms()
    first = dms.answer(line(0.0, (1800, 0), (-40, 0)))
    assert "error" not in first
    for b in BAD:
        assert "error" in dms.answer(b), b
    # a good line after the bad ones is answered as if they had not come
    fresh = vfrcas.Dms()
    fresh.answer(line(0.0, (1800, 0), (-40, 0)))
    assert dms.answer(line(1.0, (1800, 0), (-40, 0))) == fresh.answer(line(1.0, (1800, 0), (-40, 0)))
    assert dms.answer("   ") is None


def test_bad_input_raises_the_clis_message(vfrcas_bin):
    p = subprocess.run([vfrcas_bin, "advise"], input="\n".join(BAD) + "\n", capture_output=True,
                       text=True, timeout=60, check=True)
    cli = [json.loads(l)["error"] for l in p.stdout.splitlines() if l.strip()]
    assert len(cli) == len(BAD)
    for b, want in zip(BAD, cli):
        dms = vfrcas.Dms()
        assert dms.answer(b)["error"] == want
        try:
            parsed = json.loads(b)
        except ValueError:
            continue
        if not isinstance(parsed, dict) or set(parsed) != {"t_s", "ownship", "intruders"}:
            continue
        with pytest.raises(ValueError) as e:
            dms.step(parsed["t_s"], parsed["ownship"], parsed["intruders"])
        assert str(e.value) == want


def test_time_going_back_raises_and_keeps_the_session():
    dms = vfrcas.Dms()
    dms.step(5.0, own(5.0), [])
    with pytest.raises(ValueError, match="before the previous cycle"):
        dms.step(4.0, own(4.0), [])
    assert dms.step(6.0, own(6.0), [])["t_s"] == 6.0


def test_not_a_number_is_a_clear_error():
    with pytest.raises(ValueError, match="input"):
        vfrcas.Dms().step(float("nan"), own(0.0), [])


@pytest.mark.parametrize(
    "config, message",
    [({"ownship": {"response_delay_s": -1}}, "ownship.response_delay_s"),
     ({"ownshp": {}}, "unknown field `ownshp`"),
     ("[manoeuvre]\nmanoeuver_time_s = 40\n", "manoeuver_time_s"),
     ({"manoeuvre": {"manoeuvre_time_s": 1e9}}, "manoeuvre.manoeuvre_time_s")],
)
def test_a_bad_configuration_names_the_key(config, message):
    with pytest.raises(ValueError, match=message) as e:
        vfrcas.Dms(config)
    if isinstance(config, dict):
        assert "line 1 column" not in str(e.value)


def test_a_configuration_from_a_dict_or_toml():
    d = vfrcas.Dms({"ownship": {"response_delay_s": 5}})
    assert "response_delay_s = 5" in d.config
    t = vfrcas.Dms("[ownship]\nresponse_delay_s = 5.0\n")
    assert t.config == d.config
    assert vfrcas.default_config() == vfrcas.Dms().config
    with pytest.raises(TypeError):
        vfrcas.Dms(42)


def test_the_cli_and_the_package_answer_a_flight_alike(vfrcas_bin):
    """A closed loop's inputs, answered line by line by `vfrcas advise` and by the package."""
    lines = []
    for k in range(60):
        t = 0.5 * k
        lines.append(json.dumps({"t_s": t, "ownship": own(t),
                                 "intruders": [intruder(t, (2400, 300), (-45, -5)),
                                               intruder(t, (-800, -2500), (10, 60), id="T2")]}))
    p = subprocess.run([vfrcas_bin, "advise"], input="\n".join(lines) + "\n",
                       capture_output=True, text=True, timeout=60, check=True)
    cli = [json.loads(l) for l in p.stdout.splitlines() if l.strip()]
    dms = vfrcas.Dms()
    py = [dms.answer(l) for l in lines]
    assert cli == py
    assert any(a["advisory"]["ra"] != "none" for a in py)
