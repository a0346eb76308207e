"""Every paper figure renders a PNG from synthetic rows and light results."""

import math

import numpy as np

from aira_drake.evaluation.paper import plots as pp
from aira_drake.evaluation.paper.grids import REPO_ROOT
from aira_drake.scene.loading import load_scene

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def rows_for(rig, scene="los_hall.yaml", n=3, z=1.1, light_source=""):
    rows, k = [], 0
    for y in np.linspace(0.2, 1.0, n):
        for x in np.linspace(0.2, 1.0, n):
            outcome = ("landed", "off_pad", "timeout")[k % 3]
            touch = outcome != "timeout"
            rows.append(dict(rig=rig, scene=scene, light_source=light_source, start_x_m=x,
                             start_y_m=y, start_z_m=z, outcome=outcome,
                             landing_error_m=0.01 * k if touch else None,
                             landing_time_s=5.0 + k if touch else None,
                             final_x_m=0.01 * k, final_y_m=-0.01 * k, final_z_m=0.1))
            k += 1
    return rows


def track(outcome="landed"):
    s = np.linspace(0.0, 1.0, 50)
    return {"p": np.stack([1.0 - s, 0.5 - 0.5 * s, 1.1 - s]), "outcome": outcome,
            "rig": "arpd6", "scene": "los_hall.yaml"}


def assert_png(path):
    data = path.read_bytes()
    assert data[:8] == PNG_MAGIC and len(data) > 5_000


def light():
    d = [0.5, 1.0]
    tilts = np.arange(0, 91, 10.0)
    yaws = np.linspace(0, 360, 37)
    return {"tilt": {"height_m": 1.0, "distances_m": d, "tilts_deg": tilts.tolist(),
                     "readings_v": [np.cos(np.radians(tilts - 45)).tolist()] * 2,
                     "best_distances_m": [0.1, 1.0, 10.0], "best_tilt_deg": [80, 45, 5]},
            "yaw": {"height_m": 1.2, "distances_m": d, "yaws_deg": yaws.tolist(),
                    "side_v": [(2 + np.cos(np.radians(yaws))).tolist()] * 2,
                    "down_v": [(2 + 0.1 * np.cos(np.radians(yaws))).tolist()] * 2,
                    "range_distances_m": [0.3, 1.0, 3.0], "side_rms_deg": [1, 1, 2],
                    "down_rms_deg": [1, 5, 40], "accurate_deg": 10.0},
            "directions": {"height_m": 1.0, "points_xy": [[1, 0], [0, 1], [-1, -1]],
                           "rigs": {"arpd3": {"directions_first_trial":
                                              [[-1, 0], [0, -1], [0.7, 0.7]],
                                              "errors_deg": [[1, 2, 3], [2, 3, 4]]}}}}


def test_episode_figures_render(tmp_path):
    lf = (rows_for("arpd6", light_source="ir_bulb")
          + rows_for("arpd6", light_source="vcsel_lens1"))
    assert_png(pp.plot_light_field_comparison(lf, {"ir_bulb": [track()]}, tmp_path / "1.png"))
    npd = rows_for("arpd3") + rows_for("arpd16")
    assert_png(pp.plot_num_pd(npd, {"arpd3": [track("off_pad")]}, tmp_path / "2.png"))
    los = rows_for("arpd3", z=0.8) + rows_for("arpd3", z=1.2) + rows_for("aira")
    assert_png(pp.plot_los(los, tmp_path / "6.png", {"arpd3": 1.0}))
    rng = [dict(r, start_x_m=d * math.cos(k), start_y_m=d * math.sin(k))
           for k, r in enumerate(rows_for("aira")) for d in (0.6,)]
    assert_png(pp.plot_operating_range(rng, tmp_path / "7.png", 0.8))
    scene = load_scene(REPO_ROOT / "scenes" / "nlos_env1.yaml")
    nlos = [dict(r, scene="nlos_env1.yaml") for r in rows_for("aira", n=2)]
    assert_png(pp.plot_nlos(nlos, {"nlos_env1.yaml": [track("crashed")]},
                            {"nlos_env1.yaml": scene}, tmp_path / "8.png"))


def test_light_figures_render(tmp_path):
    assert_png(pp.plot_tilt_sweep(light(), tmp_path / "3.png"))
    assert_png(pp.plot_yaw_sweep(light(), tmp_path / "4.png"))
    camera = [dict(r, rig="apriltag") for r in rows_for("x", n=2)]
    assert_png(pp.plot_directions(light(), camera, tmp_path / "5.png", {"arpd3": 1.2}))
    assert_png(pp.plot_directions(light(), [], tmp_path / "5b.png"))


def test_an_empty_experiment_still_draws_a_labelled_figure(tmp_path):
    assert_png(pp.plot_los([], tmp_path / "empty.png"))
