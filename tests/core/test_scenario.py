"""Scenario files: typed YAML, key-path errors, start validation."""

from pathlib import Path

import pytest

from aira_drake.scenario import Scenario, load_scenario, resolved_start
from aira_drake.scene.loading import load_scene
from aira_drake.typed_yaml import SceneError

REPO = Path(__file__).resolve().parents[2]


def test_the_example_scenario_loads_and_resolves_its_scene():
    scenario = load_scenario(REPO / "scenes" / "scenarios" / "default_landing.yaml")
    assert scenario.rig == "aira" and scenario.start == [3.0, 0.0, 1.1]
    assert Path(scenario.scene_file).resolve() == (REPO / "scenes" / "los_hall.yaml").resolve()
    assert scenario.photodiode.active_area_m2 == pytest.approx(5.2e-6)  # OPT101 default
    assert scenario.reflection_bounces == 3  # the default: LOS episodes reflect too


def test_reflections_are_on_by_default_and_direct_light_only_is_explicit(tmp_path):
    assert Scenario().reflection_bounces == 3
    f = tmp_path / "direct.yaml"
    f.write_text(f"scene_file: {REPO / 'scenes' / 'los_hall.yaml'}\nreflection_bounces: 0\n")
    assert load_scenario(f).reflection_bounces == 0


def test_nested_parameters_can_be_overridden(tmp_path):
    f = tmp_path / "s.yaml"
    f.write_text(f"scene_file: {REPO / 'scenes' / 'los_hall.yaml'}\n"
                 "adc: {bits: 12}\nservo: {max_rate_rad_s: 2.0}\nrig: arpd8\n")
    scenario = load_scenario(f)
    assert scenario.adc.bits == 12 and scenario.servo.max_rate_rad_s == 2.0
    assert scenario.rig == "arpd8"


@pytest.mark.parametrize("text, key, words", [
    ("rigg: aira\n", "rigg", "unknown key"),
    ("rig: arpd1\n", "rig", "unknown rig"),
    ("vehicle: blimp\n", "vehicle", "blimp"),
    ("seed: 1.5\n", "seed", "integer"),
    ("seed: -3\n", "seed", "0 .. 4294967295"),  # numpy's SeedSequence refuses it
    ("seed: 4294967296\n", "seed", "0 .. 4294967295"),  # Drake's would repeat seed 0
    ("duration_s: -3\n", "duration_s", "> 0"),
    ("start: [1, 2]\n", "start", "[x, y, z]"),
    ("adc: {bitz: 3}\n", "adc.bitz", "unknown key"),
    ("adc: {data_rate_sps: 100}\n", "adc.data_rate_sps", "8, 16, 32, 64, 128, 250, 475, 860"),
    ("adc: {full_scale_v: 3.3}\n", "adc.full_scale_v", "+-4.096"),
    ("adc: {sample_rate_hz: 100}\n", "adc.sample_rate_hz", "at most 50 Hz"),
    ("adc: {conversion_time_s: 0.001}\n", "adc.conversion_time_s", "unknown key"),
    ("reflection_bounces: -1\n", "reflection_bounces", ">= 0"),
    ("adc:\n", "adc", "missing value"),  # Drake's loader would assert on the None
])
def test_bad_scenarios_name_the_key(tmp_path, text, key, words):
    f = tmp_path / "bad.yaml"
    f.write_text(text)
    with pytest.raises(SceneError) as info:
        load_scenario(f)
    message = str(info.value)
    assert str(f) in message and key in message and words in message


def test_start_must_be_in_free_space():
    scene = load_scene(REPO / "scenes" / "los_hall.yaml")
    p, yaw = resolved_start(Scenario(start_name="three_m"), scene)
    assert p.tolist() == [3.0, 0.0, 1.1] and yaw == 0.0
    for bad in ([0.0, 0.0, -0.5], [20.0, 0.0, 1.0]):
        with pytest.raises(SceneError, match="start"):
            resolved_start(Scenario(start=bad), scene)
