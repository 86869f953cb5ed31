"""Camera paths (app/output/path.py): the flight passes through every keyframe exactly, its speed follows the
DE at the camera (Eq. 5.3 over the whole path), keyframe timing keeps the given times, and path files
are read strictly and appended to without losing anything."""

import json
import math

import numpy as np
import pytest

from app.model import camera as cam
from app.reference.de import de, radii
from app.model.params import Camera, ParameterError, load_scene
from app.output.path import (MAX_TURN_RATE, Flight, append_keyframe, camera_quaternion, catmull_rom, load_path,
                      path_from_dict, quaternion_axes, slerp)


def key(eye, target=(0, 0, 0), up=(0, 0, 1), fov=45.0, **extra):
    return {"camera": {"eye": list(eye), "target": list(target), "up": list(up), "fov": fov}, **extra}


def random_path(rng, n=5):
    """n keyframes 2.2 .. 3 from the origin, each 30 .. 80 degrees further round it than the one before
    (so the spline stays outside the bulb), looking near the origin."""
    keys = []
    azimuth = 0.0
    for _ in range(n):
        azimuth += math.radians(rng.uniform(30, 80))
        el = rng.uniform(-0.4, 0.4)
        d = np.array([math.cos(azimuth) * math.cos(el), math.sin(azimuth) * math.cos(el), math.sin(el)])
        keys.append(key(d * rng.uniform(2.2, 3.0), target=rng.normal(size=3) * 0.2, up=(0, 0, 1),
                        fov=float(rng.uniform(30, 60)), params={"power": float(rng.uniform(6, 9)),
                                                                "iterations": int(rng.integers(6, 12))}))
    return path_from_dict({"scene": "front", "keyframes": keys})


@pytest.mark.parametrize("timing", ["scale", "keyframes"])
def test_the_flight_passes_through_every_keyframe_exactly(rng, timing):
    path = random_path(rng)
    for i, k in enumerate(path.keyframes):
        k.time = 1.5 * i
    flight = Flight(path, fps=24, timing=timing)
    assert len(flight.keyframe_frames) == 5 and flight.keyframe_frames[0] == 0
    assert flight.keyframe_frames[-1] == flight.frame_count - 1
    for i, k in enumerate(path.keyframes):
        s = flight.scene(flight.keyframe_frames[i])
        assert s.camera == k.camera and s.params == k.params and s.lights == k.lights
    # and the curve itself goes through them: continuous on both sides of every inner keyframe
    for i in range(1, 4):
        k = path.keyframes[i].camera
        f_key, _, u_key = cam.basis(k.eye, k.target, k.up)
        for seg, u in ((i - 1, 1 - 1e-7), (i, 1e-7)):
            s = flight._view(seg, u).camera
            f, _, up = cam.basis(s.eye, s.target, s.up)
            assert np.allclose(s.eye, k.eye, atol=1e-5)
            assert np.allclose(f, f_key, atol=1e-5) and np.allclose(up, u_key, atol=1e-5)
            assert s.fov == pytest.approx(k.fov, abs=1e-4)
    if timing == "keyframes":
        assert flight.keyframe_frames == [round(1.5 * i * 24) for i in range(5)]


def test_speed_scales_with_the_de_at_the_camera():
    """A straight flight towards the bulb: the distance covered per second over DE(camera) is the path's
    speed (up to each segment's rounding to whole frames) while the DE falls 15-fold."""
    path = path_from_dict({"scene": "front", "speed": 0.7, "keyframes": [
        key((0, -4, 0), target=(0, 0, 0)), key((0, -2.2, 0)), key((0, -1.3, 0))]})
    flight = Flight(path, fps=30)
    eyes = np.array([s.camera.eye for s in flight.scenes()])
    middles = (eyes[1:] + eyes[:-1]) / 2
    ratio = np.linalg.norm(np.diff(eyes, axis=0), axis=1) * 30 / de(middles)
    d = de(middles)
    assert d.max() / d.min() > 15
    # the DE jumps where it switches to the exact far-field bound |p| - R (app/reference/de.py): skip that frame
    far = radii(8.0, 2.0)["uFarRadius"]
    r = np.linalg.norm(eyes, axis=1)
    straddles = (r[1:] > far) != (r[:-1] > far)
    assert straddles.sum() == 1
    for i in range(2):
        span = slice(flight.keyframe_frames[i], flight.keyframe_frames[i + 1])
        seg = ratio[span][~straddles[span]]
        correction = flight.segment_seconds[i] * 30 / (flight.keyframe_frames[i + 1] - flight.keyframe_frames[i])
        assert np.allclose(seg, 0.7 * correction, rtol=0.01)
        assert abs(correction - 1) < 0.05
    # half the speed, twice the frames (each segment rounds by at most half a frame)
    slow = Flight(path, fps=30, speed=0.35)
    assert abs(slow.frame_count - 1 - 2 * (flight.frame_count - 1)) <= 2
    # keyframe timing ignores the DE
    for i, k in enumerate(path.keyframes):
        k.time = float(i)
    kept = Flight(path, fps=30, timing="keyframes")
    assert kept.frame_count == 61 and kept.keyframe_frames == [0, 30, 60]


def test_turning_in_place_is_held_to_the_turn_rate():
    """Two keyframes at one eye, looking 90 degrees apart: no distance to time, so the turn rate does."""
    path = path_from_dict({"keyframes": [key((0, -3, 0), target=(0, 0, 0)), key((0, -3, 0), target=(3, -3, 0))]})
    flight = Flight(path, fps=10)
    assert flight.segment_seconds[0] == pytest.approx(math.radians(90) / MAX_TURN_RATE, rel=1e-3)
    scenes = flight.scenes()
    assert all(s.camera.eye == (0.0, -3.0, 0.0) for s in scenes)
    angles = []
    for a, b in zip(scenes, scenes[1:]):
        fa = cam.basis(a.camera.eye, a.camera.target, a.camera.up)[0]
        fb = cam.basis(b.camera.eye, b.camera.target, b.camera.up)[0]
        angles.append(math.acos(min(1.0, fa @ fb)))
    assert np.allclose(angles, math.radians(90) / (flight.frame_count - 1), rtol=1e-6)


def test_centripetal_catmull_rom():
    """Evenly spaced collinear points give the straight line at uniform speed; the segment ends are its
    keyframes; a sharp turn with uneven spacing stays free of loops (centripetal: no self-intersection)."""
    p = [np.array([x, 0.0, 0.0]) for x in range(4)]
    u = np.linspace(0, 1, 11)
    assert np.allclose(catmull_rom(*p, u), np.stack([1 + u, 0 * u, 0 * u], axis=1), atol=1e-12)
    pts = [(0, 0, 0), (1, 0, 0), (1.05, 0.02, 0), (0, 5, 0)]
    curve = catmull_rom(*pts, np.linspace(0, 1, 401))
    assert np.allclose(curve[0], pts[1]) and np.allclose(curve[-1], pts[2])
    # progress along the chord never reverses (a uniform Catmull-Rom loops back here)
    chord = np.subtract(pts[2], pts[1])
    assert (np.diff(curve @ chord) > -1e-12).all()


def test_slerp_and_the_camera_frame():
    a = Camera(eye=(0, -3, 0), target=(0, 0, 0), up=(0, 0, 1))
    b = Camera(eye=(0, -3, 0), target=(3, -3, 0), up=(0, 0, 1))
    qa, qb = camera_quaternion(a), camera_quaternion(b)
    for c, q in ((a, qa), (b, qb)):
        f, _, up = cam.basis(c.eye, c.target, c.up)
        f2, up2 = quaternion_axes(q)
        assert np.allclose(f, f2, atol=1e-12) and np.allclose(up, up2, atol=1e-12)
    f, up = quaternion_axes(slerp(qa, qb, 0.5))
    assert np.allclose(f, cam.normalize([1, 1, 0]), atol=1e-12) and np.allclose(up, [0, 0, 1], atol=1e-12)
    assert np.allclose(slerp(qa, -qb, 0.5), slerp(qa, qb, 0.5))   # -q is the same rotation


def test_bad_paths_are_one_sentence():
    good = [key((0, -3, 0)), key((0, -2, 0))]
    cases = [({"keyframes": good[:1]}, "at least 2 keyframes"),
             ({"keyframes": good, "colour": 1}, "unknown key 'colour'"),
             ({"keyframes": [key((0, -3, 0), zoom=2), good[1]]}, "keyframe 1: unknown key 'zoom'"),
             ({"keyframes": [good[0], key((0, 0, 0), target=(0, 0, 0))]}, "keyframe 2: eye and target must differ"),
             ({"keyframes": good, "timing": "fast"}, "timing must be one of"),
             ({"keyframes": good, "speed": -1}, "speed must be a number"),
             ({"keyframes": [good[0], {**good[1], "params": {"power": 99}}]}, "power must be in")]
    for d, needle in cases:
        with pytest.raises(ParameterError, match=needle):
            path_from_dict(d)
    with pytest.raises(ParameterError, match="keyframe timing needs a time in every keyframe; keyframe 1"):
        Flight(path_from_dict({"keyframes": good}), 30, timing="keyframes")
    with pytest.raises(ParameterError, match="less than one frame apart"):
        Flight(path_from_dict({"keyframes": [{**good[0], "time": 0}, {**good[1], "time": 0.01}]}), 30,
               timing="keyframes")
    with pytest.raises(ParameterError, match="goes inside the bulb between keyframes 1 and 2"):
        Flight(path_from_dict({"keyframes": [key((0, -3, 0)), key((0, 3, 0.01))]}), 30)


def test_append_keyframe_creates_appends_and_never_clobbers(tmp_path):
    scene = load_scene("cave")
    f = tmp_path / "flight.json"
    assert append_keyframe(f, scene) == 1
    moved = load_scene("front")
    assert append_keyframe(f, moved) == 2
    path = load_path(f)
    assert [k.camera for k in path.keyframes] == [scene.camera, moved.camera]
    assert path.keyframes[0].params == scene.params and path.keyframes[1].lights == moved.lights
    assert (path.method, path.width, path.height) == (scene.method, scene.width, scene.height)
    assert not list(tmp_path.glob(".*"))
    other = tmp_path / "notes.json"
    other.write_text('{"todo": 1}')
    with pytest.raises(ParameterError, match="not a path file"):
        append_keyframe(other, scene)
    assert other.read_text() == '{"todo": 1}'
    # a relative scene file in a path resolves next to the path file
    (tmp_path / "s.json").write_text(json.dumps({"params": {"power": 6}}))
    (tmp_path / "p.json").write_text(json.dumps({"scene": "s.json", "keyframes": [key((0, -3, 0)), key((0, -2, 0))]}))
    assert load_path(tmp_path / "p.json").keyframes[1].params.power == 6
