"""Fingerprints of a fixed set of episodes, to show that a refactoring changed nothing.

    python scripts/episode_fingerprints.py --out out/fingerprints.json
    python scripts/episode_fingerprints.py --compare out/fingerprints.json

Each case is one scenario and seed flown to its end. Its fingerprint is the episode's
JSON record without the wall-clock fields, plus a SHA-256 of every logged signal (state,
readings, phase, tilt): two runs agree only if they are bit-identical. `--compare` runs
the cases again and lists every case and field that differs (exit status 1 if any).
A few light queries (direct and reflected irradiance) are fingerprinted the same way.
"""

import argparse
import dataclasses
import hashlib
import json
import sys
from pathlib import Path

import numpy as np

from aira_drake.scenario import Scenario, load_scenario
from aira_drake.light.light_field import point_irradiance
from aira_drake.light.reflections.model import default_cache_dir
from aira_drake.scene.loading import load_scene
from systems.run.episode_runner import simulate_episode

REPO_ROOT = Path(__file__).resolve().parents[1]
SCENES = REPO_ROOT / "scenes"
WALL_CLOCK_FIELDS = ("wall_time_s", "setup_time_s")


def _scenario(scene="los_hall.yaml", **fields) -> Scenario:
    return Scenario(scene_file=str(SCENES / scene), **fields)


def _from_file(name, **fields) -> Scenario:
    scenario = load_scenario(SCENES / "scenarios" / name)
    for key, value in fields.items():
        setattr(scenario, key, value)
    return scenario


def episode_cases() -> dict:
    """name -> Scenario: every rig, both vehicles, LOS, NLOS, daylight, lamp, faults."""
    los = dict(start=[3.0, 0.0, 1.1], start_yaw_deg=120.0)
    return {
        "demo_aira": _scenario(rig="aira", seed=1, **los),
        "aira_seed7": _scenario(rig="aira", seed=7, start=[6.0, 2.0, 1.1]),
        "mpd": _scenario(rig="mpd", seed=2, **los),
        "spd": _scenario(rig="spd", seed=3, start=[0.5, 0.3, 1.1], duration_s=60.0),
        "arpd3": _scenario(rig="arpd3", seed=4, start=[0.6, 0.2, 1.1]),
        "arpd6": _scenario(rig="arpd6", seed=5, start=[0.5, -0.4, 1.1]),
        "arpd16": _scenario(rig="arpd16", seed=6, start=[0.7, 0.0, 1.1]),
        "apriltag": _scenario(rig="apriltag", seed=1, start=[0.3, 0.1, 1.1],
                              duration_s=40.0),
        "mini2": _scenario(rig="aira", vehicle="mini2", seed=2, **los),
        "env4_south": _scenario("nlos_env4.yaml", rig="aira", start_name="south", seed=1,
                                reflection_bounces=3, duration_s=150.0),
        "env2": _scenario("nlos_env2.yaml", rig="aira", start_name=_first_start(
            "nlos_env2.yaml"), seed=2, reflection_bounces=3, duration_s=150.0),
        "env5_far": _scenario("nlos_env5.yaml", rig="aira", start_name="far", seed=3,
                              reflection_bounces=3, duration_s=150.0),
        "outdoor_arpd3": _scenario("outdoor.yaml", rig="arpd3", seed=1,
                                   start=[0.6, 0.3, 1.1]),
        "lamp": _scenario("los_hall_lamp.yaml", rig="aira", seed=1, **los),
        "ideal": _from_file("ideal.yaml"),
        "altimeter_interference": _from_file("altimeter_interference.yaml"),
        "faults_landing": _from_file("faults_landing.yaml"),
        "ideal_env4": _from_file(
            "ideal.yaml", scene_file=str(SCENES / "nlos_env4.yaml"),
            start_name="south", seed=4, reflection_bounces=3, duration_s=150.0),
    }


def _first_start(scene_name: str) -> str:
    return next(iter(load_scene(SCENES / scene_name).starts))


def light_cases() -> dict:
    """name -> (scene file, point, normal, bounces) of irradiance queries."""
    return {
        "hall_down_1m": ("los_hall.yaml", [1.0, 0.0, 1.1], [0, 0, -1], 3),
        "hall_side_10m": ("los_hall.yaml", [10.0, 0.0, 1.2], [-1, 0, 0], 0),
        "env4_beside_door": ("nlos_env4.yaml", [5.6, 1.0, 1.1], [-1, 0, 0], 3),
    }


def _digest(array) -> str:
    return hashlib.sha256(np.ascontiguousarray(array).tobytes()).hexdigest()


def episode_fingerprint(scenario: Scenario) -> dict:
    result, logs = simulate_episode(scenario)
    record = json.loads(json.dumps(dataclasses.asdict(result), default=float))
    for field in WALL_CLOCK_FIELDS:
        record.pop(field, None)
    for name, (times, data) in sorted(logs.items()):
        record[f"log:{name}"] = _digest(times) + ":" + _digest(data)
    return record


def light_fingerprint(scene_name, point, normal, bounces) -> dict:
    scene = load_scene(SCENES / scene_name)
    value = point_irradiance(scene, np.array(point, float), np.array(normal, float),
                             bounces=bounces, method="reference", cache_dir=default_cache_dir())
    return json.loads(json.dumps(value, default=float))


def fingerprints() -> dict:
    out = {}
    for name, scenario in episode_cases().items():
        out[f"episode:{name}"] = episode_fingerprint(scenario)
        print(f"{name}: {out[f'episode:{name}']['outcome']}", file=sys.stderr)
    for name, case in light_cases().items():
        out[f"light:{name}"] = light_fingerprint(*case)
    return out


def differences(before: dict, after: dict) -> list[str]:
    lines = []
    for case in sorted(set(before) | set(after)):
        if case not in before or case not in after:
            lines.append(f"{case}: only in {'after' if case in after else 'before'}")
            continue
        a, b = before[case], after[case]
        for key in sorted(set(a) | set(b)):
            if a.get(key) != b.get(key):
                lines.append(f"{case}.{key}: {a.get(key)!r} -> {b.get(key)!r}")
    return lines


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", help="write the fingerprints here (JSON)")
    parser.add_argument("--compare", help="fingerprints written before; list differences")
    args = parser.parse_args(argv)
    current = fingerprints()
    if args.out:
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        Path(args.out).write_text(json.dumps(current, indent=1, sort_keys=True))
    if args.compare:
        diff = differences(json.loads(Path(args.compare).read_text()), current)
        print("\n".join(diff) if diff else f"identical: {len(current)} cases")
        return 1 if diff else 0
    return 0


if __name__ == "__main__":
    sys.exit(main())
