"""Meshcat visualisation of a landing episode and its self-contained HTML replay.

SceneGraph's illustration geometry (room, boxes, pad, the drone registered in the plant)
is drawn by Drake's MeshcatVisualizer. :class:`LandingOverlay` adds, under the Meshcat
path ``/aira`` (``prefix``), what SceneGraph does not know about:

- ``/aira/emitters/<i>``: each bulb as a small bright sphere with a translucent halo;
- ``/aira/station/outline``: the pad glass edge, 1 mm above the glass, so the pad reads
  as a glass sheet even where the scene draws it translucent;
- ``/aira/drone/photodiodes/<i>``: one disc per photodiode on the drone with a stalk
  along its normal; the motorized one follows the tilt input;
- ``/aira/trajectory/<k>``: the flown path as line segments (``SetLine``) that appear
  as the drone flies them, coloured by the guidance phase of the moment;
- ``/aira/hud``: a head-up display that follows the drone: one bar per photodiode whose
  height is reading / full scale (a red cap while it saturates), and above them a sphere
  plus a text label (a textured quad) for the current guidance phase.

Everything that changes is sent with ``time_in_recording``, so a Meshcat recording
(``meshcat.StartRecording()`` or ``visualization.visualizer.StartRecording()`` before
simulating) holds the whole run, and :func:`SaveHtmlReplay` writes it to one HTML file
that plays it back without a server or a network. Meshcat animations change only
transforms and properties, never geometry, so the path is drawn as many small line
objects whose ``visible`` property is animated (see ``LandingOverlay``). The pure numpy
helpers (bar heights, colours, rotations, the camera poses) are in
systems/viz/visualization_helpers.py.

Frames: W world (z up), B the drone body (x forward, y left, z up), H the head-up
display (origin at the drone, axes turned so its labels face the camera), P a photodiode
(z along its normal).
"""

from __future__ import annotations

import dataclasses
import io
from pathlib import Path
from typing import Callable, Sequence

import numpy as np
from pydrake.common import MemoryFile
from pydrake.common.value import AbstractValue
from pydrake.geometry import (
    Box,
    Cylinder,
    InMemoryMesh,
    Mesh,
    Meshcat,
    MeshcatVisualizer,
    MeshcatVisualizerParams,
    Rgba,
    Role,
    Sphere,
)
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.framework import EventStatus, LeafSystem

from aira_drake.scene.schema import Scene
from systems.viz.visualization_helpers import (
    BAR_FULL_HEIGHT_M,
    DEFAULT_CAMERA_OFFSET_W,
    bar_heights,
    bar_offsets_H,
    camera_pose_W,
    flight_camera_pose_W,
    hud_rotation,
    label_texture_png,
    pad_outline_W,
    phase_colors,
    phase_slot,
    rotation_z_to,
    saturated,
)

# ----------------------------------------------------------------------------------
# Drawing constants. All are display sizes (metres in the world, chosen to be legible
# from the default camera 2-3 m away), not physical properties of the hardware. Those
# the pure helpers use (bar spacing and full height, saturation fraction, pad outline
# lift, phase palette) are in visualization_helpers.
# ----------------------------------------------------------------------------------

BULB_RADIUS_M = 0.012  # m, about the glass envelope of a small IR bulb
BULB_HALO_RADIUS_M = 0.035  # m, translucent "glow" around it
BULB_RGBA = (1.0, 0.25, 0.1, 1.0)  # IR is invisible; drawn as a hot red-orange
BULB_HALO_RGBA = (1.0, 0.45, 0.2, 0.25)
PAD_OUTLINE_RGBA = (0.15, 0.15, 0.15, 1.0)

PHOTODIODE_DISC_RADIUS_M = 0.008  # m, a visible stand-in for an OPT101 package
PHOTODIODE_DISC_THICKNESS_M = 0.003  # m
PHOTODIODE_STALK_LENGTH_M = 0.05  # m, shows the normal direction
PHOTODIODE_STALK_RADIUS_M = 0.0015  # m
PHOTODIODE_RGBA = (0.95, 0.95, 0.95, 1.0)

HUD_BASE_HEIGHT_M = 0.12  # m, bars start this far above the drone origin
BAR_WIDTH_M = 0.02  # m
BAR_RGBA = (0.97, 0.97, 0.97, 1.0)
BAR_FRAME_RGBA = (0.2, 0.2, 0.25, 0.25)
BAR_SATURATED_RGBA = (0.9, 0.05, 0.05, 1.0)
PHASE_SPHERE_RADIUS_M = 0.025  # m
PHASE_LABEL_HEIGHT_M = 0.05  # m, height of the text label quad
PHASE_GAP_M = 0.06  # m, between the bar tops and the phase sphere
# m, top of the head-up display above the drone origin: a camera framing the flight
# keeps it in view.
HUD_TOP_M = HUD_BASE_HEIGHT_M + BAR_FULL_HEIGHT_M + PHASE_GAP_M + PHASE_SPHERE_RADIUS_M

TRAJECTORY_LINE_WIDTH_PX = 3.0  # WebGL may draw 1 px regardless
DEFAULT_TRAJECTORY_PERIOD_S = 0.1  # s; the drone flies ~0.1-0.5 m/s, so 1-5 cm segments
DEFAULT_MAX_TRAJECTORY_SEGMENTS = 3000  # 300 s of flight at the default period
UNKNOWN_PHASE_LABEL = "unknown phase"


def _label_mesh(text: str, background_rgba, height_m: float) -> tuple[Mesh, float]:
    """A two-sided textured quad in the x-z plane (readable from -y and from +y).

    Returns the Drake Mesh (in memory: the OBJ, its MTL and the PNG) and its width [m].
    """
    png = label_texture_png(text, background_rgba)
    from PIL import Image

    w_px, h_px = Image.open(io.BytesIO(png)).size
    hw, hh = 0.5 * height_m * w_px / h_px, 0.5 * height_m
    # Front face: normal -y, u grows with +x. Back face: normal +y, u grows with -x, so
    # the text reads left to right from behind too.
    obj = "\n".join([
        "mtllib label.mtl",
        f"v {-hw} 0 {-hh}", f"v {hw} 0 {-hh}", f"v {hw} 0 {hh}", f"v {-hw} 0 {hh}",
        "vt 0 0", "vt 1 0", "vt 1 1", "vt 0 1",
        "vn 0 -1 0", "vn 0 1 0",
        "usemtl label",
        "f 1/1/1 2/2/1 3/3/1 4/4/1",
        "f 2/1/2 1/2/2 4/3/2 3/4/2",
        "",
    ])
    mtl = "newmtl label\nKa 1 1 1\nKd 1 1 1\nmap_Kd label.png\n"
    mesh = InMemoryMesh(
        mesh_file=MemoryFile(obj, ".obj", "label.obj"),
        supporting_files={"label.mtl": MemoryFile(mtl, ".mtl", "label.mtl"),
                          "label.png": MemoryFile(png, ".png", "label.png")})
    return Mesh(mesh), 2.0 * hw


def _rgba(values) -> Rgba:
    return Rgba(*[float(v) for v in values])


# ----------------------------------------------------------------------------------
# Systems.
# ----------------------------------------------------------------------------------


class LandingOverlay(LeafSystem):
    """Publishes to Meshcat what SceneGraph does not show (see the module docstring).

    .. pydrake_system::

        name: LandingOverlay
        input_ports:
        - X_WB
        - readings
        - tilt
        - phase

    - ``X_WB`` (abstract RigidTransform): pose of the drone body B in world W.
    - ``readings`` (N,): photodiode output voltages [V], in the order of
      ``photodiode_positions_B``.
    - ``tilt`` (1,): motorized photodiode tilt [rad], passed to
      ``photodiode_normals_B_fn``.
    - ``phase`` (1,): guidance phase index into ``phase_names`` (rounded; anything else
      shows as "unknown phase").

    State (discrete, in the Context): ``p_WB_sampled`` (3, m), ``t_sampled`` (1, s) and
    ``num_samples`` (1): the last trajectory sample, taken every
    ``trajectory_period_s``. At each sample time the path segment from the previous
    sample to the current pose is drawn, before the sample is taken (Drake's Simulator
    dispatches publish events at a time before the discrete updates at that time), so
    segment k joins the samples at t_k and t_k + period exactly.

    Meshcat side effects (documented, not state): the path segments live in Meshcat
    objects ``<prefix>/trajectory/<slot>``, reused round-robin after
    ``max_trajectory_segments``. A reused slot keeps only its newest segment, so a replay
    of a longer run shows, before the slot was reused, a gap where its older segment was.
    The initialization event deletes ``prefix`` and redraws the fixed objects; a forced
    publish draws them too (so ``diagram.ForcedPublish`` works without a simulation).
    """

    def __init__(self, meshcat: Meshcat, *, scene: Scene,
                 photodiode_positions_B, photodiode_normals_B_fn: Callable[[float], np.ndarray],
                 phase_names: Sequence[str], full_scale_v: float = 3.7,
                 publish_period_s: float = 1.0 / 30.0,
                 trajectory_period_s: float = DEFAULT_TRAJECTORY_PERIOD_S,
                 max_trajectory_segments: int = DEFAULT_MAX_TRAJECTORY_SEGMENTS,
                 camera_offset_W=DEFAULT_CAMERA_OFFSET_W, prefix: str = "/aira"):
        super().__init__()
        p_B = np.asarray(photodiode_positions_B, float)
        if p_B.ndim != 2 or p_B.shape[1] != 3 or len(p_B) == 0:
            raise ValueError(f"photodiode_positions_B must be (N, 3), got shape {p_B.shape}")
        if full_scale_v <= 0 or publish_period_s <= 0 or trajectory_period_s <= 0:
            raise ValueError("full_scale_v, publish_period_s and trajectory_period_s must be > 0")
        if max_trajectory_segments < 1:
            raise ValueError("max_trajectory_segments must be >= 1")
        self._meshcat = meshcat
        self._scene = scene
        self._p_BP = p_B.copy()
        self._normals_fn = photodiode_normals_B_fn
        self._phase_names = [str(n) for n in phase_names] + [UNKNOWN_PHASE_LABEL]
        self._phase_rgba = phase_colors(len(phase_names))
        self._full_scale_v = float(full_scale_v)
        self._trajectory_period_s = float(trajectory_period_s)
        self._max_segments = int(max_trajectory_segments)
        self._R_WH = RotationMatrix(hud_rotation(camera_offset_W))
        # Phase label meshes (textures rendered once; never changed afterwards).
        self._phase_labels = [_label_mesh(name, rgba, PHASE_LABEL_HEIGHT_M)
                              for name, rgba in zip(self._phase_names, self._phase_rgba)]
        self._prefix = prefix.rstrip("/")
        num = len(p_B)
        self._num_photodiodes = num

        self._pose_port = self.DeclareAbstractInputPort(
            "X_WB", AbstractValue.Make(RigidTransform()))
        self._readings_port = self.DeclareVectorInputPort("readings", num)
        self._tilt_port = self.DeclareVectorInputPort("tilt", 1)
        self._phase_port = self.DeclareVectorInputPort("phase", 1)

        self._p_sampled_index = self.DeclareDiscreteState(3)
        self._t_sampled_index = self.DeclareDiscreteState(1)
        self._num_samples_index = self.DeclareDiscreteState(1)

        self.DeclareInitializationPublishEvent(self._on_initialize)
        self.DeclarePeriodicDiscreteUpdateEvent(
            trajectory_period_s, 0.0, self._sample_trajectory)
        self.DeclarePeriodicPublishEvent(trajectory_period_s, 0.0, self._publish_trajectory)
        self.DeclarePeriodicPublishEvent(publish_period_s, 0.0, self._publish_overlay)
        self.DeclareForcedPublishEvent(self._on_forced_publish)

    # Paths ---------------------------------------------------------------------------

    def path(self, *parts) -> str:
        """The Meshcat path of an overlay element, e.g. path("hud", "bars", 0)."""
        return "/".join([self._prefix, *[str(p) for p in parts]])

    def trajectory_slot_path(self, segment_index: int) -> str:
        return self.path("trajectory", f"{segment_index % self._max_segments:05d}")

    # Events --------------------------------------------------------------------------

    def _on_initialize(self, context):
        self._meshcat.Delete(self._prefix)
        self._draw_fixed_objects()
        return EventStatus.Succeeded()

    def _on_forced_publish(self, context):
        self._draw_fixed_objects()
        self._publish_trajectory(context)
        self._publish_overlay(context)
        return EventStatus.Succeeded()

    def _sample_trajectory(self, context, discrete_state):
        X_WB = self._pose_port.Eval(context)
        discrete_state.get_mutable_vector(self._p_sampled_index).SetFromVector(
            X_WB.translation())
        discrete_state.get_mutable_vector(self._t_sampled_index).SetAtIndex(
            0, context.get_time())
        n = context.get_discrete_state(self._num_samples_index).GetAtIndex(0)
        discrete_state.get_mutable_vector(self._num_samples_index).SetAtIndex(0, n + 1.0)
        return EventStatus.Succeeded()

    def _publish_trajectory(self, context):
        num_samples = int(context.get_discrete_state(self._num_samples_index).GetAtIndex(0))
        if num_samples < 1:
            return EventStatus.Succeeded()
        t = context.get_time()
        t_start = context.get_discrete_state(self._t_sampled_index).GetAtIndex(0)
        p_start = context.get_discrete_state(self._p_sampled_index).CopyToVector()
        p_end = self._pose_port.Eval(context).translation()
        slot = self._phase_slot(context)
        k = num_samples - 1
        path = self.trajectory_slot_path(k)
        m = self._meshcat
        m.SetLine(path, np.column_stack([p_start, p_end]),
                  line_width=TRAJECTORY_LINE_WIDTH_PX, rgba=_rgba(self._phase_rgba[slot]))
        # In a recording the segment is hidden until the drone has flown it.
        if k >= self._max_segments:  # the slot's previous segment is gone: hide it too
            t_old = t - self._max_segments * self._trajectory_period_s
            m.SetProperty(path, "visible", False, max(0.0, t_old))
        m.SetProperty(path, "visible", False, max(0.0, t_start))
        m.SetProperty(path, "visible", True, t)
        return EventStatus.Succeeded()

    def _publish_overlay(self, context):
        t = context.get_time()
        m = self._meshcat
        X_WB = self._pose_port.Eval(context)
        readings = self._readings_port.Eval(context)
        tilt = float(self._tilt_port.Eval(context)[0])
        n_B = np.asarray(self._normals_fn(tilt), float).reshape(self._num_photodiodes, 3)

        m.SetTransform(self.path("drone"), X_WB, t)
        for i in range(self._num_photodiodes):
            X_BP = RigidTransform(RotationMatrix(rotation_z_to(n_B[i])), self._p_BP[i])
            m.SetTransform(self.path("drone", "photodiodes", i), X_BP, t)

        m.SetTransform(self.path("hud"), RigidTransform(self._R_WH, X_WB.translation()), t)
        heights = bar_heights(readings, self._full_scale_v)
        is_saturated = saturated(readings, self._full_scale_v)
        for i in range(self._num_photodiodes):
            scale_z = float(heights[i] / BAR_FULL_HEIGHT_M)
            m.SetProperty(self.path("hud", "bars", i, "level"), "scale",
                          [1.0, 1.0, scale_z], t)
            m.SetProperty(self.path("hud", "bars", i, "saturated"), "visible",
                          bool(is_saturated[i]), t)
        slot = self._phase_slot(context)
        for k in range(len(self._phase_names)):
            m.SetProperty(self.path("hud", "phase", k), "visible", k == slot, t)
        return EventStatus.Succeeded()

    # Drawing -------------------------------------------------------------------------

    def _phase_slot(self, context) -> int:
        return phase_slot(float(self._phase_port.Eval(context)[0]),
                          len(self._phase_names) - 1)

    def _draw_fixed_objects(self):
        m = self._meshcat
        for i, emitter in enumerate(self._scene.emitters):
            path = self.path("emitters", i)
            m.SetObject(path + "/bulb", Sphere(BULB_RADIUS_M), _rgba(BULB_RGBA))
            # Emissive red so the bulb looks lit whatever the scene lighting.
            m.SetProperty(path + "/bulb/<object>", "material.emissive.r", 0.8)
            m.SetObject(path + "/halo", Sphere(BULB_HALO_RADIUS_M), _rgba(BULB_HALO_RGBA))
            m.SetTransform(path, RigidTransform(np.asarray(emitter.position, float)))
        if self._scene.station is not None:
            m.SetLine(self.path("station", "outline"), pad_outline_W(self._scene.station),
                      line_width=2.0, rgba=_rgba(PAD_OUTLINE_RGBA))

        for i in range(self._num_photodiodes):
            path = self.path("drone", "photodiodes", i)
            m.SetObject(path + "/disc", Cylinder(PHOTODIODE_DISC_RADIUS_M,
                                                 PHOTODIODE_DISC_THICKNESS_M),
                        _rgba(PHOTODIODE_RGBA))
            m.SetObject(path + "/stalk", Cylinder(PHOTODIODE_STALK_RADIUS_M,
                                                  PHOTODIODE_STALK_LENGTH_M),
                        _rgba(PHOTODIODE_RGBA))
            m.SetTransform(path + "/stalk",
                           RigidTransform([0.0, 0.0, 0.5 * PHOTODIODE_STALK_LENGTH_M]))

        x_bars = bar_offsets_H(self._num_photodiodes)
        for i, x in enumerate(x_bars):
            path = self.path("hud", "bars", i)
            m.SetTransform(path, RigidTransform([x, 0.0, HUD_BASE_HEIGHT_M]))
            # "level" is scaled along z by the reading; its unit box spans z in [0, 1] m
            # times BAR_FULL_HEIGHT_M.
            m.SetObject(path + "/level/box", Box(BAR_WIDTH_M, BAR_WIDTH_M,
                                                 BAR_FULL_HEIGHT_M), _rgba(BAR_RGBA))
            m.SetTransform(path + "/level/box",
                           RigidTransform([0.0, 0.0, 0.5 * BAR_FULL_HEIGHT_M]))
            m.SetObject(path + "/frame", Box(1.3 * BAR_WIDTH_M, 1.3 * BAR_WIDTH_M,
                                             BAR_FULL_HEIGHT_M), _rgba(BAR_FRAME_RGBA))
            m.SetTransform(path + "/frame",
                           RigidTransform([0.0, 0.0, 0.5 * BAR_FULL_HEIGHT_M]))
            m.SetObject(path + "/saturated", Box(1.5 * BAR_WIDTH_M, 1.5 * BAR_WIDTH_M,
                                                 0.2 * BAR_WIDTH_M),
                        _rgba(BAR_SATURATED_RGBA))
            m.SetTransform(path + "/saturated",
                           RigidTransform([0.0, 0.0, BAR_FULL_HEIGHT_M + 0.2 * BAR_WIDTH_M]))

        z_phase = HUD_BASE_HEIGHT_M + BAR_FULL_HEIGHT_M + PHASE_GAP_M
        x_sphere = x_bars[0] if len(x_bars) else 0.0
        for k, (rgba, (label, width)) in enumerate(zip(self._phase_rgba, self._phase_labels)):
            path = self.path("hud", "phase", k)
            m.SetObject(path + "/sphere", Sphere(PHASE_SPHERE_RADIUS_M), _rgba(rgba))
            m.SetTransform(path + "/sphere", RigidTransform([x_sphere, 0.0, z_phase]))
            m.SetObject(path + "/label", label)
            x_label = x_sphere + PHASE_SPHERE_RADIUS_M + 0.01 + 0.5 * width
            m.SetTransform(path + "/label", RigidTransform([x_label, 0.0, z_phase]))
            m.SetProperty(path, "visible", False)


class _BodyPoseSelector(LeafSystem):
    """Picks one body's pose X_WB out of MultibodyPlant's body_poses output."""

    def __init__(self, body_poses_model: AbstractValue, body_index):
        super().__init__()
        self._body_index = body_index
        self._poses_port = self.DeclareAbstractInputPort("body_poses", body_poses_model)
        self.DeclareAbstractOutputPort(
            "X_WB", lambda: AbstractValue.Make(RigidTransform()), self._calc_pose)

    def _calc_pose(self, context, output):
        output.set_value(self._poses_port.Eval(context)[int(self._body_index)])


@dataclasses.dataclass
class LandingVisualization:
    """Handles returned by AddLandingVisualization."""

    visualizer: MeshcatVisualizer  # SceneGraph illustration geometry
    overlay: LandingOverlay  # everything under "/aira"


def AddLandingVisualization(builder, meshcat: Meshcat, *, scene_graph, plant, drone_body,
                            scene: Scene, photodiode_positions_B, photodiode_normals_B_fn,
                            readings_port, tilt_port, phase_port, phase_names: Sequence[str],
                            full_scale_v: float = 3.7, publish_period_s: float = 1 / 30,
                            trajectory_period_s: float = DEFAULT_TRAJECTORY_PERIOD_S,
                            camera_offset_W=DEFAULT_CAMERA_OFFSET_W, p_start_W=None
                            ) -> LandingVisualization:
    """Adds MeshcatVisualizer (illustration role) and a LandingOverlay to ``builder``.

    ``readings_port`` (N,) [V], ``tilt_port`` (1,) [rad] and ``phase_port`` (1,) (phase
    index into ``phase_names``) are OutputPorts already in ``builder``; the drone pose is
    taken from ``plant``'s body_poses output for ``drone_body``.

    Camera (Meshcat's world axes are hidden whenever it is placed): with ``p_start_W``
    [m], the drone's start in W, it frames the whole flight, looking at the midpoint of
    the pad and the start from a distance proportional to their separation
    (visualization_helpers.flight_camera_pose_W; the HUD's labels face it). Without,
    it sits ``camera_offset_W`` [m] from the landing pad (or the first emitter, or the
    origin), looking at it. ``camera_offset_W=None`` leaves the camera and axes alone.

    To replay: call ``meshcat.StartRecording()`` before simulating and
    :func:`SaveHtmlReplay` after.
    """
    params = MeshcatVisualizerParams()
    params.role = Role.kIllustration
    params.publish_period = publish_period_s
    visualizer = MeshcatVisualizer.AddToBuilder(builder, scene_graph, meshcat, params)
    camera = None  # (camera position, target) [m] in W
    hud_camera_offset_W = DEFAULT_CAMERA_OFFSET_W  # only its direction matters
    if camera_offset_W is not None and p_start_W is not None:
        camera = flight_camera_pose_W(scene, p_start_W, HUD_TOP_M)
        hud_camera_offset_W = camera[0] - camera[1]
    elif camera_offset_W is not None:
        camera = camera_pose_W(scene, camera_offset_W)
        hud_camera_offset_W = camera_offset_W
    overlay = builder.AddSystem(LandingOverlay(
        meshcat, scene=scene, photodiode_positions_B=photodiode_positions_B,
        photodiode_normals_B_fn=photodiode_normals_B_fn, phase_names=phase_names,
        full_scale_v=full_scale_v, publish_period_s=publish_period_s,
        trajectory_period_s=trajectory_period_s, camera_offset_W=hud_camera_offset_W))
    overlay.set_name("landing_overlay")
    body_poses = plant.get_body_poses_output_port()
    selector = builder.AddSystem(_BodyPoseSelector(body_poses.Allocate(), drone_body.index()))
    selector.set_name("drone_pose_for_overlay")
    builder.Connect(body_poses, selector.get_input_port())
    builder.Connect(selector.get_output_port(), overlay.GetInputPort("X_WB"))
    builder.Connect(readings_port, overlay.GetInputPort("readings"))
    builder.Connect(tilt_port, overlay.GetInputPort("tilt"))
    builder.Connect(phase_port, overlay.GetInputPort("phase"))
    if camera is not None:
        meshcat.SetCameraPose(*camera)
        # Meshcat's world triad would stand in the middle of the pad (at the origin in
        # the default scene) and hide the bulb.
        meshcat.SetProperty("/Axes", "visible", False)
    return LandingVisualization(visualizer=visualizer, overlay=overlay)


def SaveHtmlReplay(meshcat: Meshcat, path) -> None:
    """Stops the recording, publishes it as the animation and writes StaticHtml to path.

    The file embeds the Meshcat viewer script and every object (meshes, textures) as
    data URIs: it opens in a browser without a server or network.
    """
    meshcat.StopRecording()
    meshcat.PublishRecording()
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(meshcat.StaticHtml(), encoding="utf-8")
