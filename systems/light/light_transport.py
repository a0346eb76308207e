"""Light reaching each photodiode from the scene's emitters."""

import numpy as np
from pydrake.systems.framework import LeafSystem

from aira_drake import frames
from aira_drake.sensing import photodiode
from aira_drake.guidance import rigs
from aira_drake.light import direct as transport


class LightTransport(LeafSystem):
    """Effective irradiance at each photodiode of the rig, from the drone's pose.

    Direct light with occlusion by the scene and the pad glass (aira_drake.light.direct),
    plus the diffuse wall reflections of a ReflectionModel when one is given
    (aira_drake.light.reflections.model); the photodiodes' angular response and field of view are
    applied here, so the output is the power per unit active area reaching each detector.
    With ``spectral_weights`` (aira_drake.light.spectra.emitter_weights: each emitter's in-band
    signal through the photodiodes' filters per watt, over the 850 nm responsivity the
    photodiode model applies) each emitter's light is weighted by its spectrum; without
    them the output is the plain irradiance (a bare detector with a flat response). A
    ``daylight`` (aira_drake.light.daylight.Daylight) adds the sun and sky, already weighted.

    .. pydrake_system::

        name: LightTransport
        input_ports:
        - drone_state
        - servo_tilt
        - radiant_power_w
        output_ports:
        - effective_irradiance

    drone_state: (13,) free-body state of the drone (see aira_drake.frames).
    servo_tilt: (1,) rad, tilt of the motorized photodiode (0 side, pi/2 down).
    radiant_power_w: (n_emitters,) W, from the Bulb.
    effective_irradiance: (n_photodiodes,) W/m^2.
    """

    def __init__(self, geometry, emitters, rig, photodiode_params, reflections=None, *,
                 spectral_weights=None, daylight=None):
        super().__init__()
        self._spectral_weights = (None if spectral_weights is None
                                  else np.asarray(spectral_weights, float))
        self._daylight = daylight
        self._reflections = reflections
        self._geometry = geometry
        self._emitters = list(emitters)
        self._nominal_power = np.array([e.radiant_power_w for e in self._emitters])
        self._rig_frames = rigs.RigFrames(rig)
        self._pd_params = photodiode_params
        # The transport's default is the cosine receiver with the FOV cut-off, which is
        # what photodiode.angular_response does without a table: skip the extra call.
        self._response = None
        if photodiode_params.angular_response_deg:
            self._response = lambda c: photodiode.angular_response(c, photodiode_params)
        n = len(rig.mounts)
        self._state_port = self.DeclareVectorInputPort("drone_state", frames.STATE_SIZE)
        self._tilt_port = self.DeclareVectorInputPort("servo_tilt", 1)
        self._power_port = self.DeclareVectorInputPort("radiant_power_w", len(self._emitters))
        self._irradiance_port = self.DeclareVectorOutputPort(
            "effective_irradiance", n, self._calc_irradiance)

    def get_drone_state_input_port(self):
        return self._state_port

    def get_tilt_input_port(self):
        return self._tilt_port

    def get_radiant_power_input_port(self):
        return self._power_port

    def get_irradiance_output_port(self):
        return self._irradiance_port

    def photodiode_frames_W(self, drone_state, tilt_rad):
        """(p_WP, n_W) of every photodiode, (N,3) each."""
        R_WB = frames.rotation_from_quaternion_wxyz(drone_state[frames.QUATERNION_WXYZ])
        n_B = self._rig_frames.normals_B(tilt_rad)
        return drone_state[frames.POSITION] + self._rig_frames.p_BP @ R_WB.T, n_B @ R_WB.T

    def _calc_irradiance(self, context, output):
        p_WP, n_W = self.photodiode_frames_W(
            self._state_port.Eval(context), self._tilt_port.Eval(context)[0])
        scale = self._power_port.Eval(context) / self._nominal_power
        if self._spectral_weights is not None:
            scale = scale * self._spectral_weights
        E = transport.direct_irradiance(
            self._geometry, self._emitters, p_WP, n_W,
            fov_deg=self._pd_params.fov_deg, angular_response=self._response,
            emitter_power_scale=scale)
        if self._reflections is not None:
            E = E + self._reflections.reflected_total(
                p_WP, n_W, fov_deg=self._pd_params.fov_deg, angular_response=self._response,
                emitter_power_scale=scale)
        if self._daylight is not None:
            E = E + self._daylight.effective_irradiance(n_W)
        output.SetFromVector(E)
