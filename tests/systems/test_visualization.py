"""LandingOverlay on its own (fixed inputs, forced publish) and the pure drawing helpers
(systems/viz/visualization_helpers.py)."""

import io
import math

import numpy as np
import pytest
from PIL import Image
from pydrake.common.value import AbstractValue
from pydrake.geometry import Meshcat
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder, LeafSystem
from pydrake.systems.primitives import ConstantVectorSource

from aira_drake.scene.schema import Emitter, Scene, Station
from systems.viz import visualization as viz
from systems.viz import visualization_helpers as helpers

PHASES = ["search", "approach", "descend"]
FULL_SCALE_V = 3.7
P_BP = np.array([[0.04, 0.0, 0.016], [-0.04, 0.0, 0.016], [0.0, 0.04, 0.016]])  # m


def normals_B(tilt_rad):
    """Photodiode 0 is motorized: tilted about B's y axis; the others look up."""
    return np.array([[math.sin(tilt_rad), 0.0, math.cos(tilt_rad)],
                     [0.0, 0.0, 1.0], [0.0, 0.0, 1.0]])


class RecordingMeshcat:
    """Forwards every call to a real Meshcat and logs (method, args) for the test."""

    def __init__(self, meshcat):
        self._meshcat = meshcat
        self.calls = []

    def __getattr__(self, name):
        target = getattr(self._meshcat, name)

        def forward(*args, **kwargs):
            self.calls.append((name, args, kwargs))
            return target(*args, **kwargs)
        return forward

    def of(self, method, path):
        return [(args, kwargs) for name, args, kwargs in self.calls
                if name == method and args[0] == path]


@pytest.fixture(scope="module")
def meshcat():
    return Meshcat()


def make_overlay(meshcat, **kwargs):
    spy = RecordingMeshcat(meshcat)
    scene = Scene(station=Station(), emitters=[Emitter()])
    overlay = viz.LandingOverlay(
        spy, scene=scene, photodiode_positions_B=P_BP, photodiode_normals_B_fn=normals_B,
        phase_names=PHASES, full_scale_v=FULL_SCALE_V, **kwargs)
    return overlay, spy


def fixed_context(overlay, *, X_WB, readings, tilt, phase, time=0.0):
    context = overlay.CreateDefaultContext()
    context.SetTime(time)
    overlay.GetInputPort("X_WB").FixValue(context, AbstractValue.Make(X_WB))
    overlay.GetInputPort("readings").FixValue(context, np.asarray(readings, float))
    overlay.GetInputPort("tilt").FixValue(context, [tilt])
    overlay.GetInputPort("phase").FixValue(context, [phase])
    return context


# --------------------------------------------------------------------------- helpers


def test_bar_heights_are_reading_over_full_scale_clipped():
    h = helpers.bar_heights([0.37, 1.85, 3.7, 5.0, -1.0, np.nan], 3.7, full_height_m=0.25)
    np.testing.assert_allclose(h, [0.025, 0.125, 0.25, 0.25, 0.25e-3, 0.25e-3])
    with pytest.raises(ValueError):
        helpers.bar_heights([1.0], 0.0)


def test_saturated_threshold_is_99_percent_of_full_scale():
    np.testing.assert_array_equal(helpers.saturated([3.65, 3.67, 3.7, 4.0], 3.7),
                                  [False, True, True, True])  # 0.99 * 3.7 = 3.663 V


def test_phase_slot_rounds_and_maps_out_of_range_to_unknown():
    assert [helpers.phase_slot(v, 3) for v in (0.0, 1.4, 1.6, 2.0)] == [0, 1, 2, 2]
    assert [helpers.phase_slot(v, 3) for v in (-1.0, 3.0, 99.0, math.nan, math.inf)] == [3] * 5


def test_phase_colors_are_distinct_with_grey_unknown_last():
    c = helpers.phase_colors(3)
    assert c.shape == (4, 4)
    np.testing.assert_allclose(c[:3], helpers.PHASE_PALETTE[:3])
    np.testing.assert_allclose(c[3], helpers.UNKNOWN_PHASE_RGBA)
    many = helpers.phase_colors(12)  # beyond the palette: golden-angle hues
    assert many.shape == (13, 4)
    rgb = many[:, :3]
    d = np.linalg.norm(rgb[:, None] - rgb[None], axis=-1) + np.eye(13)
    assert d.min() > 0.05


def test_rotation_z_to_maps_z_onto_the_normal():
    rng = np.random.default_rng(7)
    normals = np.vstack([rng.normal(size=(50, 3)), [[0, 0, 2.0], [0, 0, -1.0],
                                                    [1e-14, 0, -1.0]]])
    for n in normals:
        R = helpers.rotation_z_to(n)
        np.testing.assert_allclose(R @ [0, 0, 1], n / np.linalg.norm(n), atol=1e-12)
        np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-12)
        assert np.linalg.det(R) == pytest.approx(1.0)
    # The smallest rotation: a tilt about y leaves y alone.
    R = helpers.rotation_z_to([math.sin(0.3), 0.0, math.cos(0.3)])
    np.testing.assert_allclose(R, RollPitchYaw(0.0, 0.3, 0.0).ToRotationMatrix().matrix(),
                               atol=1e-12)
    with pytest.raises(ValueError):
        helpers.rotation_z_to([0.0, 0.0, 0.0])


def test_hud_rotation_turns_labels_towards_the_camera():
    offset = np.array([-1.6, -2.2, 1.3])
    R = helpers.hud_rotation(offset)
    towards_camera = -R[:, 1]  # labels face -y_H
    np.testing.assert_allclose(towards_camera, [-1.6, -2.2, 0.0] / np.hypot(1.6, 2.2))
    np.testing.assert_allclose(R[:, 2], [0, 0, 1])
    assert np.linalg.det(R) == pytest.approx(1.0)
    # A camera straight above: fall back to facing -y.
    np.testing.assert_allclose(helpers.hud_rotation([0.0, 0.0, 3.0]), np.eye(3), atol=1e-12)


def test_bar_offsets_are_centred():
    np.testing.assert_allclose(helpers.bar_offsets_H(3, 0.04), [-0.04, 0.0, 0.04])
    np.testing.assert_allclose(helpers.bar_offsets_H(2, 0.04), [-0.02, 0.02])


def test_pad_outline_surrounds_the_glass():
    loop = helpers.pad_outline_W(Station(position=[1.0, 2.0, 0.1], pad_size=[0.2, 0.3]))
    assert loop.shape == (3, 5)
    np.testing.assert_allclose(loop[:, 0], loop[:, -1])
    np.testing.assert_allclose(loop[:2, :4].T, [[0.9, 1.85], [1.1, 1.85], [1.1, 2.15],
                                                [0.9, 2.15]])
    np.testing.assert_allclose(loop[2], 0.101)
    turned = helpers.pad_outline_W(Station(position=[0.0, 0.0, 0.1], pad_size=[0.2, 0.3],
                                           yaw_deg=90.0))
    np.testing.assert_allclose(np.abs(turned[:2, :4]).max(axis=1), [0.15, 0.1])


def test_camera_target_is_pad_then_emitter_then_origin():
    offset = (1.0, 0.0, 1.0)
    cam, target = helpers.camera_pose_W(Scene(station=Station(position=[2, 0, 0.1])), offset)
    np.testing.assert_allclose(target, [2, 0, 0.1])
    np.testing.assert_allclose(cam, [3, 0, 1.1])
    _, target = helpers.camera_pose_W(Scene(emitters=[Emitter(position=[0, 1, 0.2])]), offset)
    np.testing.assert_allclose(target, [0, 1, 0.2])
    _, target = helpers.camera_pose_W(Scene(), offset)
    np.testing.assert_allclose(target, [0, 0, 0])


def test_flight_camera_frames_the_pad_and_the_start_from_the_approach_side():
    scene = Scene(station=Station(position=[1.0, 2.0, 0.1]))
    hud_m = 0.5
    # Meshcat's 75 deg vertical field of view; the half extent fills 80 % of half of it.
    metres_per_distance = 0.8 * math.tan(math.radians(37.5))
    default = np.array([-1.6, -2.2, 1.3]) / np.linalg.norm([-1.6, -2.2, 1.3])
    # Start 3 m along +x, 1 m above the pad: the default view direction, looking at the
    # midpoint of the pad and the top of the HUD above the start.
    cam, target = helpers.flight_camera_pose_W(scene, [4.0, 2.0, 1.1], hud_m)
    np.testing.assert_allclose(target, [2.5, 2.0, 0.85])
    half_extent = 0.5 * math.sqrt(3.0**2 + 1.5**2)
    np.testing.assert_allclose(cam - target, half_extent / metres_per_distance * default)
    # Start along +y: the same view turned 90 deg about z, (x, y) -> (-y, x).
    cam, target = helpers.flight_camera_pose_W(scene, [1.0, 5.0, 1.1], hud_m)
    turned = np.array([2.2, -1.6, 1.3]) / np.linalg.norm([2.2, -1.6, 1.3])
    np.testing.assert_allclose((cam - target) / np.linalg.norm(cam - target), turned)
    # The distance is proportional to the separation.
    near, far = (np.linalg.norm(np.subtract(*helpers.flight_camera_pose_W(scene, p)))
                 for p in ([4.0, 2.0, 0.1], [7.0, 2.0, 0.1]))
    assert near == pytest.approx(1.5 / metres_per_distance)
    assert far == pytest.approx(2.0 * near)
    # A start on the pad: the default direction at the minimum distance.
    cam, target = helpers.flight_camera_pose_W(scene, [1.0, 2.0, 0.1])
    np.testing.assert_allclose(target, [1.0, 2.0, 0.1])
    np.testing.assert_allclose(cam - target,
                               helpers.FLIGHT_CAMERA_MIN_DISTANCE_M * default)


def test_label_texture_is_dark_text_on_the_phase_colour():
    png = helpers.label_texture_png("descend", (1.0, 0.55, 0.0, 1.0))
    image = np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), float)
    np.testing.assert_allclose(image[1, 1], [255, 140, 0], atol=2)  # 0.55 * 255 = 140
    dark = (image.sum(axis=-1) < 200).mean()
    assert 0.01 < dark < 0.4
    longer = Image.open(io.BytesIO(helpers.label_texture_png("a much longer name", (1, 1, 1))))
    assert longer.size[0] > image.shape[1]


# --------------------------------------------------------------------------- overlay


def test_overlay_rejects_bad_photodiode_positions(meshcat):
    with pytest.raises(ValueError):
        viz.LandingOverlay(meshcat, scene=Scene(), photodiode_positions_B=np.zeros((3, 2)),
                           photodiode_normals_B_fn=normals_B, phase_names=PHASES)


def test_initialization_draws_the_fixed_objects(meshcat):
    overlay, _ = make_overlay(meshcat, prefix="/aira_init")
    context = fixed_context(overlay, X_WB=RigidTransform(), readings=[0, 0, 0], tilt=0.0,
                            phase=0.0)
    overlay.ExecuteInitializationEvents(context)
    for path in ["/aira_init/emitters/0/bulb", "/aira_init/station/outline",
                 "/aira_init/drone/photodiodes/2/disc", "/aira_init/hud/bars/2/level/box",
                 "/aira_init/hud/bars/0/saturated", "/aira_init/hud/phase/3/label"]:
        assert meshcat.HasPath(path), path
    assert not meshcat.HasPath("/aira_init/hud/bars/3")


def test_forced_publish_draws_pose_tilt_bars_and_phase(meshcat):
    overlay, spy = make_overlay(meshcat)
    X_WB = RigidTransform(RollPitchYaw(0.1, -0.2, 0.7), [0.5, -0.3, 1.1])
    tilt = 0.6
    context = fixed_context(overlay, X_WB=X_WB, readings=[0.37, 3.7, 5.0], tilt=tilt,
                            phase=1.0, time=0.25)
    overlay.ForcedPublish(context)

    (args, _), = spy.of("SetTransform", "/aira/drone")
    assert args[1].IsExactlyEqualTo(X_WB) and args[2] == 0.25
    (args, _), = spy.of("SetTransform", "/aira/drone/photodiodes/0")
    X_BP = args[1]
    np.testing.assert_allclose(X_BP.rotation().matrix() @ [0, 0, 1],
                               [math.sin(tilt), 0, math.cos(tilt)], atol=1e-12)
    np.testing.assert_allclose(X_BP.translation(), P_BP[0])
    (args, _), = spy.of("SetTransform", "/aira/hud")
    np.testing.assert_allclose(args[1].translation(), [0.5, -0.3, 1.1])
    np.testing.assert_allclose(args[1].rotation().matrix(),
                               helpers.hud_rotation(helpers.DEFAULT_CAMERA_OFFSET_W))

    scales = [spy.of("SetProperty", f"/aira/hud/bars/{i}/level")[0][0] for i in range(3)]
    assert all(a[1] == "scale" and a[3] == 0.25 for a in scales)
    np.testing.assert_allclose([a[2][2] for a in scales], [0.1, 1.0, 1.0])
    caps = [spy.of("SetProperty", f"/aira/hud/bars/{i}/saturated")[-1][0][2]
            for i in range(3)]
    assert caps == [False, True, True]
    visible = [spy.of("SetProperty", f"/aira/hud/phase/{k}")[-1][0][2] for k in range(4)]
    assert visible == [False, True, False, False]

    spy.calls.clear()
    overlay.GetInputPort("phase").FixValue(context, [7.0])  # not a phase: "unknown"
    overlay.ForcedPublish(context)
    visible = [spy.of("SetProperty", f"/aira/hud/phase/{k}")[-1][0][2] for k in range(4)]
    assert visible == [False, False, False, True]


def test_trajectory_sample_update_and_segment(meshcat):
    overlay, spy = make_overlay(meshcat, trajectory_period_s=0.1)
    context = fixed_context(overlay, X_WB=RigidTransform([0.1, 0.0, 1.0]),
                            readings=[1, 1, 1], tilt=0.0, phase=2.0, time=0.1)
    overlay.ForcedPublish(context)  # no sample yet: no segment
    assert not [c for c in spy.calls if c[0] == "SetLine" and "trajectory" in c[1][0]]

    # One sample at t = 0 at [0, 0, 1]: the segment runs from it to the current pose.
    # Discrete state groups in declaration order: p_WB_sampled, t_sampled, num_samples.
    context.SetDiscreteState(0, [0.0, 0.0, 1.0])
    context.SetDiscreteState(1, [0.0])
    context.SetDiscreteState(2, [1.0])
    overlay.ForcedPublish(context)
    (args, kwargs), = spy.of("SetLine", "/aira/trajectory/00000")
    np.testing.assert_allclose(args[1], [[0.0, 0.1], [0.0, 0.0], [1.0, 1.0]])
    np.testing.assert_allclose(kwargs["rgba"].rgba, helpers.PHASE_PALETTE[2])
    keys = [(a[2], a[3]) for a, _ in spy.of("SetProperty", "/aira/trajectory/00000")]
    assert keys == [(False, 0.0), (True, 0.1)]

    # The periodic update stores the current pose and time and counts the sample.
    values = overlay.EvalUniquePeriodicDiscreteUpdate(context)
    np.testing.assert_allclose(values.get_vector(0).CopyToVector(), [0.1, 0.0, 1.0])
    assert values.get_vector(1).GetAtIndex(0) == 0.1
    assert values.get_vector(2).GetAtIndex(0) == 2.0


def test_trajectory_slots_are_reused_after_the_maximum(meshcat):
    overlay, spy = make_overlay(meshcat, trajectory_period_s=0.1, max_trajectory_segments=2)
    context = fixed_context(overlay, X_WB=RigidTransform([0.3, 0.0, 1.0]),
                            readings=[1, 1, 1], tilt=0.0, phase=0.0, time=0.3)
    context.SetDiscreteState(0, [0.2, 0.0, 1.0])
    context.SetDiscreteState(1, [0.2])
    context.SetDiscreteState(2, [3.0])  # segment index 2 goes to slot 0
    overlay.ForcedPublish(context)
    assert overlay.trajectory_slot_path(2) == "/aira/trajectory/00000"
    (args, _), = spy.of("SetLine", "/aira/trajectory/00000")
    np.testing.assert_allclose(args[1][0], [0.2, 0.3])
    # The older segment 0 (shown from t = 0.1) is hidden until the new one is flown.
    keys = [(a[2], a[3]) for a, _ in spy.of("SetProperty", "/aira/trajectory/00000")]
    assert keys[0][0] is False and keys[0][1] == pytest.approx(0.1)
    assert keys[1:] == [(False, 0.2), (True, 0.3)]


class LinePose(LeafSystem):
    """X_WB(t) = translation (t, 0, 1) m: a drone flying at 1 m/s along x."""

    def __init__(self):
        super().__init__()
        self.DeclareAbstractOutputPort("X_WB", lambda: AbstractValue.Make(RigidTransform()),
                                       self._calc)

    def _calc(self, context, output):
        output.set_value(RigidTransform([context.get_time(), 0.0, 1.0]))


def test_simulated_trajectory_segments_join_the_sample_times(meshcat):
    overlay, spy = make_overlay(meshcat, trajectory_period_s=0.1, publish_period_s=1 / 30)
    builder = DiagramBuilder()
    builder.AddSystem(overlay)
    pose = builder.AddSystem(LinePose())
    builder.Connect(pose.get_output_port(), overlay.GetInputPort("X_WB"))
    for name, value in [("readings", [1.0, 2.0, 3.0]), ("tilt", [0.2]), ("phase", [0.0])]:
        source = builder.AddSystem(ConstantVectorSource(value))
        builder.Connect(source.get_output_port(), overlay.GetInputPort(name))
    simulator = Simulator(builder.Build())
    simulator.AdvanceTo(0.35)

    lines = [(c[1][0], c[1][1]) for c in spy.calls
             if c[0] == "SetLine" and "/trajectory/" in c[1][0]]
    assert [path for path, _ in lines] == [f"/aira/trajectory/{k:05d}" for k in range(3)]
    for k, (_, vertices) in enumerate(lines):
        np.testing.assert_allclose(vertices, [[0.1 * k, 0.1 * (k + 1)], [0, 0], [1, 1]],
                                   atol=1e-12)
    times = [args[2] for args, _ in spy.of("SetTransform", "/aira/drone")]
    np.testing.assert_allclose(times, np.arange(11) / 30, atol=1e-12)  # 0 .. 0.333 s
