"""Valid scenarios that are likely not what the user meant: ``adcc.scenario.input_warnings``."""

from __future__ import annotations

import pytest

from adcc.scenario import build_setup, input_warnings, parse_scenario
from conftest import SHIPPED, load_shipped, short_scenario

P2U = "planar2-line-unknown-stiffness"


def _warnings(base: str, edits: dict) -> list[str]:
    return input_warnings(build_setup(parse_scenario(short_scenario(base, edits, 0.3))))


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.stem)
def test_no_shipped_scenario_warns(path):
    assert input_warnings(build_setup(parse_scenario(load_shipped(path.stem)))) == []


def test_a_biased_force_sensor_at_the_no_contact_threshold_warns():
    """|bias| + 3σ ≥ the generator's contact_force: a lost contact would not be seen."""
    assert _warnings(P2U, {"sensors.force.noise_std": 0.0, "sensors.force.bias": 0.1}) == []
    (line,) = _warnings(P2U, {"sensors.force.noise_std": 0.0, "sensors.force.bias": 0.25})
    assert line.startswith("sensors.force: ") and "controller.generator.contact_force" in line
    assert _warnings(P2U, {"sensors.force.bias": 0.25,
                           "controller.generator.contact_force": 1.0}) == []  # fmt: skip
    # a force loop with known stiffness: its own threshold
    (line,) = _warnings("planar2-line-known-stiffness", {"controller.type": "hybrid",
                                                         "sensors.force.bias": -0.3})  # fmt: skip
    assert "controller.contact_force = 0.2 N" in line


def test_a_dropout_past_the_end_and_a_gap_off_the_path_warn():
    dropout = {"faults.force_dropout": [{"start": 0.1, "duration": 200.0, "reading": "nan"}]}
    (line,) = _warnings(P2U, dropout)
    assert line.startswith("faults.force_dropout.0: ends at 200.1 s")
    base = "planar2-line-known-stiffness"
    path = short_scenario(base, duration=0.3)["task"]["path"]
    a, b = path["start"][0], path["end"][0]
    on = {"from": a + 0.25 * (b - a), "to": a + 0.5 * (b - a)}
    assert _warnings(base, {"surface.gaps": [on]}) == []
    (line,) = _warnings(base, {"surface.gaps": [on, {"from": 4.0, "to": 6.0}]})
    assert line.startswith("surface.gaps.1: the planned path never crosses")


def test_force_sensor_settings_that_nothing_reads_warn():
    """Known stiffness and the paper's servo: the force is planned through k_f, the sensor is
    never read, so its noise changes nothing (the run is the same to the bit)."""
    base = "planar2-line-known-stiffness"
    assert _warnings(base, {}) == []
    (line,) = _warnings(base, {"sensors.force.noise_std": 5.0, "sensors.force.cutoff_hz": 50.0})
    assert line.startswith("sensors.force: cutoff_hz, noise_std set, but nothing in this run")
    noisy = build_setup(parse_scenario(short_scenario(base, {"sensors.force.noise_std": 5.0},
                                                      0.3)))  # fmt: skip
    plain = build_setup(parse_scenario(short_scenario(base, duration=0.3)))
    from adcc.run import run_setup

    assert (run_setup(noisy).record.q == run_setup(plain).record.q).all()
    # a force loop reads it: no such warning
    assert _warnings(base, {"controller.type": "hybrid", "sensors.force.noise_std": 0.01}) == []
    assert _warnings(P2U, {"sensors.force.noise_std": 0.01}) == []


def test_a_delay_as_long_as_the_run_warns():
    # 1 kHz control, a 0.3 s run
    (line,) = _warnings(P2U, {"sensors.force.delay_steps": 300})
    assert line.startswith("sensors.force.delay_steps: 300 samples = 0.3 s"), line
    assert _warnings(P2U, {"sensors.force.delay_steps": 299}) == []
    # with an approach from 2 cm at 5 cm/s the run is 0.7 s: a 0.3 s delay is no warning
    approach = {"task.approach": {"height": 0.02, "speed": 0.05}}
    assert _warnings(P2U, {**approach, "sensors.force.delay_steps": 300}) == []
    (line,) = _warnings(P2U, {**approach, "sensors.force.delay_steps": 700})
    assert "as long as the run's 0.7 s" in line


def test_a_payload_above_the_rated_one_warns():
    """The UR5 is rated 5 kg, the Panda 3 kg (the makers' datasheets); the planar arms have no
    rating. The run itself is not refused: an overload is a study."""
    ur5 = "ur5-plane-known-stiffness"
    assert _warnings(ur5, {"robot.payload": 5.0}) == []
    (line,) = _warnings(ur5, {"robot.payload": 5.5})
    assert line.startswith("robot.payload: 5.5 kg is above the ur5's rated payload of 5 kg")
    changes = [{"time": 0.1, "payload": 4.0}, {"time": 0.2, "payload": 8.0}]
    (line,) = _warnings(ur5, {"plant.payload_changes": changes})
    assert line.startswith("plant.payload_changes.1.payload: 8 kg is above the ur5's")
    (line,) = _warnings("panda-plane-known-stiffness", {"robot.payload": 3.2})
    assert "panda's rated payload of 3 kg" in line
    assert _warnings("planar2-line-known-stiffness", {"robot.payload": 50.0}) == []


def test_the_registry_carries_the_rated_payloads():
    from adcc.exceptions import ConfigError
    from adcc.robots import Robot, load_robot

    assert load_robot("ur5").rated_payload == 5.0
    assert load_robot("panda", payload=1.0).rated_payload == 3.0
    planar = load_robot("planar2")
    assert planar.rated_payload is None
    for bad in (0.0, -1.0, float("nan"), True):
        with pytest.raises(ConfigError, match=r"robot\.rated_payload"):
            Robot(planar.model, planar.tool_frame, rated_payload=bad)


def test_warnings_survive_quiet_and_are_kept_in_metrics_json(tmp_path, capsys):
    """--quiet silences progress, not warnings; metrics.json keeps them (input_warnings)."""
    import json

    from adcc.cli import main
    from conftest import write_yaml

    data = short_scenario("ur5-plane-known-stiffness", {"robot.payload": 6.0}, 0.05)
    path = write_yaml(tmp_path / "heavy.yaml", data)
    out = tmp_path / "out"
    assert main(["run", str(path), "--out", str(out), "--quiet", "--no-plots"]) in (0, 4)
    err = capsys.readouterr().err
    assert "adcc: warning: robot.payload: 6 kg is above the ur5's rated payload" in err
    kept = json.loads((out / "metrics.json").read_text())["input_warnings"]
    assert len(kept) == 1 and kept[0].startswith("robot.payload: 6 kg")
    plain = write_yaml(tmp_path / "plain.yaml", short_scenario("ur5-plane-known-stiffness",
                                                               duration=0.05))  # fmt: skip
    assert main(["run", str(plain), "--out", str(tmp_path / "o2"), "--quiet", "--no-plots"]) == 0
    assert "input_warnings" not in json.loads((tmp_path / "o2" / "metrics.json").read_text())
