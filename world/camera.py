"""Grey image of the event camera by column ray casting (lcm-sensor-world.md section 3, the column trick).

Every environment element is a vertical box standing on the floor and the camera has no roll or pitch, so each
pinhole column lies in one vertical plane: one horizontal ray per (sub-)column finds the nearest face, and the
rows follow analytically (face between z = 0 and the element's top, floor below, sky above). Pixels are
box-filtered exactly: along the face by integrating the square-wave grating over the column's footprint
(distant gratings blend to their mean grey, as mip-mapped textures do), vertically by the covered fraction of
each row. Optional sub-columns also anti-alias silhouettes. Near clip 0.1 m and far clip (depth) as in Gazebo;
faces are seen from outside only (back faces culled). The kernel is C (world/csrc/gfw_camera.c).
"""

from __future__ import annotations

import ctypes as C

import numpy as np

from world import native
from world.config import CameraConfig, ShadingConfig
from world.environments import Layout

NEAR_M = 0.1


class ColumnCamera:
    """Renders luminance images in [0, 1] of shape (height, width); holds the NRP model's grey reference."""

    def __init__(self, layout: Layout, camera: CameraConfig, shading: ShadingConfig) -> None:
        n = camera.width * camera.subcolumns
        self._lo = np.ascontiguousarray(layout.centre - layout.half, dtype=np.float64)
        self._hi = np.ascontiguousarray(layout.centre + layout.half, dtype=np.float64)
        self._top = np.ascontiguousarray(layout.top, dtype=np.float64)
        self._period = np.ascontiguousarray(layout.grating_m, dtype=np.float64)
        self._checker = np.ascontiguousarray(layout.checker, dtype=np.int32)
        self._is_wall = np.ascontiguousarray(layout.is_wall, dtype=np.int32)
        light = np.asarray(shading.light_direction, dtype=np.float64)
        light = light / np.linalg.norm(light)
        floor = shading.floor_albedo * (shading.ambient + shading.diffuse * max(0.0, -light[2]))
        self.image = np.zeros((camera.height, camera.width))
        self._ray = np.zeros(4 * n)
        self._depth = np.zeros(n)
        self._element = np.zeros(n, dtype=np.int32)
        self._axis = np.zeros(n, dtype=np.int32)
        self._face = np.zeros(n)
        self._white = np.zeros(n)
        self._lit = np.zeros(n)
        self._reference = np.zeros(camera.height * camera.width, dtype=np.int16)
        self._pixel = np.zeros(camera.height * camera.width, dtype=np.int32)
        self._polarity = np.zeros(camera.height * camera.width, dtype=np.int8)
        self._model = native.Model(
            layout.count, self._lo.ctypes.data, self._hi.ctypes.data, self._top.ctypes.data,
            self._period.ctypes.data, self._checker.ctypes.data, self._is_wall.ctypes.data, camera.width, camera.height, camera.subcolumns, camera.focal_px, NEAR_M,
            camera.far_m, camera.mount_forward_m, camera.mount_height_m, shading.stripe_black, shading.stripe_white,
            shading.black_fraction, shading.ambient, shading.diffuse, (C.c_double * 3)(*light), floor, shading.sky)
        self._data = native.Data(self.image.ctypes.data, self._ray.ctypes.data, self._depth.ctypes.data,
                                 self._element.ctypes.data, self._axis.ctypes.data, self._face.ctypes.data,
                                 self._white.ctypes.data, self._lit.ctypes.data, self._reference.ctypes.data)
        self._lib = native.library()
        self._m, self._d = C.byref(self._model), C.byref(self._data)
        self._centre, self._surface = C.c_double(), C.c_double()
        self._pixel_p, self._polarity_p = self._pixel.ctypes.data, self._polarity.ctypes.data  # taken once

    def render(self, x: float, y: float, yaw: float) -> np.ndarray:
        """The image from robot pose (x, y, yaw); the returned array is overwritten by the next call."""
        self._lib.gfw_render(self._m, self._d, x, y, yaw)
        return self.image

    def nrp_reset(self) -> None:
        """The current image becomes the NRP reference."""
        self._lib.gfw_nrp_reset(self._m, self._d)

    def nrp_events(self, threshold: int) -> tuple[np.ndarray, np.ndarray]:
        """NRP events of the current image: flat pixel indices and polarities (ON first, then OFF); the pixel
        indices are overwritten by the next call."""
        count = self._lib.gfw_nrp_events(self._m, self._d, threshold, self._pixel_p, self._polarity_p)
        return self._pixel[:count], self._polarity[:count].copy()

    def clearances(self, x: float, y: float) -> tuple[float, float]:
        """Distances from (x, y) to the nearest clutter-obstacle centre (nan without) and obstacle or wall surface
        (the scene is the camera's; the same definitions as world.measure.clearances)."""
        self._lib.gfw_clearances(self._m, x, y, C.byref(self._centre), C.byref(self._surface))
        return self._centre.value, self._surface.value
