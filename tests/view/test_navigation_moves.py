"""The moves beyond section 5.4's: roll, up and down, field-of-view zoom (plain numpy, no GL)."""

import math

import numpy as np
import pytest

from app.model import camera as cam
from app.reference.de import de
from app.view.navigation import FOV_RANGE, Navigator
from app.model.params import Camera, load_scene

SIDE_VIEW = Camera(eye=(0, -3, 0), target=(0, 0, 0), up=(0, 0, 1), fov=40)


def cpu(point):
    return float(de(point))


def test_roll_turns_the_image_axes_about_forward_and_the_camera_renders_them():
    """Banking right by 90 degrees: the image's up is the old right, its right the old down; forward and
    the eye stay; the printed camera's basis (README convention) is the rolled one."""
    nav = Navigator.from_camera(SIDE_VIEW)
    f0, r0 = nav.forward.copy(), nav.right.copy()
    u0 = np.cross(r0, f0)
    nav.roll_by(math.radians(90))
    assert np.allclose(nav.image_up, r0, atol=1e-12) and np.allclose(nav.right, -u0, atol=1e-12)
    assert np.array_equal(nav.forward, f0)
    f, r, u = cam.basis(*(np.array(v) for v in (nav.camera().eye, nav.camera().target, nav.camera().up)))
    assert np.allclose(f, f0) and np.allclose(r, nav.right) and np.allclose(u, nav.image_up)
    nav.roll_by(math.radians(300))                  # 390 degrees in all: kept in [-pi, pi]
    assert nav.roll == pytest.approx(math.radians(30))


def test_unrolled_camera_keeps_the_scene_up():
    c = load_scene("front").camera
    assert Navigator.from_camera(c).camera().up == c.up


def test_a_drag_turns_towards_where_the_mouse_went_in_the_rolled_image():
    """Rolled by 90 degrees, a drag to the image's right turns forward towards the image's right (the
    world's down), by the field of view per window height, and keeps the roll."""
    nav = Navigator.from_camera(SIDE_VIEW)
    nav.roll_by(math.radians(90))
    right0 = nav.right.copy()
    nav.drag(50, 0, window_height=200)              # a quarter of the height: 10 degrees
    assert nav.forward @ right0 == pytest.approx(math.sin(math.radians(10)))
    assert nav.forward @ [0, 0, -1] == pytest.approx(math.sin(math.radians(10)))
    nav.drag(-50, 0, window_height=200)
    assert np.allclose(nav.forward, [0, 1, 0], atol=1e-12)


def test_up_and_down_fly_along_the_image_up_by_eq_5_3():
    nav = Navigator.from_camera(load_scene("front").camera)
    nav.roll_by(math.radians(30))
    eye0, up = nav.eye.copy(), nav.image_up.copy()
    d0 = cpu(eye0)
    moved = nav.move(0, 0, 0.05, cpu, up=1)
    assert moved == pytest.approx(0.05 * d0)
    assert np.allclose(nav.eye - eye0, 0.05 * d0 * up, rtol=0, atol=1e-12)
    eye1, d1 = nav.eye.copy(), cpu(nav.eye)
    nav.move(0, 0, 0.05, cpu, up=-1)
    assert np.allclose(nav.eye - eye1, -0.05 * d1 * up, rtol=0, atol=1e-12)


def test_zoom_divides_the_field_of_view_within_its_range():
    nav = Navigator.from_camera(SIDE_VIEW)
    nav.zoom(1.1)
    assert nav.fov == pytest.approx(40 / 1.1) and nav.camera().fov == pytest.approx(40 / 1.1)
    for _ in range(100):
        nav.zoom(1.1)
    assert nav.fov == FOV_RANGE[0]
    for _ in range(100):
        nav.zoom(1 / 1.1)
    assert nav.fov == FOV_RANGE[1]
    nav.camera()                                    # still a valid scene camera
