"""The downward camera without the flight: render and detect from any drone pose.

A CameraView is the scene, the tag, a free drone body and its camera in a small Diagram,
with no controller: set a pose, get the image or the detection. Used for the camera's
operating range (detection_range_m, scripts/camera_range.py) and by the tests.
"""

import math

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.framework import DiagramBuilder

from aira_drake.sensing import apriltag_tag
from aira_drake.vehicle import airframe as vehicle
from aira_drake.sensing import camera as camera_lib
from aira_drake.sensing import camera_image
from systems.sensors.apriltag_camera import TAG_THICKNESS_M, AddAprilTagToPlant, AddDownwardCamera
from systems.sensors.apriltag_detector import AprilTagDetector
from systems.plant.quadrotor import AddFlightPlant, AddQuadrotor
from systems.plant.scene_plant import AddSceneToPlant


class CameraView:
    """Renders the drone's downward camera over `scene` (which must have a station)."""

    def __init__(self, scene, params: camera_lib.CameraParams | None = None,
                 vehicle_spec="palm"):
        if scene.station is None:
            raise ValueError("CameraView needs a scene with a landing station")
        self.scene = scene
        self.params = params if params is not None else camera_lib.CameraParams()
        builder = DiagramBuilder()
        self.plant, scene_graph = AddFlightPlant(builder)
        AddSceneToPlant(self.plant, scene)
        AddAprilTagToPlant(self.plant, scene.station)
        self._body = AddQuadrotor(builder, self.plant,
                                  vehicle.resolve_vehicle(vehicle_spec)).body
        self.plant.Finalize()
        self.camera = AddDownwardCamera(builder, scene_graph, self.plant, self._body,
                                        self.params)
        self.detector = builder.AddSystem(AprilTagDetector(
            self.params, apriltag_tag.black_square_side_m(scene.station.pad_size)))
        builder.Connect(self.camera.color_image_output_port(),
                        self.detector.get_color_image_input_port())
        self._lens = camera_lib.lens_map(self.params)
        self._diagram = builder.Build()
        self._context = self._diagram.CreateDefaultContext()
        self._plant_context = self.plant.GetMyMutableContextFromRoot(self._context)
        self._camera_context = self.camera.GetMyContextFromRoot(self._context)

    @property
    def p_WT(self) -> np.ndarray:
        """m, the tag's centre (top face of the printed sheet) in W."""
        return np.asarray(self.scene.station.position, float) + [0.0, 0.0, TAG_THICKNESS_M]

    def X_WC(self, X_WB: RigidTransform) -> RigidTransform:
        return X_WB @ self.camera.default_X_PB()

    def rendered_image(self, X_WB: RigidTransform) -> np.ndarray:
        """(H, W, 4) uint8 RGBA the renderer draws with the drone body at X_WB.

        Larger than the frame by camera_lib.render_margin_px unless the camera is ideal.
        """
        self.plant.SetFreeBodyPose(self._plant_context, self._body, X_WB)
        return np.array(self.camera.color_image_output_port().Eval(self._camera_context).data)

    def image(self, X_WB: RigidTransform, seed: int = 0) -> np.ndarray:
        """(H, W, 4) uint8 RGBA the camera takes, held still at X_WB (no motion blur).

        params.image's distortion and noise (noise seeded by `seed`) on the rendered
        image; the rendered image itself when params.image.ideal.
        """
        return camera_image.apply_image_model(
            self.rendered_image(X_WB), self.params.image, self._lens, (0.0, 0.0),
            np.random.default_rng(seed))

    def detect(self, X_WB: RigidTransform, seed: int = 0) -> np.ndarray:
        """(4,) [visible, x, y, z] of the tag in C with the drone body at X_WB."""
        return self.detector.detect(self.image(X_WB, seed))


def detection_range_m(view: CameraView, height_m: float, bearing_B_rad: float,
                      yaw_rad: float = 0.0, resolution_m: float = 0.005,
                      max_range_m: float = 5.0) -> float:
    """m, the farthest horizontal offset of the tag at which it is still detected.

    The drone hovers level, `height_m` (CoM) above the tag, heading `yaw_rad`; the tag
    lies at `bearing_B_rad` from the body's x axis (0: ahead, pi/2: to the left).
    Bisection between the overhead pose (must detect) and `max_range_m`, to
    `resolution_m`; it assumes one boundary along the ray (a convex footprint).
    """
    R_WB = RotationMatrix.MakeZRotation(yaw_rad)
    direction_W = R_WB.matrix() @ [math.cos(bearing_B_rad), math.sin(bearing_B_rad), 0.0]

    def seen(offset_m):
        p_WB = view.p_WT - offset_m * direction_W + [0.0, 0.0, height_m]
        return view.detect(RigidTransform(R_WB, p_WB))[0] == 1.0

    if not seen(0.0):
        raise ValueError(f"the tag is not detected from straight above at {height_m} m")
    lo, hi = 0.0, max_range_m
    if seen(hi):
        return hi
    while hi - lo > resolution_m:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if seen(mid) else (lo, mid)
    return lo
