"""End to end: scripts/paper.py on a tiny grid (tests/data/paper_tiny.yaml) runs every
stage, writes the eight figures and the report, and resumes without re-flying.

`make paper-quick` runs the same stages on scenes/paper/quick.yaml (minutes); this
test keeps to about a dozen short episodes.
"""

import json
import subprocess
import sys

import pytest

from systems.run import paper_episodes as pe
from aira_drake.evaluation.paper.grids import REPO_ROOT, load_grid, named_grid
from systems.run.paper import FIGURES
from aira_drake.typed_yaml import SceneError

TINY = "tests/data/paper_tiny.yaml"


def run(*args):
    return subprocess.run([sys.executable, *args], cwd=REPO_ROOT, capture_output=True,
                          text=True, timeout=900)


def test_tiny_grid_end_to_end_and_resume(tmp_path):
    out = tmp_path / "paper"
    first = run("scripts/paper.py", "--grid", TINY, "--out", str(out))
    assert first.returncode == 0, first.stderr[-3000:]
    for name in FIGURES.values():
        assert (out / name).stat().st_size > 5_000, name
    report = (out / "report.md").read_text()
    assert "| fig | quantity | paper | simulated | ratio | verdict | reproduced by |" in report
    assert f"python scripts/paper.py --grid {TINY} --out {out} --only los" in report
    rows = pe.load_rows(pe.experiment_csv(out, "los"))
    assert {r["rig"] for r in rows} == {"arpd3", "aira"}
    assert all(r["outcome"] in ("landed", "off_pad", "timeout", "lost", "crashed")
               for r in rows)
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["grid_file"] == TINY
    # Resumes: every episode is on disk, so nothing is flown again.
    again = run("scripts/paper.py", "--grid", TINY, "--out", str(out), "--only",
                "los,range,report")
    assert again.returncode == 0, again.stderr[-3000:]
    assert "los: 2 episodes (0 run now)" in again.stdout
    assert len(pe.load_rows(pe.experiment_csv(out, "los"))) == len(rows)
    (out / FIGURES[6]).unlink()
    redraw = run("scripts/figures.py", str(out))
    assert redraw.returncode == 0 and (out / FIGURES[6]).is_file(), redraw.stderr
    assert run("scripts/report.py", str(out)).returncode == 0


@pytest.mark.parametrize("name", ["quick", "full"])
def test_the_paper_grids_load_and_expand(name, tmp_path):
    grid = load_grid(named_grid(name))
    counts = {e: len(pe.experiment_specs(grid, e, tmp_path)) for e in pe.EXPERIMENTS}
    assert counts["light_field"] == (len(grid.light_field.sources)
                                     * grid.light_field.grid.points_per_side ** 2)
    assert counts["nlos"] == sum(len(e.starts) * len(e.seeds) for e in grid.nlos.envs)
    if name == "full":
        assert all(len(e.starts) * len(e.seeds) == 10 for e in grid.nlos.envs)


def test_a_bad_grid_names_the_key(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("light_field: {sources: [laser]}\n")
    with pytest.raises(SceneError, match="light_field.sources"):
        load_grid(bad)
    bad.write_text("range: {trials: two}\n")
    with pytest.raises(SceneError, match="range.trials"):
        load_grid(bad)


def test_source_scene_files_swap_only_the_pattern(tmp_path):
    from aira_drake.scene.loading import load_scene

    base = REPO_ROOT / "scenes" / "los_hall.yaml"
    path = pe.source_scene_file(base, "vcsel_lens2", tmp_path)
    scene, original = load_scene(path), load_scene(base)
    assert scene.emitters[0].pattern.name == "vcsel_lens2"
    assert scene.emitters[0].position == original.emitters[0].position
    assert pe.scene_source(path.name) == "vcsel_lens2"
    assert pe.source_scene_file(base, "ir_bulb", tmp_path) == base
    assert pe.scene_source(base.name) == "ir_bulb"


def test_unknown_rigs_are_left_out_and_reported(tmp_path):
    grid = load_grid(REPO_ROOT / TINY)
    grid.los.rigs = ["arpd3", "no_such_rig"]
    specs = pe.experiment_specs(grid, "los", tmp_path)
    assert {s.scenario.rig for s in specs} == {"arpd3"}
    assert "no_such_rig" in pe.unavailable_rigs(grid)


def test_camera_rigs_get_short_direction_probes_when_available(tmp_path):
    grid = load_grid(REPO_ROOT / TINY)
    if not pe.rig_available("apriltag"):
        assert pe.experiment_specs(grid, "directions", tmp_path) == []
    grid.directions.camera_rigs = ["arpd3"]  # any rig make_rig knows stands in here
    specs = pe.experiment_specs(grid, "directions", tmp_path)
    assert len(specs) == grid.directions.points_per_side ** 2 - 1  # not over the pad
    assert all(s.scenario.duration_s == grid.directions.camera_probe_s for s in specs)
    assert all(s.scenario.start[2] == grid.directions.height_m for s in specs)
