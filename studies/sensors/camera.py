"""The camera as a sensor of a suite: a Mitsuba render of the world from the camera's
pose (:func:`landsight.renderers.camera.render_frame`) and its T-hazard map in image space
from the intensity spread of eq. 1 (Howard & Seraji 2004, section II-B;
:func:`landsight.hazard.thazard.camera_hazard`).
"""

from __future__ import annotations

import dataclasses
import math
from typing import TYPE_CHECKING, ClassVar

import numpy as np

from landsight.core.errors import InputError
from landsight.scenes.pose import Pose
from landsight.studies.config import build
from landsight.studies.config.sensors import CameraConfig
from landsight.studies.sensors.base import Sensor, SensorProducts
from landsight.studies.sensors.footprint import check_sees_terrain

if TYPE_CHECKING:
    from landsight.hazard.lander import LanderSpec
    from landsight.hazard.maps import HazardMap
    from landsight.renderers.camera import CameraFrame
    from landsight.studies.sensors.base import World

#: The camera's errors under the names of its study keys, not of the functions' arguments.
_STUDY_KEYS = {"window_px": "window_m", "window_m": "window_m", "intensity": "",
               "intensity_scale": ""}


def odd_window_px(n: float) -> int:
    """The odd window width nearest ``n`` pixels, at least 3 (a centred window)."""
    k = max(3, int(round(n)))
    return k if k % 2 else k + 1


class CameraSensor(Sensor):
    """The study's camera (``[sensors.camera]``): a rendered frame with its ground truth
    in image space, and the frame's T-hazard map (image space, placed on the ground by
    the fusion)."""

    config_model: ClassVar = CameraConfig
    default_terrain_rules: ClassVar = "camera"
    products: ClassVar = {"{name}.exr": "the camera frame (DN, radiance, hit points, truth)",
                          "{name}.png": "a preview of the frame",
                          "{name}_hazard.exr": "the frame's T-hazard map (image space)"}

    def view(self, pose: Pose) -> tuple[Pose, float, float]:
        cam = build.camera(self.section)
        fov_y = math.degrees(2 * math.atan(cam.tan_half_fov_x * cam.height_px / cam.width_px))
        return build.mount(self.section.mount).sensor_pose(pose), cam.fov_x_deg, fov_y

    def sense(self, world: World, pose: Pose, seed: int) -> SensorProducts:
        from landsight.fusion.sensors import SensorMapInput
        from landsight.renderers.camera import render_frame

        cc = self.section
        cam = build.camera(cc)
        mount = build.mount(cc.mount)
        sensor_pose, fov_x, fov_y = self.view(pose)
        check_sees_terrain(self.name, world, pose, sensor_pose, self.settings.altitude_m,
                           fov_x, fov_y)
        frame = render_frame(world.scene, cam, sensor_pose, sensor=build.sensor(cc),
                             settings=build.render_settings(cc, seed),
                             noise=build.noise(cc), optics=build.optics(cc, seed),
                             exposure=build.exposure(cc))
        # truth_safe / truth_hazard in image space, for models learnt from the frames
        from landsight.studies.sensors.frame_truth import frame_with_truth

        frame = frame_with_truth(frame, world.truth)
        hz = self.hazard_map(frame, world.lander)
        inp = SensorMapInput(self.name, hz, pose=pose, mount=mount,
                             altitude_m=self.settings.altitude_m,
                             certainty_rules=self.certainty_rule_set(),
                             context=self.settings.sun_context)
        files = {f"{self.name}.exr": frame, f"{self.name}.png": frame,
                 f"{self.name}_hazard.exr": hz}
        return SensorProducts(self.name, files, inp, shadow_frame=frame)

    def hazard_map(self, measured: CameraFrame, lander: LanderSpec) -> HazardMap:
        """Eq. 1 over a window of the lander's footprint in pixels at the on-board
        altitude (nadir ground sampling distance), unless ``window_m`` says otherwise."""
        from landsight.hazard.thazard import camera_hazard

        cc, frame = self.section, measured
        cam = build.camera(cc)
        gsd_m = self.settings.altitude_m * cam.ifov_mrad * 1e-3
        window_px = odd_window_px((cc.window_m or lander.footprint_m) / gsd_m)
        if cc.window_m is None and window_px > min(frame.dn.shape):
            # the frame is smaller than one lander footprint: the camera knows nothing at
            # the lander's scale (an all-UNKNOWN map, said so, as a range sensor's; a
            # window_m of the study's own that does not fit stays its error)
            from landsight.hazard.maps import HazardMap

            note = (f"the frame ({frame.dn.shape[0]} x {frame.dn.shape[1]} px) is smaller "
                    f"than one {window_px} px window of the lander's footprint")
            return HazardMap(np.zeros(frame.dn.shape, np.float32),
                             np.ones(frame.dn.shape, bool), frame.image_grid(),
                             sensor=self.name, metadata={"note": note, "window_px": window_px,
                                                         "altitude_m": self.settings.altitude_m})
        try:
            hz = camera_hazard(frame.dn, frame.image_grid(), unknown=~frame.valid,
                               window_px=window_px, lander=lander, sensor=self.name,
                               rule_base=self.terrain_rules(), keep_strengths=False)
        except InputError as exc:  # name the study key, not the function's argument
            if exc.field in _STUDY_KEYS:
                key = ".".join(p for p in ("sensors", self.name, _STUDY_KEYS[exc.field]) if p)
                raise InputError(key, exc.message) from None
            raise
        # the altitude travels with the map, so that `landsight fuse` takes it on its own
        return dataclasses.replace(hz, metadata={**hz.metadata,
                                                 "altitude_m": self.settings.altitude_m})
