"""pybullet3d's visuals (the ``visuals`` capability of :class:`backends.base.Backend`): lights, ground
areas, LED colours and frames from pybullet's tiny (CPU) renderer. Visual state (LED colours, light
positions) is only pushed to pybullet when a frame is rendered, so it costs nothing per physics tick.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pybullet as p

from backends.base import Backend, FloatArray, IntArray
from backends.pybullet3d.urdf import LED_SHAPE

__all__ = ["PyBulletVisuals", "CAMERAS", "DEFAULT_LED_PALETTE", "LED_OFF", "rgba"]

#: LED colour of code ``k`` is ``led_palette[k - 1]``; code 0 is off.
DEFAULT_LED_PALETTE = ("red", "green", "blue", "yellow", "cyan", "magenta", "orange", "purple")
LED_OFF = (0.25, 0.25, 0.25, 1.0)

#: Named cameras for :meth:`PyBullet3DBackend.render_frame`.
CAMERAS = {
    "top": {"target": (0.0, 0.0, 0.0), "distance": 13.0, "yaw": 0.0, "pitch": -89.99, "fov": 45.0},
    "oblique": {"target": (0.0, -0.5, 0.0), "distance": 13.0, "yaw": 0.0, "pitch": -55.0, "fov": 45.0},
}


def rgba(color, alpha: float | None = None) -> tuple[float, float, float, float]:
    """RGBA in [0, 1] of a colour name (any matplotlib name) or an RGB/RGBA sequence."""
    if isinstance(color, str):
        from matplotlib.colors import to_rgba
        out = to_rgba(color)
    else:
        c = [float(v) for v in color]
        if len(c) not in (3, 4):
            raise ValueError(f"a colour must be a name or 3/4 numbers, got {color!r}")
        out = tuple(c) if len(c) == 4 else (*c, 1.0)
    if alpha is not None:
        out = (*out[:3], float(alpha))
    return tuple(float(v) for v in out)


class PyBulletVisuals(Backend):
    """The visual-only members of :class:`~backends.pybullet3d.world.PyBullet3DBackend` (its state:
    ``_cid``, ``_robots``, ``_leds``, ``_leds_shown``, ``_led_palette``, ``_lights``, ``_light_xy``,
    ``_light_height``, ``_lights_dirty``, ``_grounds``, set up by its constructor)."""

    def add_lights(self, xy: FloatArray, colors: Sequence, height: float = 0.8, radius: float = 0.15) -> None:
        """Add visual-only point lights (translucent spheres, no collisions, invisible to rays).

        Args:
            xy: ``(L, 2)`` positions.
            colors: ``L`` colour names (matplotlib names) or RGB(A) tuples.
            height: height above the floor (thesis config: 0.8).
            radius: drawn sphere radius (visual only).
        """
        xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
        if len(colors) != len(xy):
            raise ValueError(f"{len(xy)} lights but {len(colors)} colours")
        self._build_log.append(("add_lights", (xy.copy(), list(colors), height, radius)))
        self._light_height = float(height)
        for (x, y), c in zip(xy.tolist(), colors, strict=True):
            vis = p.createVisualShape(p.GEOM_SPHERE, radius=float(radius), rgbaColor=rgba(c, alpha=0.7),
                                      physicsClientId=self._cid)
            uid = p.createMultiBody(0.0, -1, vis, basePosition=[x, y, self._light_height],
                                    physicsClientId=self._cid)
            self._lights.append(uid)
        self._light_xy = np.vstack([self._light_xy, xy])

    def set_light_positions(self, xy: FloatArray) -> None:
        """Move the lights to ``xy`` ``(L, 2)`` (applied when the next frame is rendered)."""
        xy = np.asarray(xy, dtype=np.float64).reshape(len(self._lights), 2)
        self._light_xy = xy.copy()
        self._lights_dirty = True

    def add_ground_areas(self, xyr: FloatArray, colors: Sequence) -> None:
        """Add visual-only circular ground areas ``(G, 3)`` ``[x, y, radius]`` drawn on the floor."""
        xyr = np.asarray(xyr, dtype=np.float64).reshape(-1, 3)
        if len(colors) != len(xyr):
            raise ValueError(f"{len(xyr)} ground areas but {len(colors)} colours")
        self._build_log.append(("add_ground_areas", (xyr.copy(), list(colors))))
        for (x, y, r), c in zip(xyr.tolist(), colors, strict=True):
            vis = p.createVisualShape(p.GEOM_CYLINDER, radius=float(r), length=0.002, rgbaColor=rgba(c),
                                      physicsClientId=self._cid)
            uid = p.createMultiBody(0.0, -1, vis, basePosition=[x, y, 0.001], physicsClientId=self._cid)
            self._grounds.append(uid)

    def set_led_colors(self, codes: IntArray) -> None:
        """LED ring colour codes ``(N,)``: 0 off, ``k`` is ``led_palette[k - 1]`` (shown in frames)."""
        codes = np.asarray(codes, dtype=np.int64).reshape(len(self._robots))
        if np.any(codes < 0) or np.any(codes > len(self._led_palette)):
            raise ValueError(f"LED codes must lie in [0, {len(self._led_palette)}]")
        self._leds = codes.copy()

    # -- frames ---------------------------------------------------------------------------------
    def render_frame(self, width: int = 320, height: int = 240, camera: str | dict = "oblique") -> np.ndarray:
        """An RGB frame ``(height, width, 3)`` uint8 from pybullet's tiny (CPU) renderer; no display.

        Args:
            width: image width, pixels.
            height: image height, pixels.
            camera: a name from :data:`CAMERAS` (``"top"``: zenithal, ``"oblique"``) or a dict with keys
                ``target`` (xyz), ``distance``, ``yaw``, ``pitch`` (deg), ``fov`` (deg), optional ``near``,
                ``far``.
        """
        cam = dict(CAMERAS[camera]) if isinstance(camera, str) else dict(camera)
        self._push_visuals()
        cid = self._cid
        view = p.computeViewMatrixFromYawPitchRoll(cameraTargetPosition=list(cam["target"]),
                                                   distance=float(cam["distance"]), yaw=float(cam["yaw"]),
                                                   pitch=float(cam["pitch"]), roll=0.0, upAxisIndex=2,
                                                   physicsClientId=cid)
        proj = p.computeProjectionMatrixFOV(fov=float(cam["fov"]), aspect=width / height,
                                            nearVal=float(cam.get("near", 0.1)),
                                            farVal=float(cam.get("far", 100.0)), physicsClientId=cid)
        _w, _h, rgba, _depth, _seg = p.getCameraImage(int(width), int(height), viewMatrix=view,
                                                      projectionMatrix=proj, renderer=p.ER_TINY_RENDERER,
                                                      shadow=0, lightDirection=[0.3, -0.4, 1.0],
                                                      physicsClientId=cid)
        img = np.asarray(rgba, dtype=np.uint8).reshape(int(height), int(width), 4)
        return np.ascontiguousarray(img[:, :, :3])

    def pixel_of(self, xyz: Sequence[float], width: int, height: int, camera: str | dict = "oblique"
                 ) -> tuple[int, int]:
        """``(row, col)`` of world point ``xyz`` in a :meth:`render_frame` image (for tests and overlays)."""
        cam = dict(CAMERAS[camera]) if isinstance(camera, str) else dict(camera)
        view = np.array(p.computeViewMatrixFromYawPitchRoll(
            cameraTargetPosition=list(cam["target"]), distance=float(cam["distance"]), yaw=float(cam["yaw"]),
            pitch=float(cam["pitch"]), roll=0.0, upAxisIndex=2, physicsClientId=self._cid)).reshape(4, 4).T
        proj = np.array(p.computeProjectionMatrixFOV(
            fov=float(cam["fov"]), aspect=width / height, nearVal=float(cam.get("near", 0.1)),
            farVal=float(cam.get("far", 100.0)), physicsClientId=self._cid)).reshape(4, 4).T
        clip = proj @ view @ np.array([*xyz, 1.0])
        ndc = clip[:3] / clip[3]
        col = int(round((ndc[0] + 1.0) * 0.5 * width - 0.5))
        row = int(round((1.0 - ndc[1]) * 0.5 * height - 0.5))
        return row, col

    def _push_visuals(self) -> None:
        """Apply LED colours and light positions to the visual shapes (before a frame is rendered)."""
        cid = self._cid
        for k in np.flatnonzero(self._leds != self._leds_shown).tolist():
            code = int(self._leds[k])
            rgba = LED_OFF if code == 0 else self._led_palette[code - 1]
            p.changeVisualShape(self._robots[k], -1, shapeIndex=LED_SHAPE, rgbaColor=list(rgba),
                               physicsClientId=cid)
        self._leds_shown = self._leds.copy()
        if self._lights_dirty:
            for uid, (x, y) in zip(self._lights, self._light_xy.tolist(), strict=True):
                p.resetBasePositionAndOrientation(uid, [x, y, self._light_height], [0.0, 0.0, 0.0, 1.0],
                                                  physicsClientId=cid)
            self._lights_dirty = False

