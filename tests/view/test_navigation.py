"""Navigation (section 5.4) without GL: drags turn the view, Eq. 5.3 moves, the camera never enters the bulb."""

import math

import numpy as np
import pytest

from app.model import camera as cam
from app.reference.de import de, march
from app.view.navigation import (MAX_STEP_FRACTION, MIN_DE, POLE_MARGIN, SPEED_RANGE, Navigator, orbit,
                            step_length)
from app.model.params import Camera, RenderParams, load_scene


def cpu(point, params=RenderParams()):
    return float(de(point, params.power, params.iterations, params.bailout))


@pytest.mark.parametrize("name", ["front", "broccolis", "cave", "back"])
def test_navigator_starts_with_the_scene_camera(name):
    """The view before any input is exactly the scene's: same eye, same basis (README convention)."""
    c = load_scene(name).camera
    nav_cam = Navigator.from_camera(c).camera()
    assert np.allclose(nav_cam.eye, c.eye)
    for a, b in zip(cam.basis(nav_cam.eye, nav_cam.target, nav_cam.up), cam.basis(c.eye, c.target, c.up)):
        assert np.allclose(a, b, atol=1e-12)
    assert np.allclose(nav_cam.target, c.target)   # the printed scene keeps the target distance


def test_drag_right_yaws_right_by_the_field_of_view_per_window_height():
    nav = Navigator.from_camera(Camera(eye=(0, -3, 0), target=(0, 0, 0), up=(0, 0, 1), fov=40))
    right0 = nav.right
    nav.drag(50, 0, window_height=200)   # a quarter of the height: 10 degrees
    assert math.degrees(math.acos(np.clip(nav.forward @ [0, 1, 0], -1, 1))) == pytest.approx(10.0)
    assert nav.forward @ right0 > 0            # turned towards where the mouse went
    assert nav.forward @ nav.up == pytest.approx(0.0, abs=1e-12)   # yaw keeps the height
    nav.drag(0, -200, window_height=200)       # drag up: look up by the fov
    assert math.degrees(math.asin(nav.forward @ nav.up)) == pytest.approx(40.0)


def test_pitch_stops_short_of_the_poles():
    """However far one drags, forward stays POLE_MARGIN away from up, so the scene camera stays valid."""
    nav = Navigator.from_camera(Camera(eye=(0, -3, 0), target=(0, 0, 0), up=(0, 0, 1), fov=45))
    for dy in (-1e5, 1e5, -37, 5e4):
        nav.drag(13, dy, window_height=100)
        angle = math.acos(np.clip(abs(nav.forward @ nav.up), 0, 1))
        assert angle >= POLE_MARGIN - 1e-9
        assert np.linalg.norm(nav.forward) == pytest.approx(1.0)
        nav.camera()   # raises ParameterError if up were parallel to the view direction


def test_step_length_is_eq_5_3_clamped():
    assert step_length(1.0, 0.02, 0.5) == pytest.approx(0.01)            # speed * frame time * DE
    assert step_length(3.0, 0.02, 0.5) == pytest.approx(0.03)
    assert step_length(100.0, 0.1, 0.5) == pytest.approx(MAX_STEP_FRACTION * 0.5)
    assert step_length(1.0, 0.02, 0.0) == 0.0 and step_length(1.0, 0.02, -0.1) == 0.0
    assert step_length(1.0, 0.0, 0.5) == 0.0


def test_move_forward_and_sideways_follow_the_de_at_the_camera():
    nav = Navigator.from_camera(load_scene("front").camera)
    eye0, f, r = nav.eye.copy(), nav.forward.copy(), nav.right.copy()
    d0 = cpu(eye0)
    assert d0 > 0.5
    moved = nav.move(1, 0, 0.05, cpu)
    assert moved == pytest.approx(0.05 * d0)
    assert np.allclose(nav.eye - eye0, 0.05 * d0 * f)
    eye1, d1 = nav.eye.copy(), cpu(nav.eye)
    assert d1 < d0                               # nearer the bulb: the next step is shorter
    nav.move(0, -1, 0.05, cpu)                   # left
    assert np.allclose(nav.eye - eye1, -0.05 * d1 * r)
    eye2 = nav.eye.copy()
    nav.move(1, 1, 0.05, cpu)                    # diagonal: same length, not sqrt(2) times
    assert np.linalg.norm(nav.eye - eye2) == pytest.approx(0.05 * cpu(eye2))


def test_speed_factor_scales_and_is_clamped():
    nav = Navigator.from_camera(load_scene("front").camera)
    nav.scale_speed(1.25 ** 2)
    assert nav.speed == pytest.approx(1.5625)
    nav.scale_speed(1e9)
    assert nav.speed == SPEED_RANGE[1]
    nav.scale_speed(1e-12)
    assert nav.speed == SPEED_RANGE[0]


def surface_distance(eye, direction, params=RenderParams(alpha=1e-6, steps=1000)):
    """Where the ray from eye first meets the bulb (fine CPU march, Eq. 5.4 with alpha = 1e-6)."""
    t, _, hit = march(eye, direction, params)
    assert hit
    return t


@pytest.mark.parametrize("name", ["front", "broccolis", "cave", "back"])
def test_camera_never_passes_into_the_bulb(name):
    """Hundreds of full-speed steps straight at the surface: every step stays inside the DE ball of
    its start, the camera ends within a few MIN_DE of the surface (so the test did push it there)
    but never past the first surface point on its path."""
    nav = Navigator.from_camera(load_scene(name).camera, speed=SPEED_RANGE[1])
    eye0, f = nav.eye.copy(), nav.forward.copy()
    t_surface = surface_distance(eye0, f)
    for _ in range(400):
        before, d = nav.eye.copy(), cpu(nav.eye)
        nav.move(1, 0, 0.1, cpu)
        assert np.linalg.norm(nav.eye - before) <= MAX_STEP_FRACTION * d + 1e-15
    assert MIN_DE <= cpu(nav.eye) < 10 * MIN_DE
    assert np.linalg.norm(nav.eye - eye0) < t_surface
    assert np.allclose(np.cross(nav.eye - eye0, f), 0, atol=1e-12)   # straight along the view ray


def test_camera_stopped_at_the_surface_can_back_away():
    nav = Navigator.from_camera(load_scene("front").camera, speed=SPEED_RANGE[1])
    for _ in range(200):
        nav.move(1, 0, 0.1, cpu)
    near = cpu(nav.eye)
    assert near < 10 * MIN_DE
    assert nav.move(1, 0, 0.1, cpu) == 0.0          # refused: would be closer than MIN_DE
    first = nav.move(-1, 0, 0.1, cpu)               # backward is allowed
    assert first > 0.0 and cpu(nav.eye) > near
    for _ in range(60):
        last = nav.move(-1, 0, 0.1, cpu)
    assert last > 10 * first and cpu(nav.eye) > 10 * near   # the step grows with the DE (Eq. 5.3)


def test_no_move_from_inside_the_set():
    nav = Navigator.from_camera(Camera(eye=(0, 0, 0.1), target=(0, 0, 1), up=(0, 1, 0)))
    assert cpu(nav.eye) <= 0
    assert nav.move(1, 0, 0.1, cpu) == 0.0 and np.allclose(nav.eye, (0, 0, 0.1))


def test_orbit_keeps_the_radius_and_turns_about_up():
    p = np.array([2.0, -3.0, 4.0])
    up = np.array([0.0, 0.0, 1.0])
    q = orbit(p, up, math.radians(15), 0.0)
    assert np.linalg.norm(q) == pytest.approx(np.linalg.norm(p))
    assert q[2] == pytest.approx(4.0)
    turned = math.degrees(math.atan2(q[1], q[0]) - math.atan2(p[1], p[0]))
    assert turned == pytest.approx(15.0)             # counter-clockwise seen from above (right-handed)
    q = orbit(p, up, 0.0, math.radians(10))
    elevation = lambda v: math.degrees(math.asin(v[2] / np.linalg.norm(v)))
    assert elevation(q) == pytest.approx(elevation(p) + 10)
    q = orbit(p, up, 0.0, math.radians(500))          # clamped short of the pole
    assert elevation(q) == pytest.approx(90 - math.degrees(POLE_MARGIN))
