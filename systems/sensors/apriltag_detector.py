"""The AprilTag detector as a sampled sensor: camera image in, tag position out."""

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem
from pydrake.systems.sensors import ImageRgba8U

from aira_drake.sensing import apriltag_tag
from aira_drake.sensing import camera as camera_lib

# BT.601 luma weights: what a camera's Y channel (the detector's input) is made of.
_LUMA_WEIGHTS = np.array([0.299, 0.587, 0.114])


def grey_from_rgba(rgba) -> np.ndarray:
    """(H, W) uint8 luma of an (H, W, 4) RGBA image."""
    rgb = np.asarray(rgba)[:, :, :3].astype(np.float32)
    return np.ascontiguousarray(np.clip(rgb @ _LUMA_WEIGHTS + 0.5, 0, 255).astype(np.uint8))


class AprilTagDetector(LeafSystem):
    """Runs pupil_apriltags (the AprilTag 3 C library) on each frame at the camera rate.

    .. pydrake_system::

        name: AprilTagDetector
        input_ports:
        - color_image
        output_ports:
        - detection

    color_image: ImageRgba8U from the RgbdSensor. detection: (4,) [visible (0 or 1),
    x, y, z] m, the centre of tag `tag_id` in the camera frame C, from the detector's
    homography-based pose (estimate_tag_pose with the camera intrinsics and the black
    square's side). Held between frames (a discrete state sampled at the frame rate,
    zeros before the first frame).
    """

    def __init__(self, params: camera_lib.CameraParams, tag_size_m: float,
                 tag_id: int = apriltag_tag.TAG_ID, family: str = apriltag_tag.FAMILY):
        super().__init__()
        from pupil_apriltags import Detector

        camera_lib.validate_camera(params)
        if not tag_size_m > 0:
            raise ValueError(f"tag_size_m must be > 0, got {tag_size_m}")
        self._camera_params = camera_lib.intrinsics(params)
        self._tag_size_m = float(tag_size_m)
        self._tag_id = int(tag_id)
        # The detector holds only its configuration (a C object reused per frame); each
        # detection is a pure function of the image.
        self._detector = Detector(families=family, nthreads=1, quad_decimate=1.0,
                                  refine_edges=True)
        self._image_port = self.DeclareAbstractInputPort(
            "color_image", AbstractValue.Make(ImageRgba8U()))
        self._state_index = self.DeclareDiscreteState(4)
        self.DeclarePeriodicDiscreteUpdateEvent(1.0 / params.frame_rate_hz, 0.0,
                                                self._update)
        self._detection_port = self.DeclareStateOutputPort("detection", self._state_index)

    def get_color_image_input_port(self):
        return self._image_port

    def get_detection_output_port(self):
        return self._detection_port

    def detect(self, rgba) -> np.ndarray:
        """(4,) [visible, x, y, z] for one (H, W, 4) RGBA image."""
        found = self._detector.detect(grey_from_rgba(rgba), estimate_tag_pose=True,
                                      camera_params=self._camera_params,
                                      tag_size=self._tag_size_m)
        for tag in found:
            if tag.tag_id == self._tag_id:
                return np.r_[1.0, np.asarray(tag.pose_t, float).ravel()]
        return np.zeros(4)

    def _update(self, context, discrete_state):
        image = self._image_port.Eval(context)
        discrete_state.get_mutable_vector(self._state_index).SetFromVector(
            self.detect(image.data))
