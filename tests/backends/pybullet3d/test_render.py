"""backends.pybullet3d.render: frames show the LEDs, lights and ground areas."""

from __future__ import annotations

import numpy as np
import pytest

pb = pytest.importorskip("pybullet", reason="pybullet (the optional 'bullet' extra) is not installed")

from backends.base import RobotSpec, arena_walls  # noqa: E402
from backends.pybullet3d import PyBullet3DBackend  # noqa: E402


def _backend(**kw) -> PyBullet3DBackend:
    return PyBullet3DBackend(**kw)


def test_render_frame_shows_leds_lights_and_ground(tmp_path):
    plt = pytest.importorskip("matplotlib.pyplot")
    b = _backend()
    b.add_robots(RobotSpec(), np.array([[0.0, 0.0, 0.0], [2.0, -2.0, 1.0]]))
    b.add_cubes(0.2, 0.1, np.array([[0.0, 2.0, 0.0]]))
    b.add_walls(arena_walls(10, 10))
    b.add_lights(np.array([[3.0, 3.0]]), ["yellow"])
    b.add_ground_areas(np.array([[-3.0, 3.0, 1.0]]), ["black"])
    w, h = 160, 120
    for camera in ("top", "oblique"):
        b.set_led_colors(np.array([1, 3]))  # red, blue
        img = b.render_frame(w, h, camera)
        assert img.shape == (h, w, 3) and img.dtype == np.uint8
        floor = img[b.pixel_of((-1.0, -3.0, 0.0), w, h, camera)].astype(int)
        led = img[b.pixel_of((0.0, 0.0, b.geometry["led_top"]), w, h, camera)].astype(int)
        assert np.abs(led - floor).sum() > 100
        assert led[0] > 150 and led[1] < 60 and led[2] < 60              # red ring
        ground = img[b.pixel_of((-3.0, 3.0, 0.0), w, h, camera)].astype(int)
        assert ground.sum() < floor.sum() - 300                          # the black area
        b.set_led_colors(np.array([3, 3]))
        led2 = img2 = b.render_frame(w, h, camera)
        led2 = img2[b.pixel_of((0.0, 0.0, b.geometry["led_top"]), w, h, camera)].astype(int)
        assert led2[2] > 150 and led2[0] < 60                            # now blue
    b.set_light_positions(np.array([[-3.0, -3.0]]))
    b.render_frame(w, h, "top")
    path = tmp_path / "frame.png"
    plt.imsave(path, img)
    back = plt.imread(path)
    assert back.shape[:2] == (h, w)
    b.close()
