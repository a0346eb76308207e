"""Vehicles and photodiode layouts written in YAML: the shipped files, what a file or an
inline one may say, and the one clear error for what it may not."""

import dataclasses
from pathlib import Path

import numpy as np
import pytest
import yaml

from aira_drake.evaluation.sweep_spec import SweepSpec, expand
from aira_drake.guidance import rigs
from aira_drake.scenario import Scenario, load_scenario, validate_scenario
from aira_drake.typed_yaml import SceneError
from aira_drake.vehicle import airframe

REPO = Path(__file__).resolve().parents[2]
HALL = REPO / "scenes" / "los_hall.yaml"


@pytest.mark.parametrize("name", airframe.VEHICLE_NAMES)
def test_each_shipped_vehicle_file_holds_the_shipped_vehicle_exactly(name):
    from_file = airframe.resolve_vehicle(str(REPO / "scenes" / "vehicles" / f"{name}.yaml"))
    assert from_file == airframe.vehicle_params(name)


@pytest.mark.parametrize("name", ["aira", "mpd", "spd", "arpd3", "arpd6"])
def test_each_shipped_rig_file_holds_the_shipped_rig(name):
    from_file = rigs.resolve_rig(str(REPO / "scenes" / "rigs" / f"{name}.yaml"))
    shipped = rigs.make_rig(name)
    assert (from_file.name, from_file.law) == (shipped.name, shipped.law)
    assert [m.name for m in from_file.mounts] == [m.name for m in shipped.mounts]
    assert [m.motorized for m in from_file.mounts] == [m.motorized for m in shipped.mounts]
    # The files write cos(120 deg) * 4 cm as -0.02: equal to the rounding of a double.
    np.testing.assert_allclose([m.p_BP for m in from_file.mounts],
                               [m.p_BP for m in shipped.mounts], rtol=0, atol=1e-16)
    for a, b in zip(from_file.mounts, shipped.mounts):
        if not a.motorized:
            np.testing.assert_allclose(a.n_B, b.n_B, rtol=0, atol=1e-16)


def _vehicle_file(tmp_path, **changes):
    palm = dataclasses.asdict(airframe.vehicle_params("palm"))
    palm.update(changes)
    f = tmp_path / "drone.yaml"
    f.write_text(yaml.safe_dump({k: v for k, v in palm.items() if v is not None}))
    return f


@pytest.mark.parametrize("changes, key, words", [
    ({"mass_kg": -0.05}, "mass_kg", "> 0 kg"),
    ({"mass_kg": None}, "mass_kg", "missing"),
    ({"inertia_kg_m2": [1e-5, 1e-5, 5e-5]}, "inertia_kg_m2", "no rigid body"),
    ({"inertia_kg_m2": [1e-5, 1e-5]}, "inertia_kg_m2", "three"),
    ({"max_thrust_per_rotor_n": 0.1}, "max_thrust_per_rotor_n", "cannot hold"),
    ({"propeller_diameter_m": 0.08}, "propeller_diameter_m", "overlap"),
    ({"max_tilt_deg": 95.0}, "max_tilt_deg", "(0, 90)"),
    ({"motor_time_constant_s": 0.0}, "motor_time_constant_s", "> 0 s"),
    ({"name": None}, "name", "missing"),
])
def test_a_bad_airframe_ends_in_one_error_naming_its_key(tmp_path, changes, key, words):
    f = _vehicle_file(tmp_path, **changes)
    with pytest.raises(SceneError) as e:
        airframe.resolve_vehicle(str(f))
    assert e.value.key_path == key and words in e.value.problem, str(e.value)
    assert e.value.file == str(f)


def test_an_unknown_or_mistyped_airframe_key_is_named_by_the_typed_reader(tmp_path):
    f = _vehicle_file(tmp_path, mass_g=45.0)
    with pytest.raises(SceneError, match="mass_g: unknown key"):
        airframe.resolve_vehicle(str(f))
    f = _vehicle_file(tmp_path, arm_length_m="long")
    with pytest.raises(SceneError, match="arm_length_m: expected a number"):
        airframe.resolve_vehicle(str(f))


def _mount(name, p, n=(0.0, 0.0, -1.0), motorized=False):
    return rigs.PhotodiodeMount(name, list(p), list(n), motorized)


FRONT = _mount("front", [0.04, 0, -0.02], motorized=True)
LEFT = _mount("left", [-0.02, 0.035, -0.02])
RIGHT = _mount("right", [-0.02, -0.035, -0.02])


@pytest.mark.parametrize("rig, key, words", [
    (rigs.Rig("r", "arpd", [LEFT, _mount("side", [0.04, 0, 0], [1, 0, 0])]),
     "mounts[1].n_B", "within 30 deg"),
    (rigs.Rig("r", "arpd", [LEFT]), "mounts", "at least two fixed"),
    (rigs.Rig("r", "aira", [FRONT, dataclasses.replace(LEFT, motorized=True), RIGHT]),
     "mounts", "one motorized"),
    (rigs.Rig("r", "aira", [FRONT, LEFT, dataclasses.replace(RIGHT, name="left")]),
     "mounts[2].name", "its own"),
    (rigs.Rig("r", "mpd", [_mount("m", [0, 0, -0.02], motorized=True)]),
     "mounts[0].p_BP", "off the body's z axis"),
    (rigs.Rig("r", "arpd", [LEFT, _mount("zero", [0.04, 0, 0], [0, 0, 0])]),
     "mounts[1].n_B", "non-zero"),
    (rigs.Rig("r", "magic", [LEFT, RIGHT]), "law", "unknown law 'magic'"),
    (rigs.Rig("r", "", [LEFT, RIGHT]), "law", "missing"),
    (rigs.Rig("r", "arpd", [LEFT, RIGHT], descend_on_approach=True), "descend_on_approach",
     "only law aira"),
])
def test_a_bad_layout_ends_in_one_error_naming_its_key(rig, key, words):
    with pytest.raises(SceneError) as e:
        rigs.resolve_rig(rig, "s.yaml")
    assert e.value.key_path == f"rig.{key}" and words in e.value.problem, str(e.value)


def test_a_scenario_takes_inline_vehicles_and_rigs_and_files_beside_it(tmp_path):
    f = tmp_path / "s.yaml"
    f.write_text(f"scene_file: {HALL}\n"
                 "vehicle: !VehicleParams {name: heavy_palm, mass_kg: 0.06,\n"
                 "  inertia_kg_m2: [3.0e-5, 3.0e-5, 5.5e-5], arm_length_m: 0.046,\n"
                 "  max_thrust_per_rotor_n: 0.3, moment_ratio_m: 0.006,\n"
                 "  motor_time_constant_s: 0.05, collision_box_m: [0.11, 0.11, 0.04],\n"
                 "  max_tilt_deg: 20.0, max_speed_m_s: 1.0, propeller_diameter_m: 0.045}\n"
                 "rig: !Rig {name: wide, law: arpd, mounts: [\n"
                 "  {name: a, p_BP: [0.06, 0.0, -0.02], n_B: [0, 0, -1]},\n"
                 "  {name: b, p_BP: [-0.06, 0.0, -0.02], n_B: [0, 0, -1]}]}\n")
    scenario = load_scenario(f)
    assert airframe.resolve_vehicle(scenario.vehicle).mass_kg == 0.06
    assert rigs.resolve_rig(scenario.rig).mounts[1].p_BP == [-0.06, 0.0, -0.02]
    (tmp_path / "my_rig.yaml").write_text((REPO / "scenes" / "rigs" / "arpd3.yaml").read_text())
    f.write_text(f"scene_file: {HALL}\nrig: my_rig.yaml\n")
    assert rigs.resolve_rig(load_scenario(f).rig).name == "arpd3"  # found beside the file
    f.write_text(f"scene_file: {HALL}\nrig: !Rig {{name: wide, law: arpd, mounts: []}}\n")
    with pytest.raises(SceneError, match="rig.mounts: law arpd needs at least two"):
        load_scenario(f)
    f.write_text(f"scene_file: {HALL}\nvehicle: nowhere.yaml\n")
    with pytest.raises(SceneError, match=r"s.yaml: vehicle: vehicle file .*nowhere.yaml not"):
        load_scenario(f)


def test_a_sweep_labels_a_file_by_its_name_and_numbers_and_an_edit_makes_new_keys(tmp_path):
    rig_file = tmp_path / "my_rig.yaml"
    rig_file.write_text((REPO / "scenes" / "rigs" / "arpd3.yaml").read_text())
    spec = SweepSpec(scenario=Scenario(scene_file=str(HALL)), rigs=["arpd3", str(rig_file)],
                     starts=[[0.5, 0.0, 1.1]])
    named, from_file = expand(spec)
    assert named.rig == "arpd3" and named.key.count("rig=arpd3|") == 1
    assert from_file.rig.startswith("arpd3#") and from_file.rig in from_file.key
    validate_scenario(from_file.scenario)
    rig_file.write_text(rig_file.read_text().replace("0.04, 0.0", "0.05, 0.0"))
    assert expand(spec)[1].key != from_file.key  # rows of the old layout are not resumed


def test_a_motor_lag_too_quick_for_the_controller_rate_is_named():
    # tau_m = 10 ms makes the attitude loop 40 rad/s: ten samples a cycle need 64 Hz.
    quick = dataclasses.replace(airframe.vehicle_params("palm"), motor_time_constant_s=0.01)
    with pytest.raises(SceneError, match="controller_rate_hz: 50 Hz is too slow .* 63.7 Hz"):
        validate_scenario(Scenario(scene_file=str(HALL), vehicle=quick))
    validate_scenario(Scenario(scene_file=str(HALL), vehicle=quick, controller_rate_hz=100.0))
