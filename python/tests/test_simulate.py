"""`vfrcas.simulate`: the shipped scenarios flown closed loop from Python, as `vfrcas simulate`
flies them."""

import json
import math
import pathlib
import subprocess

import numpy as np
import pytest

import vfrcas

ROOT = pathlib.Path(__file__).resolve().parents[2]


def test_every_shipped_scenario_is_listed_with_its_file():
    names = vfrcas.scenarios()
    on_disk = {p.stem for p in (ROOT / "scenarios").glob("*.toml")}
    assert set(names) == on_disk
    for name, text in names.items():
        assert text == (ROOT / "scenarios" / f"{name}.toml").read_text()


def test_section_6_1_flies_the_rsl_of_eq_8():
    run = vfrcas.simulate("paper-6-1-rsl")
    assert run.checks_passed, [c for c in run.summary["checks"] if not c["ok"]]
    m = run.summary["manoeuvres"][0]
    assert (m["kind"], m["direction"]) == ("rsl", "right")
    # Section 6.1: psi_dot = g tan(pi/3) / 75 m/s, R = 75 m/s / psi_dot; eq. 8's periods
    rate = 9.80665 * math.tan(math.pi / 3) / 75.0
    assert m["heading_rate_rad_s"] == pytest.approx(rate, rel=1e-3)
    assert m["turn_radius_m"] == pytest.approx(75.0 / rate, rel=1e-3)
    assert m["periods_s"] == pytest.approx([6.94, 3.69, 6.94, 32.4], abs=0.05)
    # the history says the same as the summary: more than the paper's 500 m at the closest
    h = run.history()
    assert set(h) == {"uav", "intruder"}
    uav, intr = h["uav"], h["intruder"]
    assert np.array_equal(uav["t_s"], intr["t_s"])
    assert uav["t_s"][-1] == pytest.approx(90.0)
    d = np.hypot(uav["x_m"] - intr["x_m"], uav["y_m"] - intr["y_m"])
    assert d.min() > 500.0
    assert d.min() == pytest.approx(run.summary["pairs"][0]["min_horizontal_m"], abs=2.0)
    assert "right_right" in uav["ra"] and "rsl" in uav["manoeuvre"]
    # and back on the original track (x north, heading 0: the track is y = 0)
    assert abs(uav["y_m"][-1]) < 20.0


def test_the_cli_writes_the_same_summary(vfrcas_bin, tmp_path):
    run = vfrcas.simulate("overtaking", out=tmp_path / "py")
    subprocess.run([vfrcas_bin, "simulate", str(ROOT / "scenarios" / "overtaking.toml"),
                    "--out", str(tmp_path / "cli")], check=True, capture_output=True)
    py = json.loads((tmp_path / "py" / "summary.json").read_text())
    cli = json.loads((tmp_path / "cli" / "summary.json").read_text())
    assert py == cli == run.summary
    assert (tmp_path / "py" / "history.csv").read_text() == run.history_csv
    assert (tmp_path / "py" / "paths.svg").read_text().startswith("<svg")
    assert "overtaking" in run.table


def test_a_planner_scenario_from_a_file(tmp_path):
    text = vfrcas.scenarios()["paper-8-1-popup"].replace("duration_s = 150", "duration_s = 6")
    f = tmp_path / "short-popup.toml"
    f.write_text(text)
    run = vfrcas.simulate(f)
    assert run.summary["planner"]["replans"] >= 3
    uav = run.history()["uav"]
    assert len(uav["t_s"]) == 61
    assert np.all(np.abs(uav["bank_rad"]) <= run.summary["aircraft"][0]["bank_limit_rad"] + 1e-9)
    # the same file by its name as a str, and as text
    assert vfrcas.simulate(str(f)).summary["pairs"] == run.summary["pairs"]
    assert vfrcas.simulate(text).summary["pairs"] == run.summary["pairs"]


def test_bad_scenarios_say_what_and_where(tmp_path):
    bad = vfrcas.scenarios()["head-on-both-equipped"].replace("speed_m_s = 40", "speed_m_s = -3", 1)
    with pytest.raises(ValueError, match=r"<scenario text>.*aircraft\[0\]\.speed_m_s"):
        vfrcas.simulate(bad)
    with pytest.raises(ValueError, match="no shipped scenario 'nonesuch'.*paper-6-1-rsl"):
        vfrcas.simulate("nonesuch")
    with pytest.raises(TypeError, match="scenario"):
        vfrcas.simulate(42)
    blocker = tmp_path / "a-file"
    blocker.write_text("")
    with pytest.raises(OSError, match="writing"):
        vfrcas.simulate("overtaking", out=blocker)
