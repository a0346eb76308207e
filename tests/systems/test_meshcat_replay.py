"""Landing runs recorded into self-contained HTML replays, rendered by headless Chromium
and checked from the screenshots.

Most tests use a stand-in diagram: a free box "drone" thrown over a welded floor with a
translucent pad, readings/tilt/phase from trajectory sources. The last one records a
real short episode through simulate_episode (MakeLandingDiagram's own visualisation and
camera). Chromium is required (CI installs it); set AIRA_ALLOW_NO_CHROMIUM=1 to skip
where it is missing.
"""

import base64
import colorsys
import os
import re
import shutil
import signal
import subprocess

import numpy as np
import pytest
from PIL import Image
from pydrake.geometry import Box, Meshcat
from pydrake.math import RigidTransform
from pydrake.multibody.math import SpatialVelocity
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph, CoulombFriction
from pydrake.multibody.tree import SpatialInertia
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from aira_drake.guidance import state as guidance_state
from aira_drake.scenario import Scenario
from aira_drake.scene.schema import Emitter, Scene, Station
from systems.plant import scene_plant
from systems.run.episode_runner import simulate_episode
from systems.viz.visualization import AddLandingVisualization, SaveHtmlReplay
from systems.viz.visualization_helpers import PHASE_PALETTE

# Colours of the stand-in scene, picked far in hue from the phase colours in use
# (blue 218 deg, orange 33 deg) and from each other.
FLOOR_RGBA = np.array([0.35, 0.60, 0.35, 1.0])  # green, hue 120 deg
PAD_RGBA = np.array([0.90, 0.85, 0.15, 0.5])  # translucent yellow glass, hue 56 deg
DRONE_RGBA = np.array([0.90, 0.10, 0.90, 1.0])  # magenta, hue 300 deg
PHASES = ["search", "descend", "landed"]
PHASE_SWITCH_S = 0.5  # s, "search" -> "descend"
DURATION_S = 1.0  # s
MID_S = 0.3  # s, a replay time in "search" with the drone still in the air
CHROMIUM_FLAGS = [
    "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
    "--disable-background-networking", "--disable-component-update", "--disable-sync",
    "--enable-unsafe-swiftshader", "--use-angle=swiftshader",
    # Without it Chromium 156 (Debian 12) sometimes never ends the virtual time budget on
    # these WebGL pages and hangs until the timeout (2 of 6 tries here; 0 of 12 with it).
    "--run-all-compositor-stages-before-draw",
]
VIRTUAL_TIME_BUDGET_MS = 6000  # > the 1 s animation plus loading and WebGL drawing
# s per attempt. Headless Chromium now and then never finishes a virtual-time page
# (a browser flake, not the replay's: the same file renders on the next try), so a hung
# attempt is killed and retried with a fresh profile.
CHROMIUM_TIMEOUT_S = 60
CHROMIUM_ATTEMPTS = 3


def normals_B(tilt_rad):
    return np.array([[np.sin(tilt_rad), 0.0, np.cos(tilt_rad)], [0, 0, 1.0], [0, 0, 1.0]])


def record_run(html_path):
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, time_step=1e-3)
    world = plant.world_body()
    floor = (RigidTransform([0.0, 0.0, -0.05]), Box(4.0, 4.0, 0.1))
    plant.RegisterVisualGeometry(world, *floor, "floor", FLOOR_RGBA)
    plant.RegisterCollisionGeometry(world, *floor, "floor", CoulombFriction(0.5, 0.5))
    plant.RegisterVisualGeometry(world, RigidTransform([0.0, 0.0, 0.098]),
                                 Box(0.20, 0.25, 0.004), "pad", PAD_RGBA)
    drone = plant.AddRigidBody("drone", SpatialInertia.SolidBoxWithMass(0.03, 0.1, 0.1, 0.03))
    plant.RegisterVisualGeometry(drone, RigidTransform(), Box(0.1, 0.1, 0.03), "drone",
                                 DRONE_RGBA)
    plant.RegisterCollisionGeometry(drone, RigidTransform(), Box(0.1, 0.1, 0.03), "drone",
                                    CoulombFriction(0.5, 0.5))
    plant.Finalize()

    readings = builder.AddSystem(TrajectorySource(PiecewisePolynomial.FirstOrderHold(
        [0.0, DURATION_S], [[0.2, 1.5], [1.0, 3.7], [3.7, 3.7]])))
    tilt = builder.AddSystem(TrajectorySource(PiecewisePolynomial.FirstOrderHold(
        [0.0, DURATION_S], [[0.0, 0.8]])))
    phase = builder.AddSystem(TrajectorySource(PiecewisePolynomial.ZeroOrderHold(
        [0.0, PHASE_SWITCH_S, DURATION_S], [[0.0, 1.0, 1.0]])))
    meshcat = Meshcat()
    AddLandingVisualization(
        builder, meshcat, scene_graph=scene_graph, plant=plant, drone_body=drone,
        scene=Scene(station=Station(), emitters=[Emitter()]),
        photodiode_positions_B=[[0.04, 0, 0.016], [-0.04, 0, 0.016], [0, 0.04, 0.016]],
        photodiode_normals_B_fn=normals_B, readings_port=readings.get_output_port(),
        tilt_port=tilt.get_output_port(), phase_port=phase.get_output_port(),
        phase_names=PHASES, camera_offset_W=(-0.5, -0.9, 0.55))
    diagram = builder.Build()
    simulator = Simulator(diagram)
    plant_context = plant.GetMyMutableContextFromRoot(simulator.get_mutable_context())
    plant.SetFreeBodyPose(plant_context, drone, RigidTransform([-0.5, 0.0, 0.6]))
    plant.SetFreeBodySpatialVelocity(plant_context, drone,
                                     SpatialVelocity(np.zeros(3), [0.6, 0.1, 0.0]))
    meshcat.StartRecording(frames_per_second=30.0)
    simulator.AdvanceTo(DURATION_S)
    SaveHtmlReplay(meshcat, html_path)


@pytest.fixture(scope="module")
def replay_html(tmp_path_factory):
    path = tmp_path_factory.mktemp("replay") / "landing_replay.html"
    record_run(path)
    return path


def chromium_or_skip():
    for candidate in (shutil.which("chromium"), "/usr/bin/chromium"):
        if candidate and os.access(candidate, os.X_OK):
            return candidate
    reason = "headless Chromium not found (apt-get install chromium)"
    if os.environ.get("AIRA_ALLOW_NO_CHROMIUM") == "1":
        pytest.skip(reason + "; skipped because AIRA_ALLOW_NO_CHROMIUM=1")
    pytest.fail(reason + "; set AIRA_ALLOW_NO_CHROMIUM=1 to skip this test")


def screenshot(chromium, html_path, png_path, user_data_dir):
    stderr = ""
    for attempt in range(CHROMIUM_ATTEMPTS):
        command = [chromium, *CHROMIUM_FLAGS, f"--user-data-dir={user_data_dir}_{attempt}",
                   f"--screenshot={png_path}", "--window-size=800,600",
                   f"--virtual-time-budget={VIRTUAL_TIME_BUDGET_MS}", html_path.as_uri()]
        # Its own process group, so a hung browser goes with all its child processes.
        proc = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                                text=True, start_new_session=True)
        try:
            _, err = proc.communicate(timeout=CHROMIUM_TIMEOUT_S)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.communicate()
            stderr = f"attempt {attempt + 1} timed out after {CHROMIUM_TIMEOUT_S} s"
            continue
        stderr = f"rc={proc.returncode}\n{err[-3000:]}"
        if png_path.is_file():
            break
    if os.environ.get("AIRA_KEEP_SCREENSHOTS"):
        shutil.copy(png_path, os.environ["AIRA_KEEP_SCREENSHOTS"] + "_" + png_path.name)
    assert png_path.is_file(), f"no screenshot after {CHROMIUM_ATTEMPTS} attempts; {stderr}"
    return np.asarray(Image.open(png_path).convert("RGB"), float) / 255.0


def hue_mask(image, rgba, hue_tol_deg=10.0, min_saturation=0.35, min_value=0.2):
    """Pixels whose hue is within hue_tol_deg of the colour's, saturated and not dark."""
    hsv = np.asarray(Image.fromarray((image * 255).astype(np.uint8)).convert("HSV"), float)
    hue = hsv[..., 0] * 360.0 / 255.0
    target = colorsys.rgb_to_hsv(*rgba[:3])[0] * 360.0
    delta = np.abs((hue - target + 180.0) % 360.0 - 180.0)
    return ((delta <= hue_tol_deg) & (hsv[..., 1] / 255 >= min_saturation)
            & (hsv[..., 2] / 255 >= min_value))


def with_seek(html_path, out_path, time_s):
    """A copy of the replay that pauses the animation and jumps to time_s."""
    html = html_path.read_text()
    script = ("<script>setTimeout(function() { viewer.animator.pause(); "
              f"viewer.animator.seek({time_s}); }}, 2500);</script>\n")
    cut = html.rindex("</body>")
    out_path.write_text(html[:cut] + script + html[cut:])
    return out_path


def test_replay_html_is_self_contained(replay_html):
    html = replay_html.read_text()
    # Nothing the browser would fetch from elsewhere: no script/link/img sources, CSS
    # urls or imports; every literal fetch() is of an embedded data: URI.
    assert not re.findall(r"<script\b[^>]*\bsrc\s*=", html, flags=re.I)
    assert not re.findall(r"<(?:link|img|iframe)\b[^>]*\b(?:href|src)\s*=\s*[\"']?"
                          r"(?:https?:)?//", html, flags=re.I)
    assert not re.findall(r"(?:url\(|@import|import\s*\()\s*[\"']?(?:https?:)?//", html,
                          flags=re.I)
    fetched = re.findall(r"fetch\(\s*[\"']([^\"']*)[\"']", html)
    assert fetched and all(url.startswith("data:") for url in fetched)
    # The embedded messages hold the scene, the overlay and the recorded animation.
    payload = b"".join(base64.b64decode(url.split(",", 1)[1]) for url in fetched)
    for needle in (b"set_animation", b"/drake/visualizer", b"/aira/hud/phase/1",
                   b"/aira/trajectory/00009", b"image/png"):
        assert needle in payload, needle
    assert b"/aira/trajectory/00010" not in payload  # 10 samples in 1 s at 0.1 s


def test_replay_renders_the_run_in_headless_chromium(replay_html, tmp_path):
    chromium = chromium_or_skip()
    end = screenshot(chromium, replay_html, tmp_path / "end.png", tmp_path / "profile_end")
    mid_html = with_seek(replay_html, tmp_path / "mid.html", MID_S)
    mid = screenshot(chromium, mid_html, tmp_path / "mid.png", tmp_path / "profile_mid")

    for image in (end, mid):
        assert image.shape == (600, 800, 3)
        assert image.mean(axis=-1).std() > 0.05  # not a blank page
        floor = hue_mask(image, FLOOR_RGBA).mean()
        assert 0.2 < floor < 0.95, floor
        glass = PAD_RGBA[3] * PAD_RGBA[:3] + (1 - PAD_RGBA[3]) * FLOOR_RGBA[:3]
        pad = hue_mask(image, glass, hue_tol_deg=8.0).mean()
        assert 0.002 < pad < 0.05, pad

    blue_mid, blue_end = (hue_mask(i, PHASE_PALETTE[0]).sum() for i in (mid, end))
    orange_mid, orange_end = (hue_mask(i, PHASE_PALETTE[1], 6.0).sum() for i in (mid, end))
    # "search" label and sphere at 0.3 s, "descend" ones at the end (the blue path flown
    # during "search" stays in both).
    assert blue_mid > blue_end + 1000, (blue_mid, blue_end)
    assert orange_end > 1000 and orange_mid < 0.1 * orange_end, (orange_mid, orange_end)

    # The drone (SceneGraph geometry, animated by the recording) is higher in the image
    # at 0.3 s than after it has fallen onto the floor.
    rows_mid, rows_end = (np.nonzero(hue_mask(i, DRONE_RGBA, 8.0))[0] for i in (mid, end))
    assert len(rows_mid) > 100 and len(rows_end) > 100
    assert rows_end.mean() > rows_mid.mean() + 15, (rows_mid.mean(), rows_end.mean())


# The real episode: arpd3 from 0.4 m off the pad, 1 m above it; lands in ~7.4 s of
# simulated time (~2 s of wall time).
# Direct light only: with reflections the floor carries the reflected-light heat map
# (tests/systems/test_light_display.py), and the colour masks below look for the plain
# grey floor of systems/plant/scene_plant.py.
REAL_SCENARIO = dict(rig="arpd3", start=[0.4, 0.0, 1.1], seed=2, reflection_bounces=0)
REAL_MID_S = 1.0  # s, in "arpd" (until ~2.2 s): the drone still at its start height


def scene_colour_masks(image):
    """(glass, grey) pixel masks for the colours systems/plant/scene_plant.py draws with.

    The glass is translucent (alpha 0.35) over the grey floor: a pale blue of hue ~213
    deg and saturation ~0.2 before lighting (~0.12 as rendered). The floor and the room
    are grey: no saturation at all.
    """
    glass_rgba = np.asarray(scene_plant.GLASS_RGBA, float)
    floor_rgb = np.asarray(scene_plant.FLOOR_RGBA[:3], float)
    over_floor = glass_rgba[3] * glass_rgba[:3] + (1 - glass_rgba[3]) * floor_rgb
    glass = hue_mask(image, over_floor, hue_tol_deg=12.0, min_saturation=0.06)
    hsv = np.asarray(Image.fromarray((image * 255).astype(np.uint8)).convert("HSV"), float)
    grey = (hsv[..., 1] < 0.03 * 255) & (hsv[..., 2] > 0.3 * 255) & (hsv[..., 2] < 0.9 * 255)
    return glass, grey


def test_real_episode_replay_draws_the_scene_and_frames_the_flight(tmp_path):
    chromium = chromium_or_skip()
    html = tmp_path / "real.html"
    result, _ = simulate_episode(Scenario(**REAL_SCENARIO), meshcat=Meshcat(), html_path=html)
    assert result.outcome == "landed", result.phases
    t_landed = next(t for t, name in result.phases if name == "landed")
    assert REAL_MID_S < result.phases[1][0]  # still in the first phase ("arpd")
    images = {}
    for label, t in (("mid", REAL_MID_S), ("end", 0.5 * (t_landed + result.sim_time_s))):
        seeked = with_seek(html, tmp_path / f"{label}.html", t)
        images[label] = screenshot(chromium, seeked, tmp_path / f"real_{label}.png",
                                   tmp_path / f"profile_real_{label}")

    height = images["mid"].shape[0]
    for image in images.values():
        assert image.shape == (600, 800, 3)
        assert image.mean(axis=-1).std() > 0.05  # not a blank page
        glass, grey = scene_colour_masks(image)
        assert 0.3 < grey.mean() < 0.95, grey.mean()  # floor and room
        # The 20 x 25 cm pad is framed, not a speck: ~0.5 % of the image from the
        # flight camera (0.05 % from the old fixed camera 2.9 m from the pad).
        assert 0.003 < glass.mean() < 0.05, glass.mean()
        assert np.median(np.nonzero(glass)[0]) > 0.5 * height  # the pad low in the view

    # The head-up display rides on the drone: in the upper half of the view at its start
    # height (the "arpd" colour), next to the pad after landing ("landed").
    arpd = PHASE_PALETTE[guidance_state.PHASES.index("arpd")]
    landed = PHASE_PALETTE[guidance_state.PHASES.index("landed")]
    rows_mid = np.nonzero(hue_mask(images["mid"], arpd, 8.0))[0]
    rows_end = np.nonzero(hue_mask(images["end"], landed, 8.0))[0]
    assert len(rows_mid) > 200 and len(rows_end) > 200, (len(rows_mid), len(rows_end))
    assert np.median(rows_mid) < 0.5 * height, np.median(rows_mid)
    assert np.median(rows_end) > np.median(rows_mid) + 100, (np.median(rows_mid),
                                                             np.median(rows_end))
