"""`make demo` and the benchmarks fly scenes/scenarios/default_landing.yaml: the file
holds the scenario the scripts used to build in code, field by field."""

import dataclasses
from pathlib import Path

from aira_drake.paths import DEMO_SCENARIO_FILE, REPO_ROOT
from aira_drake.scenario import Scenario, load_scenario
from systems.run.benchmarks import default_landing_scenario

# What scripts/demo.py and scripts/bench.py built before they read the file.
BUILT_IN_CODE = Scenario(scene_file=str(REPO_ROOT / "scenes" / "los_hall.yaml"), rig="aira",
                         start=[3.0, 0.0, 1.1], start_yaw_deg=120.0, seed=1)


def test_the_demo_file_is_the_scenario_built_in_code_field_by_field():
    loaded = load_scenario(DEMO_SCENARIO_FILE)
    for field in dataclasses.fields(Scenario):
        value, expected = getattr(loaded, field.name), getattr(BUILT_IN_CODE, field.name)
        if field.name == "scene_file":  # relative in the file: resolved against it
            assert Path(value).resolve() == Path(expected), value
        else:
            assert value == expected, field.name


def test_the_benchmarks_vary_only_the_seed_of_the_demo_scenario():
    scenario = default_landing_scenario(seed=7)
    assert scenario.seed == 7
    assert dataclasses.replace(scenario, seed=1) == load_scenario(DEMO_SCENARIO_FILE)
