"""Bad scene files end in one SceneError naming the file, the key path and the problem."""

import re
from pathlib import Path

import numpy as np
import pytest
import trimesh

from aira_drake.scene.loading import load_scene
from aira_drake.scene.schema import PaperSource
from aira_drake.typed_yaml import SceneError

REPO = Path(__file__).resolve().parents[2]

ROOM = "room: {min: [-3, -3, 0], max: [3, 3, 3]}\n"
EMITTER = "emitters:\n  - {name: bulb, position: [0, 0, 0.05], direction: [0, 0, 1]}\n"


def expect_error(tmp_path, text: str, key_path: str, *problem: str) -> SceneError:
    f = tmp_path / "bad_scene.yaml"
    f.write_text(text)
    with pytest.raises(SceneError) as info:
        load_scene(f)
    err = info.value
    msg = str(err)
    assert str(f) in msg, msg
    assert err.key_path == key_path, msg
    assert f": {key_path}: " in msg, msg
    for words in problem:
        assert words in msg, msg
    return err


def test_good_variant_of_the_test_scene_loads(tmp_path):
    # the base the bad variants below break, to show each failure is the edit's
    f = tmp_path / "ok.yaml"
    f.write_text(ROOM + EMITTER)
    scene = load_scene(f)
    assert scene.room.max == [3, 3, 3] and len(scene.emitters) == 1


@pytest.mark.parametrize("text", ["", "# a comment only\n", "---\n", "~\n"])
def test_an_empty_scene_file_is_the_empty_scene(tmp_path, text):
    # Drake's yaml_load_typed reads an empty text as "no data" and opens a file named
    # None instead: the empty document must reach it as {}.
    f = tmp_path / "empty.yaml"
    f.write_text(text)
    scene = load_scene(f)
    assert scene.room is None and scene.emitters == [] and scene.station is None


@pytest.mark.parametrize("text, words", [
    (b"room: {min: [", "not valid YAML: line 1, column 14: expected the node content"),
    (b"room: \xff\n", "not UTF-8 text (byte 6)"),
])
def test_a_file_that_is_not_yaml_is_one_line(tmp_path, text, words):
    f = tmp_path / "bad_scene.yaml"
    f.write_bytes(text)
    with pytest.raises(SceneError) as info:
        load_scene(f)
    message = str(info.value)
    assert message.startswith(f"{f}: <top level>: {words}") and "\n" not in message, message


@pytest.mark.parametrize("name, words", [("missing.yaml", "file not found"),
                                         ("a" * 300 + ".yaml", "cannot be read"),
                                         (".", "cannot be read (Is a directory)")])
def test_a_scene_path_that_is_no_readable_file(tmp_path, name, words):
    f = tmp_path / name
    with pytest.raises(SceneError, match=r"<top level>: " + re.escape(words)):
        load_scene(f)


def test_a_key_with_a_line_break_is_shown_as_its_repr(tmp_path):
    err = expect_error(tmp_path, '"col\\nour": red\n', "'col\\nour'", "unknown key")
    assert "\n" not in str(err)


def test_a_key_with_no_value_where_a_mapping_belongs(tmp_path):
    # Drake's loader would assert on the None
    expect_error(tmp_path, ROOM.replace("}", ", reflectance: }"), "room.reflectance",
                 "missing value", "RoomReflectance")


def test_unknown_key(tmp_path):
    expect_error(tmp_path, "room: {min: [-3, -3, 0], max: [3, 3, 3], colour: red}\n",
                 "room.colour", "unknown key 'colour'", "reflectance")


def test_unknown_top_level_key(tmp_path):
    expect_error(tmp_path, ROOM + "emiters: []\n", "emiters", "unknown key 'emiters'")


def test_wrong_type_string_for_list(tmp_path):
    expect_error(tmp_path, ROOM + "boxes:\n  - {center: here}\n", "boxes[0].center",
                 "expected a list of a number", "'here'")


def test_wrong_type_string_for_number(tmp_path):
    expect_error(tmp_path, ROOM + "station: {glass_transmittance: high}\n",
                 "station.glass_transmittance", "expected a number", "'high'")


@pytest.mark.parametrize("written, advice", [("1e-5", "write 1.0e-05"),
                                              ("2.5e3", "write 2500.0"),
                                              ("3E+2", "write 300.0")])
def test_an_exponent_yaml_reads_as_text_gets_the_spelling_it_reads(tmp_path, written,
                                                                    advice):
    # PyYAML (YAML 1.1) takes 1e-5 and 2.5e3 for strings; the message says how to write
    # them so that they are numbers.
    expect_error(tmp_path, ROOM + f"station: {{glass_thickness_m: {written}}}\n",
                 "station.glass_thickness_m", "expected a number", advice)
    f = tmp_path / "fixed.yaml"
    f.write_text(ROOM + f"station: {{glass_thickness_m: {advice.split()[-1]}}}\n")
    assert load_scene(f).station.glass_thickness_m == float(written)


def test_reflectance_above_one(tmp_path):
    text = ("room: {min: [-3, -3, 0], max: [3, 3, 3], "
            "reflectance: {floor: 0.3, ceiling: 0.8, walls: 1.2}}\n")
    expect_error(tmp_path, text, "room.reflectance.walls", "[0, 1]", "1.2")


def test_reflectance_below_zero(tmp_path):
    expect_error(tmp_path, ROOM + "boxes:\n  - {center: [1, 1, 0.5], reflectance: -0.1}\n",
                 "boxes[0].reflectance", "[0, 1]", "-0.1")


@pytest.mark.parametrize("power", ["0", "-0.5"])
def test_zero_or_negative_power(tmp_path, power):
    text = ROOM + ("emitters:\n  - {position: [0, 0, 0.05], direction: [0, 0, 1], "
                   f"radiant_power_w: {power}}}\n")
    expect_error(tmp_path, text, "emitters[0].radiant_power_w", "must be > 0 W",
                 str(float(power)))


def test_zero_length_direction(tmp_path):
    text = ROOM + "emitters:\n  - {position: [0, 0, 0.05], direction: [0, 0, 0]}\n"
    expect_error(tmp_path, text, "emitters[0].direction", "non-zero length")


@pytest.mark.parametrize("bounds", ["min: [-3, -3, 0], max: [3, -3, 3]",
                                    "min: [-3, -3, 2], max: [3, 3, 1]"])
def test_room_min_not_below_max(tmp_path, bounds):
    expect_error(tmp_path, f"room: {{{bounds}}}\n", "room", "must be below max")


def test_missing_mesh_file(tmp_path):
    text = ROOM + "meshes:\n  - {file: no_such_chair.obj}\n"
    expect_error(tmp_path, text, "meshes[0].file", "no_such_chair.obj", "not found")


@pytest.mark.parametrize("name", ["junk.obj", "junk.stl", "junk.ply", "junk.glb", "junk"])
def test_a_mesh_file_of_random_bytes(tmp_path, name):
    # trimesh's text formats fail on non-UTF-8 bytes needing charset_normalizer, which
    # is not installed; the binary ones on their headers: either is one SceneError.
    (tmp_path / name).write_bytes(np.random.default_rng(0).bytes(4096))
    text = ROOM + EMITTER + f"meshes:\n  - {{file: {name}, position: [1, 0, 0.2]}}\n"
    expect_error(tmp_path, text, "meshes[0].file", str(tmp_path / name),
                 "could not be read as a mesh")


def test_a_mesh_file_without_triangles(tmp_path):
    (tmp_path / "empty.obj").write_text("# no faces\n")
    text = ROOM + "meshes:\n  - {file: empty.obj}\n"
    expect_error(tmp_path, text, "meshes[0].file", "empty.obj", "no triangles")


def test_a_mesh_file_name_too_long_for_the_file_system(tmp_path):
    text = ROOM + f"meshes:\n  - {{file: {'a' * 300}.obj}}\n"
    expect_error(tmp_path, text, "meshes[0].file", "not found")


def test_emitter_inside_box(tmp_path):
    text = ROOM + EMITTER + "boxes:\n  - {center: [0, 0, 0.5], size: [1, 1, 1]}\n"
    expect_error(tmp_path, text, "emitters[0].position", "inside obstacle boxes[0]")


def test_emitter_inside_watertight_mesh(tmp_path):
    cube = trimesh.creation.box(extents=[0.4, 0.4, 0.4])
    assert cube.is_watertight
    cube.export(tmp_path / "cube.obj")
    text = ROOM + EMITTER + "meshes:\n  - {file: cube.obj, position: [0.1, 0, 0.1]}\n"
    expect_error(tmp_path, text, "emitters[0].position", "inside obstacle meshes[0]")
    # moved away, the same mesh is accepted
    ok = tmp_path / "ok.yaml"
    ok.write_text(ROOM + EMITTER + "meshes:\n  - {file: cube.obj, position: [1, 0, 0.2]}\n")
    assert len(load_scene(ok).meshes) == 1


@pytest.mark.parametrize("value", [".nan", ".inf", "-.inf"])
def test_non_finite_numbers(tmp_path, value):
    text = f"room: {{min: [-3, -3, 0], max: [3, {value}, 3]}}\n"
    expect_error(tmp_path, text, "room.max[1]", "expected a finite number")


def test_unknown_pattern_tag(tmp_path):
    text = ROOM + ("emitters:\n  - {position: [0, 0, 0.05], "
                   "pattern: !Gaussian {sigma_deg: 10}}\n")
    expect_error(tmp_path, text, "emitters[0].pattern", "unknown tag !Gaussian",
                 "!Lambertian")


@pytest.mark.parametrize("body", ["{}", "{order: 1, half_power_angle_deg: 60}"])
def test_lambertian_needs_exactly_one_key(tmp_path, body):
    text = ROOM + f"emitters:\n  - {{position: [0, 0, 0.05], pattern: !Lambertian {body}}}\n"
    expect_error(tmp_path, text, "emitters[0].pattern", "exactly one of 'order' or "
                 "'half_power_angle_deg'")


@pytest.mark.parametrize("table, key, words", [
    ("{angles_deg: [0, 30, 90], relative_intensity: [1, 0.5]}", "emitters[0].pattern",
     "same length"),
    ("{angles_deg: [5, 30, 90], relative_intensity: [1, 0.5, 0]}",
     "emitters[0].pattern.angles_deg", "must start at 0"),
    ("{angles_deg: [0, 60, 30], relative_intensity: [1, 0.5, 0]}",
     "emitters[0].pattern.angles_deg", "increase strictly"),
    ("{angles_deg: [0, 30, 90], relative_intensity: [1, -0.5, 0]}",
     "emitters[0].pattern.relative_intensity", ">= 0"),
])
def test_bad_tabulated_table(tmp_path, table, key, words):
    text = ROOM + f"emitters:\n  - {{position: [0, 0, 0.05], pattern: !Tabulated {table}}}\n"
    expect_error(tmp_path, text, key, words)


def test_default_scene_loads():
    scene = load_scene(REPO / "scenes" / "los_hall.yaml")
    np.testing.assert_array_equal(scene.room.min, [-15, -15, 0])
    np.testing.assert_array_equal(scene.room.max, [15, 15, 3])
    assert scene.station is not None and scene.station.pad_size == [0.20, 0.25]
    assert len(scene.emitters) == 1
    assert scene.emitters[0].pattern == PaperSource(name="ir_bulb")
    assert scene.emitters[0].position[2] < scene.station.position[2]  # bulb under glass
