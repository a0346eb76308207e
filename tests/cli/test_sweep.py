"""Sweeps (aira_drake.evaluation.sweep_spec, systems.run.batch, scripts/sweep.py): the
grid, derived and given seeds, the results file, resuming, interruption, worker-count
independence and the Dask runner."""

import dataclasses
import hashlib
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from aira_drake.evaluation.results import (COLUMNS, HEADER_LINE, ResultsFile,
                                           ResultsFileError, completed_keys, format_row,
                                           load_results)
from aira_drake.evaluation.sweep_spec import SweepSpec, expand
from aira_drake.light import emitters
from aira_drake.scenario import Scenario
from aira_drake.scene.light_sources import scene_with_paper_source
from aira_drake.scene.loading import load_scene
from aira_drake.typed_yaml import SceneError
from systems.run.batch import run_sweep

REPO = Path(__file__).resolve().parents[2]
HALL = str(REPO / "scenes" / "los_hall.yaml")
LAMP_HALL = str(REPO / "scenes" / "los_hall_lamp.yaml")
# Wall-clock columns differ between runs of the same episode; everything else may not.
TIMING_COLUMNS = {"wall_time_s", "setup_time_s"}


def tiny_spec(**overrides) -> SweepSpec:
    """4 short episodes near the pad. The ArPD-3 rig lands from there in ~8 s on the
    ideal drone; the default (realistic) one's descent may stop to re-centre, so the
    episodes get 25 s."""
    fields = dict(scenario=Scenario(scene_file=HALL, rig="arpd3", duration_s=25.0),
                  starts=[[0.5, 0.0, 1.1], [0.0, 0.8, 1.0]], seeds=2, sweep_seed=11)
    fields.update(overrides)
    return SweepSpec(**fields)


def comparable(rows) -> dict:
    return {r["key"]: {k: v for k, v in r.items() if k not in TIMING_COLUMNS} for r in rows}


# ------------------------------------------------------------------ grid and seeds


def test_expand_is_the_full_grid_with_unique_keys_and_seeds():
    spec = SweepSpec(scenario=Scenario(scene_file=HALL), rigs=["aira", "arpd3", "mpd"],
                     starts=[[1.0, 0.0, 1.1]], start_names=["three_m", "six_m"],
                     start_yaws_deg=[0.0, 90.0], light_sources=["ir_bulb", "vcsel_lens1"],
                     seeds=3)
    episodes = expand(spec)
    assert len(episodes) == 3 * 3 * 2 * 2 * 3
    assert len({e.key for e in episodes}) == len(episodes)
    assert len({e.scenario.seed for e in episodes}) == len(episodes)
    named = [e for e in episodes if e.start_name == "six_m"]
    assert named and all(e.scenario.start == [0.0, 6.0, 1.0] and e.scenario.start_name == ""
                         for e in named)


def test_seeds_depend_on_the_parameters_only_not_on_order_or_the_rest_of_the_grid():
    full = expand(tiny_spec(rigs=["aira", "arpd3", "spd"], start_yaws_deg=[0.0, 45.0],
                            seeds=3))
    reordered = expand(tiny_spec(rigs=["spd", "aira", "arpd3"], start_yaws_deg=[45.0, 0.0],
                                 starts=[[0.0, 0.8, 1.0], [0.5, 0.0, 1.1]], seeds=3))
    subset = expand(tiny_spec(rigs=["spd"], start_yaws_deg=[45.0], seeds=2))
    seeds = {e.key: e.scenario.seed for e in full}
    assert seeds == {e.key: e.scenario.seed for e in reordered}
    assert all(seeds[e.key] == e.scenario.seed for e in subset)
    other_sweep = expand(tiny_spec(rigs=["aira", "arpd3", "spd"], start_yaws_deg=[0.0, 45.0],
                                   seeds=3, sweep_seed=12))
    assert all(seeds[e.key] != e.scenario.seed for e in other_sweep)


def test_given_seeds_are_used_as_they_are_one_replicate_each():
    episodes = expand(tiny_spec(seeds=1, episode_seeds=[0, 7]))
    assert [e.scenario.seed for e in episodes] == [0, 7, 0, 7]
    assert [e.replicate for e in episodes] == [0, 1, 0, 1]
    assert all(e.key.split("|")[-2] == f"seed={e.scenario.seed}" for e in episodes)
    # Another seed list keeps the keys (and so the rows) of the seeds both hold.
    more = expand(tiny_spec(seeds=1, episode_seeds=[7, 3]))
    assert {e.key for e in episodes} & {e.key for e in more} == {
        e.key for e in episodes if e.scenario.seed == 7}
    with pytest.raises(SceneError, match="episode_seeds"):
        expand(tiny_spec(seeds=2, episode_seeds=[1]))


def test_a_changed_base_setting_makes_new_keys_but_keeps_the_seeds():
    short, longer = expand(tiny_spec()), expand(
        tiny_spec(scenario=Scenario(scene_file=HALL, rig="arpd3", duration_s=20.0)))
    assert not {e.key for e in short} & {e.key for e in longer}
    assert [e.scenario.seed for e in short] == [e.scenario.seed for e in longer]


def test_direct_light_rows_keep_their_keys_and_the_reflecting_default_gets_new_ones():
    def keys(**fields):
        scenario = Scenario(scene_file=HALL, rig="arpd3", duration_s=10.0, **fields)
        return {e.key for e in expand(tiny_spec(scenario=scenario))}

    default, direct = keys(), keys(reflection_bounces=0)
    assert keys(reflection_bounces=3) == default and not default & direct
    # Rows flown when direct light was the default are found again under
    # reflection_bounces 0: their digest is over the settings that differ from it.
    old_digest = hashlib.sha256(json.dumps({"duration_s": 10.0}).encode()).hexdigest()[:8]
    assert all(k.endswith(f"|cfg={old_digest}") for k in direct)


@pytest.mark.parametrize("yaml_text, key, words", [
    ("rigs: [aira, arpd1]", "rigs[1]", "unknown rig 'arpd1'"),
    ("starts: [[1, 0, 1.1], [20, 0, 1.1]]", "starts[1]", "outside the room"),
    ("starts: [[1, 0]]", "starts[0]", "[x, y, z]"),
    ("start_names: [three_m, nowhere]", "start_names[1]", "no start 'nowhere'"),
    ("light_sources: [laser]", "light_sources[0]", "vcsel_lens1"),
    ("seeds: 0", "seeds", "at least 1"),
    ("episode_seeds: [1, -2]", "episode_seeds[1]", "0 .. 4294967295"),
    ("rig: [aira]", "rig", "unknown key"),
    ("scenes: [missing.yaml]", "scenes[0]", "file not found"),
    ("scenario: {rig: xyz}", "scenario.rig", "xyz"),
    ("scenario_file: ../s.yaml\nscenario: {rig: aira}", "scenario", "not both"),
])
def test_a_bad_spec_raises_an_error_naming_the_file_and_key(tmp_path, yaml_text, key, words):
    spec_file = tmp_path / "bad.yaml"
    base = f"scenario_file: {REPO / 'scenes/scenarios/default_landing.yaml'}\n"
    spec_file.write_text(("" if yaml_text.startswith("scenario") else base) + yaml_text)
    with pytest.raises(SceneError) as error:
        expand(spec_file)
    message = str(error.value)
    assert str(spec_file) in message and f"{key}:" in message and words in message, message


def test_a_light_source_swaps_the_pattern_of_the_landing_light_only():
    hall = load_scene(HALL)
    swapped = scene_with_paper_source(hall, "vcsel_no_lens")
    (bulb,), (vcsel,) = emitters.emitters_from_scene(hall), emitters.emitters_from_scene(swapped)
    assert hall.emitters[0].pattern.name == "ir_bulb"  # the input is not mutated
    assert swapped.emitters[0] == dataclasses.replace(hall.emitters[0],
                                                      pattern=swapped.emitters[0].pattern)
    # The no-lens VCSEL is a donut: dark on its axis, where the bulb is brightest.
    on_axis = np.array([[0.0, 0.0, 1.0]])
    assert vcsel.intensity_w_sr(on_axis)[0] < 0.5 * bulb.intensity_w_sr(on_axis)[0]
    # A second light (the lamp) is not the landing light: it keeps its own pattern.
    lamp_hall = load_scene(LAMP_HALL)
    lamp_swapped = scene_with_paper_source(lamp_hall, "vcsel_lens1")
    assert lamp_swapped.emitters[0].pattern.name == "vcsel_lens1"
    assert lamp_swapped.emitters[1] == lamp_hall.emitters[1]
    with pytest.raises(ValueError, match="unknown light source"):
        scene_with_paper_source(hall, "laser")


# ------------------------------------------------------------------ the results file


def a_row(key: str, **values) -> dict:
    row = {name: None for name in COLUMNS}
    row.update(key=key, scene="s.yaml", light_source="", rig="aira", vehicle="palm",
               start_name="", start_x_m=0.1, start_y_m=1 / 3, start_z_m=1.1,
               start_yaw_deg=0.0, replicate=0, seed=5, duration_s=10.0,
               reflection_bounces=0, outcome="timeout", sim_time_s=10.0, wall_time_s=0.5,
               setup_time_s=0.1, final_x_m=0.0, final_y_m=0.0, final_z_m=1.0, los_jumps=0,
               los_jumps_s=[], phases=[[0.0, "arpd"]])
    row.update(values)
    return row


def test_rows_round_trip_with_types_and_an_unterminated_tail_is_cut_not_counted(tmp_path):
    path = tmp_path / "r.csv"
    first = a_row("a", outcome="landed", landing_error_m=0.0123456789012345,
                  landing_time_s=7.5, crash_point_m=None, los_jumps=2, los_jumps_s=[1.5, 3.25])
    with ResultsFile(path) as results:
        assert results.keys == set()
        results.append(first)
        results.append(a_row("b", crash_point_m=[1.0, 2.0, 0.5], outcome="crashed"))
    assert load_results(path) == [first, a_row("b", crash_point_m=[1.0, 2.0, 0.5],
                                            outcome="crashed")]
    complete = path.read_bytes()
    half = format_row(a_row("c"))[:40]
    path.write_bytes(complete + half.encode())  # a kill in the middle of a write
    assert [r["key"] for r in load_results(path)] == ["a", "b"]
    with ResultsFile(path) as results:
        assert results.keys == {"a", "b"}
        assert path.read_bytes() == complete
        results.append(a_row("c"))
    assert [r["key"] for r in load_results(path)] == ["a", "b", "c"]


def test_a_results_file_is_locked_and_foreign_columns_are_refused(tmp_path):
    path = tmp_path / "r.csv"
    with ResultsFile(path):
        with pytest.raises(ResultsFileError, match="another sweep"):
            ResultsFile(path).__enter__()
    other = tmp_path / "other.csv"
    other.write_text("key,outcome\nx,landed\n")
    with pytest.raises(ResultsFileError, match="columns"):
        ResultsFile(other).__enter__()
    assert other.read_text() == "key,outcome\nx,landed\n"


@pytest.mark.parametrize("content", [
    b"date,temperature\n2024-05-01,21.5\n",  # another program's CSV
    b"notes without a newline",  # would have been cut as a half-written header
    bytes(range(256)) * 4,  # not text
    b"\n\n",
])
def test_a_file_that_is_not_a_results_file_is_refused_and_left_as_it_is(tmp_path, content):
    path = tmp_path / "mine.csv"
    path.write_bytes(content)
    for read_or_append in (completed_keys, lambda p: ResultsFile(p).__enter__()):
        with pytest.raises(ResultsFileError, match="not a sweep's results file"):
            read_or_append(path)
    assert path.read_bytes() == content
    # An empty file, or a header cut by a kill during the first write, is a results file.
    for start in (b"", HEADER_LINE[:20].encode()):
        path.write_bytes(start)
        assert completed_keys(path) == set()
        with ResultsFile(path):
            pass
        assert path.read_text() == HEADER_LINE


# ------------------------------------------------------------------ running episodes


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The tiny grid run in this process: (results path, rows)."""
    path = tmp_path_factory.mktemp("sweep") / "reference.csv"
    summary = run_sweep(tiny_spec(), path, workers=0, progress=False)
    assert summary.ran == 4 and not summary.failed, summary.failed
    return path, load_results(path)


def test_the_tiny_grid_lands_and_rows_carry_parameters_and_results(reference):
    _, rows = reference
    assert len(rows) == 4
    for row in rows:
        assert row["rig"] == "arpd3" and row["scene"] == "los_hall.yaml"
        assert row["outcome"] == "landed", row
        assert 0 <= row["landing_error_m"] < 0.1 and row["landing_time_s"] < 25.0
        assert abs(row["final_x_m"]) < 0.1 and abs(row["final_y_m"]) < 0.1
    assert len({r["seed"] for r in rows}) == 4


def test_two_worker_processes_give_the_same_rows_as_one_process(reference, tmp_path):
    path = tmp_path / "two.csv"
    summary = run_sweep(tiny_spec(), path, workers=2, progress=False)
    assert summary.ran == 4 and not summary.failed, summary.failed
    assert comparable(load_results(path)) == comparable(reference[1])


def test_a_rerun_runs_only_the_missing_episodes_and_keeps_every_row(reference, tmp_path):
    source, rows = reference
    lines = source.read_text().splitlines(keepends=True)
    path = tmp_path / "resume.csv"
    # Header and two rows kept; the third half-written (killed); the fourth never started.
    path.write_text("".join(lines[:3]) + lines[3][: len(lines[3]) // 2])
    summary = run_sweep(tiny_spec(), path, workers=0, progress=False)
    assert (summary.total, summary.already_done, summary.ran) == (4, 2, 2)
    assert path.read_text().startswith("".join(lines[:3]))
    assert comparable(load_results(path)) == comparable(rows)
    again = run_sweep(tiny_spec(), path, workers=0, progress=False)
    assert (again.already_done, again.ran) == (4, 0)


def test_the_dask_runner_gives_the_same_rows_on_a_local_cluster(reference, tmp_path):
    import distributed  # in the test extra: CI runs this
    path = tmp_path / "dask.csv"
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster:
        summary = run_sweep(tiny_spec(), path, dask_scheduler=cluster.scheduler_address,
                            progress=False)
    assert summary.ran == 4 and not summary.failed, summary.failed
    assert comparable(load_results(path)) == comparable(reference[1])


def test_a_sweep_killed_partway_resumes_from_where_it_stopped(tmp_path):
    spec_file, out = tmp_path / "grid.yaml", tmp_path / "results.csv"
    spec_file.write_text(
        f"scenario: {{scene_file: {HALL}, rig: arpd3, duration_s: 10.0}}\n"
        "starts: [[0.5, 0.0, 1.1], [0.0, 0.8, 1.0]]\nstart_yaws_deg: [0.0, 90.0]\nseeds: 2\n")
    # Its own session: afterwards no process of its group (workers included) may remain.
    proc = subprocess.Popen([sys.executable, "scripts/sweep.py", str(spec_file), "--out",
                             str(out), "--workers", "2", "--quiet"], cwd=REPO,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)
    deadline = time.monotonic() + 120
    while len(load_results(out)) < 2 and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.1)
    proc.send_signal(signal.SIGTERM)
    _, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 130, stderr
    assert "resume" in stderr
    assert _group_ends(proc.pid, within_s=10), "worker processes outlived the sweep"
    done = load_results(out)
    assert 2 <= len(done) < 8
    before = out.read_text()
    summary = run_sweep(spec_file, out, workers=0, progress=False)
    assert (summary.already_done, summary.ran) == (len(done), 8 - len(done))
    assert out.read_text().startswith(before)
    assert len({r["key"] for r in load_results(out)}) == 8


def _group_ends(pgid: int, within_s: float) -> bool:
    deadline = time.monotonic() + within_s
    while time.monotonic() < deadline:
        try:
            os.killpg(pgid, 0)
        except ProcessLookupError:
            return True
        time.sleep(0.1)
    return False


def test_sweep_script_reports_a_bad_spec_and_exits_2(tmp_path):
    spec_file = tmp_path / "bad.yaml"
    spec_file.write_text("rigs: [aira, nope]\n")
    proc = subprocess.run([sys.executable, "scripts/sweep.py", str(spec_file), "--out",
                           str(tmp_path / "r.csv"), "--dry-run"], cwd=REPO,
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and "rigs[1]" in proc.stderr, proc.stderr


def test_sweep_script_refuses_an_out_file_that_another_program_wrote(tmp_path):
    spec_file = tmp_path / "spec.yaml"
    spec_file.write_text(f"scenario_file: {REPO / 'scenes/scenarios/default_landing.yaml'}\n"
                         "rigs: [arpd3]\n")
    out = tmp_path / "X.csv"
    out.write_text("date,temperature\n2024-05-01,21.5\n")
    for dry_run in (["--dry-run"], []):
        proc = subprocess.run([sys.executable, "scripts/sweep.py", str(spec_file), "--out",
                               str(out), "--workers", "0", "--quiet", *dry_run], cwd=REPO,
                              capture_output=True, text=True, timeout=120)
        lines = proc.stderr.strip().splitlines()
        assert proc.returncode == 2 and len(lines) == 1, proc.stderr
        assert lines[0].startswith(f"error: {out}: not a sweep's results file"), proc.stderr
        assert out.read_text() == "date,temperature\n2024-05-01,21.5\n"


def test_a_failing_episode_is_reported_not_appended_and_the_others_still_run(tmp_path):
    dark = tmp_path / "dark.yaml"  # a station without a light: the diagram refuses it
    dark.write_text("station: {position: [0.0, 0.0, 0.10]}\n")
    open_ground = REPO / "tests" / "scenes" / "open_ground.yaml"
    path = tmp_path / "r.csv"
    spec = tiny_spec(scenes=[str(dark), str(open_ground)], starts=[[0.5, 0.0, 1.1]], seeds=1)
    summary = run_sweep(spec, path, workers=0, progress=False)
    assert summary.ran == 1 and len(summary.failed) == 1
    key, error = summary.failed[0]
    assert "scene=dark.yaml" in key and "no emitters" in error
    assert [r["scene"] for r in load_results(path)] == ["open_ground.yaml"]


def test_a_worker_builds_the_scene_with_the_swept_light_source():
    from systems.run.batch import prepared_scene

    # vcsel_lens1: the source the paper pipeline's tiny grid flies in the hall too, so the
    # two share one reflection precomputation.
    (episode,) = expand(tiny_spec(starts=[[0.5, 0.0, 1.1]], seeds=1,
                                  light_sources=["vcsel_lens1"]))
    scene, geometry, reflections = prepared_scene(episode.scenario, episode.light_source)
    assert [e.pattern.name for e in scene.emitters] == ["vcsel_lens1"]
    # the reflections (3 bounces, the default) are those of the swapped light
    assert reflections.bounces == 3
    (source,) = reflections.emitters
    swapped = emitters.emitters_from_scene(scene)[0]
    theta = np.linspace(0.0, np.pi, 19)
    np.testing.assert_array_equal(source.pattern.intensity_per_watt(theta),
                                  swapped.pattern.intensity_per_watt(theta))
