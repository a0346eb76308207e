"""End to end: scripts/paper.py on a tiny grid (tests/data/paper_tiny.yaml) runs every
stage, writes the eight figures and the report, and resumes without re-flying; the
figures and the report are redrawn from the files alone.

`make paper-quick` runs the same stages on scenes/paper/quick.yaml (minutes); this
test keeps to about a dozen short episodes.
"""

import dataclasses
import json
import shutil
import subprocess
import sys

import pytest

from aira_drake.evaluation.paper import experiments as ex
from aira_drake.evaluation.paper.figures import FIGURES
from aira_drake.evaluation.paper.grids import REPO_ROOT, load_grid, named_grid
from aira_drake.evaluation.paper.results_dir import experiment_csv
from aira_drake.evaluation.paper.values import PAPER_VALUES
from aira_drake.evaluation.results import load_results
from aira_drake.scene.loading import load_scene
from aira_drake.scene.schema import PaperSource
from aira_drake.typed_yaml import SceneError

TINY = "tests/data/paper_tiny.yaml"

# Runs a script in this interpreter, then fails if it imported anything that runs
# episodes (systems) or builds a Diagram (pydrake.systems).
NO_DIAGRAM = """
import runpy, sys
sys.argv = sys.argv[1:]
try:
    runpy.run_path(sys.argv[0], run_name="__main__")
except SystemExit as e:
    if e.code:
        raise
loaded = [m for m in sys.modules if m.split(".")[0] == "systems"
          or m.startswith("pydrake.systems")]
sys.exit(f"imported {loaded}" if loaded else 0)
"""


def run(*args):
    return subprocess.run([sys.executable, *args], cwd=REPO_ROOT, capture_output=True,
                          text=True, timeout=900)


# Wall-clock columns differ between runs of the same episode; everything else may not.
TIMING_COLUMNS = {"wall_time_s", "setup_time_s"}


def comparable(rows) -> dict:
    return {r["key"]: {k: v for k, v in r.items() if k not in TIMING_COLUMNS} for r in rows}


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    """The tiny grid run through scripts/paper.py: its results directory."""
    out = tmp_path_factory.mktemp("paper") / "tiny"
    first = run("scripts/paper.py", "--grid", TINY, "--out", str(out))
    assert first.returncode == 0, first.stderr[-3000:]
    return out


def test_tiny_grid_end_to_end_and_resume(tiny_run):
    out = tiny_run
    for name in FIGURES.values():
        assert (out / name).stat().st_size > 5_000, name
    report = (out / "report.md").read_text()
    assert "| fig | quantity | paper | simulated | ratio | verdict | reproduced by |" in report
    assert f"python scripts/paper.py --grid {TINY} --out {out} --only los" in report
    # report.json beside it: one entry per paper value, each disagreement explained.
    entries = json.loads((out / "report.json").read_text())
    assert [e["key"] for e in entries] == [v.key for v in PAPER_VALUES]
    assert all(e["reason"] and e["sensitivity"] for e in entries
               if e["verdict"].startswith("disagrees"))
    rows = load_results(experiment_csv(out, "los"))
    assert {r["rig"] for r in rows} == {"arpd3", "aira"}
    assert all(r["outcome"] in ("landed", "off_pad", "timeout", "lost", "crashed")
               for r in rows)
    light_field = load_results(experiment_csv(out, "light_field"))
    assert sorted(r["light_source"] for r in light_field) == ["ir_bulb", "vcsel_lens1"]
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["grid_file"] == TINY
    # Beyond the paper: the full-sun case flown by both receivers, and the ranges.
    beyond = load_results(experiment_csv(out, "beyond"))
    assert len(beyond) == 2 and {r["start_name"] for r in beyond} == {"six_m"}
    assert "## Beyond the paper: modulated beacons and a lock-in receiver" in report
    assert "| full sun | six_m | 0 / 1 |" in report
    assert "| `scenes/scenarios/lockin_sun.yaml` | 3.99 | saturated | 16.0 | 1e+05 Ohm |" \
        in report
    # Resumes: every episode is on disk, so nothing is flown again.
    again = run("scripts/paper.py", "--grid", TINY, "--out", str(out), "--only",
                "los,range,trajectories,report")
    assert again.returncode == 0, again.stderr[-3000:]
    assert "los: 2 episodes (0 run now)" in again.stdout
    assert "trajectories: 0 re-flown" in again.stdout
    assert len(load_results(experiment_csv(out, "los"))) == len(rows)
    (out / FIGURES[6]).unlink()
    redraw = run("-c", NO_DIAGRAM, "scripts/figures.py", str(out))
    assert redraw.returncode == 0 and (out / FIGURES[6]).is_file(), redraw.stderr
    report_again = run("-c", NO_DIAGRAM, "scripts/report.py", str(out))
    assert report_again.returncode == 0, report_again.stderr


def test_an_experiment_cut_mid_row_resumes_with_the_same_rows(tiny_run, tmp_path):
    out = tmp_path / "cut"
    shutil.copytree(tiny_run, out)
    path = experiment_csv(out, "range")
    complete = load_results(path)
    lines = path.read_text().splitlines(keepends=True)
    # Header and one row kept; the next half-written (a kill); the rest never started.
    path.write_text("".join(lines[:2]) + lines[2][: len(lines[2]) // 2])
    proc = run("scripts/paper.py", "--grid", TINY, "--out", str(out), "--only", "range")
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert f"range: {len(complete)} episodes ({len(complete) - 1} run now)" in proc.stdout
    assert path.read_text().startswith(lines[0] + lines[1])
    assert comparable(load_results(path)) == comparable(complete)


def test_an_experiment_on_dask_gives_the_same_rows(tiny_run, tmp_path):
    import distributed  # in the test extra: CI runs this

    from systems.run.paper import run_experiment

    grid = load_grid(REPO_ROOT / TINY)
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster:
        summary = run_experiment(grid, tmp_path, "los", workers=2,
                                 dask_scheduler=cluster.scheduler_address)
    assert summary.ran == 2 and not summary.failed, summary.failed
    assert comparable(load_results(experiment_csv(tmp_path, "los"))) == comparable(
        load_results(experiment_csv(tiny_run, "los")))


def test_a_bad_stage_or_grid_exits_with_a_message(tmp_path):
    proc = run("scripts/paper.py", "--grid", TINY, "--out", str(tmp_path), "--only", "lso")
    assert proc.returncode == 2 and "unknown stage(s) ['lso']" in proc.stderr
    bad = tmp_path / "bad.yaml"
    bad.write_text("los: {rigs: arpd3}\n")
    proc = run("scripts/paper.py", "--grid", str(bad), "--out", str(tmp_path / "p"))
    assert proc.returncode == 2 and "los.rigs" in proc.stderr
    assert "Traceback" not in proc.stderr


@pytest.mark.parametrize("name", ["quick", "full"])
def test_the_paper_grids_load_and_expand(name):
    grid = load_grid(named_grid(name))
    counts = {e: len(ex.experiment_episodes(grid, e)) for e in ex.EXPERIMENTS}
    assert counts["light_field"] == (len(grid.light_field.sources)
                                     * grid.light_field.grid.points_per_side ** 2)
    assert counts["nlos"] == sum(len(e.starts) * len(e.seeds) for e in grid.nlos.envs)
    if name == "full":
        assert all(len(e.starts) * len(e.seeds) == 10 for e in grid.nlos.envs)


def test_experiments_keep_the_seeds_and_starts_the_grid_names():
    grid = load_grid(REPO_ROOT / TINY)
    (nlos,) = ex.experiment_episodes(grid, "nlos")
    env = grid.nlos.envs[0]
    p_W = load_scene(REPO_ROOT / env.scene).starts[env.starts[0]]
    assert nlos.scenario.seed == env.seeds[0] and nlos.start_name == env.starts[0]
    assert nlos.scenario.start == p_W and nlos.scenario.reflection_bounces == 3
    los = ex.experiment_episodes(grid, "los")
    assert [e.scenario.seed for e in los] == grid.los.seeds * len(los)
    assert all(e.scenario.duration_s == grid.los.duration_s for e in los)
    # Every episode experiment reflects (3 bounces, as every scenario); a grid's
    # reflection_bounces: 0 asks for the hall's direct light only, NLOS keeping its own.
    assert grid.reflection_bounces == 3
    for experiment in ("light_field", "num_pd", "directions", "los", "range"):
        assert all(e.scenario.reflection_bounces == 3
                   for e in ex.experiment_episodes(grid, experiment)), experiment
    direct = dataclasses.replace(grid, reflection_bounces=0)
    assert {e.scenario.reflection_bounces for e in ex.experiment_episodes(direct, "los")} == {0}
    assert ex.experiment_episodes(direct, "nlos")[0].scenario.reflection_bounces == 3


def test_a_light_source_episode_flies_the_hall_with_only_its_pattern_swapped():
    from systems.run.batch import episode_scene

    grid = load_grid(REPO_ROOT / TINY)
    episodes = ex.experiment_episodes(grid, "light_field")
    assert [e.light_source for e in episodes] == grid.light_field.sources
    hall = load_scene(REPO_ROOT / grid.scene)
    for episode in episodes:
        expected = dataclasses.replace(hall, emitters=[dataclasses.replace(
            hall.emitters[0], pattern=PaperSource(name=episode.light_source))])
        assert episode_scene(episode.scenario, episode.light_source) == expected


def test_a_bad_grid_names_the_key(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("light_field: {sources: [laser]}\n")
    with pytest.raises(SceneError, match="light_field.sources"):
        load_grid(bad)
    bad.write_text("range: {trials: two}\n")
    with pytest.raises(SceneError, match="range.trials"):
        load_grid(bad)
    bad.write_text("reflection_bounces: -1\n")
    with pytest.raises(SceneError, match="reflection_bounces"):
        load_grid(bad)


def test_unknown_rigs_are_left_out_and_reported():
    grid = load_grid(REPO_ROOT / TINY)
    grid.los.rigs = ["arpd3", "no_such_rig"]
    episodes = ex.experiment_episodes(grid, "los")
    assert {e.scenario.rig for e in episodes} == {"arpd3"}
    assert "no_such_rig" in ex.unavailable_rigs(grid)
    grid.range.rigs = ["no_such_rig"]
    assert ex.experiment_episodes(grid, "range") == []


def test_camera_rigs_get_short_direction_probes_when_available():
    grid = load_grid(REPO_ROOT / TINY)
    if not ex.rig_available("apriltag"):
        assert ex.experiment_episodes(grid, "directions") == []
    grid.directions.camera_rigs = ["arpd3"]  # any rig make_rig knows stands in here
    episodes = ex.experiment_episodes(grid, "directions")
    assert len(episodes) == grid.directions.points_per_side ** 2 - 1  # not over the pad
    assert all(e.scenario.duration_s == grid.directions.camera_probe_s for e in episodes)
    assert all(e.scenario.start[2] == grid.directions.height_m for e in episodes)


def test_rows_are_read_in_the_grid_order_whatever_order_they_finished_in():
    grid = load_grid(REPO_ROOT / TINY)
    episodes = ex.experiment_episodes(grid, "range")
    rows = [{"key": "not in the grid"}] + [{"key": e.key} for e in reversed(episodes)]
    assert [r["key"] for r in ex.in_episode_order(rows, episodes)] == (
        [e.key for e in episodes] + ["not in the grid"])
