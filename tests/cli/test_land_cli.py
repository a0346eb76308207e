"""The command line: scripts/land.py and scripts/demo.py in a subprocess."""

import json
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]


def run_script(*args, timeout=300, stdin=None):
    return subprocess.run([sys.executable, *args], cwd=REPO, capture_output=True, text=True,
                          timeout=timeout, stdin=stdin)


def test_land_writes_json_with_the_public_fields_and_an_html_replay(tmp_path):
    out_json, out_html = tmp_path / "ep.json", tmp_path / "ep.html"
    proc = run_script("scripts/land.py", "--scene", "scenes/los_hall.yaml", "--rig", "arpd3",
                      "--start", "0.4", "0.2", "1.1", "--seed", "4", "--json", str(out_json),
                      "--html", str(out_html))
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip().splitlines()[-1].startswith("landed: rig=arpd3")
    data = json.loads(out_json.read_text())
    for key in ("outcome", "landing_error_m", "landing_time_s", "sim_time_s",
                "wall_time_s", "setup_time_s", "phases"):
        assert key in data, key
    assert data["outcome"] == "landed" and data["landing_error_m"] < 0.1
    assert data["phases"][0][1] == "arpd" and data["phases"][-1][1] in ("descend", "landed")
    html = out_html.read_text()
    assert "<html" in html.lower() and len(html) > 100_000


def test_land_accepts_a_named_start_of_the_scene(tmp_path):
    out_json = tmp_path / "ep.json"
    proc = run_script("scripts/land.py", "--rig", "arpd6", "--start", "near_0_8m",
                      "--json", str(out_json))
    assert proc.returncode == 0, proc.stderr
    assert json.loads(out_json.read_text())["start_position_m"] == [0.8, 0.0, 1.1]


def test_land_bad_input_is_one_clear_message():
    proc = run_script("scripts/land.py", "--start", "nowhere")
    assert proc.returncode == 2
    assert "starts.nowhere" in proc.stderr and "no such start" in proc.stderr
    assert "Traceback" not in proc.stderr
    proc = run_script("scripts/land.py", "--rig", "arpd1")
    assert proc.returncode == 2 and "rig" in proc.stderr and "Traceback" not in proc.stderr


def assert_one_error_line(proc, *words):
    """Exit status 2 and stderr one line `error: ...` holding `words`, no traceback."""
    lines = proc.stderr.strip().splitlines()
    assert proc.returncode == 2 and len(lines) == 1, proc.stderr
    assert lines[0].startswith("error: "), proc.stderr
    for w in words:
        assert w in lines[0], proc.stderr


def test_land_refuses_a_negative_seed_in_one_line():
    proc = run_script("scripts/land.py", "--seed", "-3")
    assert_one_error_line(proc, "--seed", "0 .. 4294967295", "-3")


def test_land_refuses_an_empty_scene_file_in_one_line(tmp_path):
    empty = tmp_path / "empty.yaml"
    empty.write_text("")
    proc = run_script("scripts/land.py", "--scene", str(empty), "--reflections", "0")
    assert_one_error_line(proc, str(empty), "emitters", "no emitters to land on")


def test_land_refuses_a_scene_whose_mesh_is_not_a_mesh_in_one_line(tmp_path):
    junk = tmp_path / "chair.obj"
    junk.write_bytes(bytes(range(256)) * 16)  # not UTF-8 text, not any mesh format
    scene = tmp_path / "scene.yaml"
    scene.write_text((REPO / "scenes" / "los_hall.yaml").read_text()
                     + "meshes:\n  - {file: chair.obj, position: [5, 5, 0.5]}\n")
    proc = run_script("scripts/land.py", "--scene", str(scene), "--reflections", "0")
    assert_one_error_line(proc, str(scene), "meshes[0].file", str(junk),
                          "could not be read as a mesh")


def test_land_refuses_an_output_path_it_cannot_write_before_flying(tmp_path):
    a_file = tmp_path / "notes.txt"
    a_file.write_text("a regular file\n")
    out_json = a_file / "runs" / "ep.json"
    proc = run_script("scripts/land.py", "--json", str(out_json))
    assert_one_error_line(proc, "--json", str(out_json), f"{a_file} is a file")
    assert proc.stdout == ""  # refused before the episode, not after it
    proc = run_script("scripts/land.py", "--plot", str(tmp_path))
    assert_one_error_line(proc, "--plot", "is a directory")
    assert a_file.read_text() == "a regular file\n"


def test_land_with_meshcat_and_no_terminal_ends_without_its_prompt():
    # As under a job runner: stdin is not a terminal, so nobody can press Enter.
    proc = run_script("scripts/land.py", "--meshcat", "--rig", "arpd3", "--start", "0.4",
                      "0.2", "1.1", "--duration", "0.3", "--reflections", "0",
                      stdin=subprocess.DEVNULL)
    assert proc.returncode == 0, proc.stderr
    assert "Traceback" not in proc.stderr and "press Enter" not in proc.stdout
    assert proc.stdout.splitlines()[0].startswith("Meshcat: http")
