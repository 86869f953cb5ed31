"""Deep zoom in double precision (issue 13): the double build against float64 on the CPU at the zoom
scenes (and float failing there), auto == float where float suffices, the refusals, navigation."""

import dataclasses
import json

import numpy as np
import pytest

from app.gpu import precision_choice as pc
from app.measure import stress_deep as sd
from app.view import deep_zoom as vdz
from app.model import zoom
from app.cli import main
from app.reference.de import de
from app.gpu.de_probe import gpu_de_double
from app.output.images import read_image
from app.view.navigation import MIN_DE, Navigator
from app.model.params import RenderParams, load_scene
from app.gpu.renderer import Renderer

from helpers import run_cli

SIZE = 48


def test_front_surface_point_is_the_des_zero_on_the_centre_ray():
    s = np.asarray(zoom.front_surface_point())
    front = load_scene("front")
    f = np.subtract(front.camera.target, front.camera.eye)
    f = f / np.linalg.norm(f)
    assert 0.0 < de(s) < 1e-15                  # outside, within float64's reach of the surface
    assert de(s + 1e-14 * f) <= 0.0             # a hair further along the ray: inside
    v = s - np.asarray(front.camera.eye)
    assert np.linalg.norm(np.cross(v, f)) < 1e-12 * np.linalg.norm(v)


@pytest.mark.parametrize("name", sorted(zoom.ZOOM_DEPTHS))
def test_zoom_scene_files_are_the_computed_cameras(name):
    """The shipped scene files hold zoom_scene's camera to the last bit, `depth` from the surface."""
    scene, computed = load_scene(name), zoom.zoom_scene(zoom.ZOOM_DEPTHS[name])
    assert scene.camera == computed.camera
    gap = np.linalg.norm(np.subtract(scene.camera.target, scene.camera.eye))
    assert gap == pytest.approx(zoom.ZOOM_DEPTHS[name], rel=1e-3)


def test_double_de_is_good_to_a_fraction_of_an_ulp(ctx):
    """1e-11 around the surface point: the double build's DE against app/reference/de.py in 80-bit extended
    precision is within half an ulp of |p| (median). (Its log is double, shaders/log_double.glsl: with
    float's it was 12 ulps off, docs/double-precision.md.)"""
    rng = np.random.default_rng(3)
    pts = np.asarray(zoom.front_surface_point()) + rng.normal(size=(2048, 3)) * 1e-11
    exact = de(pts.astype(np.longdouble), dtype=np.longdouble)
    ulp = np.spacing(np.linalg.norm(pts, axis=1))
    err = np.abs(gpu_de_double(ctx, pts, RenderParams()) - exact).astype(np.float64) / ulp
    assert np.median(err) < 0.5


@pytest.fixture(scope="module")
def deep_rows(gl_context):
    r = Renderer(gl_context, SIZE, SIZE)
    try:
        yield sd.stress_deep_zoom(r, SIZE)
    finally:
        r.release()


def test_double_agrees_with_the_float64_march_at_1e6_1e9_1e12(deep_rows):
    """Issue 13's targets at 48 x 48, classic, accel3 and accel5 with shadows: hit masks agree on
    >= 99 % of settled pixels, median depth error <= 1e-3 of the camera-to-surface distance, no
    NaN/Inf; and enough pixels were compared for that to mean something."""
    double = [r for r in deep_rows if r["precision"] == "double"]
    assert len(double) == 9
    for r in double:
        assert r["failures"] == [], r["case"]
        assert r["settled_pixels"] > 0.5 * SIZE * SIZE and r["hit_both"] > 0.5 * SIZE * SIZE, r["case"]


def test_float_fails_at_the_same_views(deep_rows):
    """The check could fail: float32 misses the depth targets at every zoom scene (the eye rounds to a
    float32 position up to 3e-8 away: at 1e-9 and 1e-12 inside the bulb)."""
    floats = [r for r in deep_rows if r["precision"] == "float"]
    assert len(floats) == 9
    for r in floats:
        assert r["float_fails"] and r["depth_error_median_rel"] > 10 * sd.DEPTH_ERROR_MAX_REL, r["case"]


def test_auto_is_float_where_float_suffices_and_double_where_it_runs_out(tmp_path):
    """The auto image is the float image where app/reference/precision.py's check is silent, bit for bit (EXR:
    colour, depth and steps), and the double image where it warns."""
    images = {}
    for scene in ("front", "zoom-6"):
        for precision in ("float", "double", "auto"):
            out = tmp_path / f"{scene}-{precision}.exr"
            assert main(["render", "--scene", scene, "--width", "32", "--height", "32", "--precision", precision,
                         "--out", str(out)]) == 0
            images[scene, precision] = read_image(out)[0]
    assert np.array_equal(images["front", "auto"], images["front", "float"])
    assert np.array_equal(images["zoom-6", "auto"], images["zoom-6", "double"])
    assert not np.array_equal(images["zoom-6", "auto"], images["zoom-6", "float"])
    assert not np.array_equal(images["front", "double"], images["front", "float"])   # a different build


def test_auto_switches_exactly_where_the_check_warns_and_back():
    """Along the front view's centre ray: choose_precision('auto') and the viewer's shortcut
    (DeepZoomState, which skips the check's probe march far out) both give double exactly where
    float_runs_out, on the way in and on the way out."""
    state = vdz.DeepZoomState("auto")
    depths = [1e-1, 1e-2, 1e-3, 3e-4, 1e-4, 3e-5, 1e-6, 1e-9]
    seen = []
    for depth in depths + depths[::-1]:
        s = zoom.zoom_scene(depth, 96, 96)
        expected = "double" if pc.float_runs_out(s) else "float"
        assert pc.choose_precision(s, "auto") == expected
        assert state.precision(s, float(de(np.asarray(s.camera.eye)))) == expected
        seen.append(expected)
    assert seen[0] == seen[-1] == "float" and "double" in seen


def test_messages_name_the_precision_and_the_depth_it_resolves():
    deep = zoom.zoom_scene(1e-9, 96, 96)
    m = pc.precision_message(deep, "float")
    assert "float32" in m and "--precision double resolves it down to" in m
    m = pc.precision_message(deep, "double")
    assert m.startswith("precision double") and f"{pc.resolution_limit(deep, 'double'):.2g}" in m
    assert pc.precision_message(load_scene("front"), "float") is None
    too_deep = zoom.zoom_scene(1e-15, 960, 960)
    assert pc.precision_message(too_deep, "double").startswith("double precision runs out")
    inside = zoom.zoom_scene(-1e-6, 32, 32)      # 1e-6 past the surface point: inside the bulb
    assert pc.precision_message(inside, "double").startswith("the eye is inside")


def test_double_resolution_limit_at_960():
    """One ulp of |p| (1.1e-16 near the bulb) over half a pixel at fov 45: about 2.6e-13."""
    assert pc.resolution_limit(load_scene("zoom-12"), "double") == pytest.approx(2.57e-13, rel=0.02)


def test_non_integer_power_in_double_is_refused_with_one_line():
    r = run_cli("render", "--scene", "zoom-6", "--power", "7.5", "--precision", "double", "--width", "8",
                "--height", "8", "--out", "/tmp/never-written.png")
    assert r.returncode == 2
    assert r.stderr.strip().count("\n") == 0
    assert r.stderr.startswith("mandelbulb: error: double precision needs an integer --power")


def test_double_poster_is_the_untiled_image(tmp_path):
    whole, tiled = tmp_path / "whole.png", tmp_path / "tiled.png"
    base = ["render", "--scene", "zoom-9", "--width", "48", "--height", "36", "--precision", "double"]
    assert main([*base, "--out", str(whole)]) == 0
    assert main([*base, "--tile", "24x18", "--out", str(tiled)]) == 0
    assert np.array_equal(read_image(whole)[0], read_image(tiled)[0])


def test_navigation_flies_to_1e12_in_double_and_backs_away():
    """Eq. 5.3 from zoom-6's camera with the double build's closest approach: the camera ends with a
    DE between 1e-12 and 1e-11 (float's MIN_DE would have stopped it at 1e-4), and backing away works."""
    state = vdz.DeepZoomState("auto")
    p = RenderParams()
    assert state.min_de(p) == vdz.DOUBLE_MIN_DE and vdz.DeepZoomState("float").min_de(p) == MIN_DE
    assert vdz.DeepZoomState("auto").min_de(RenderParams(power=7.5)) == MIN_DE
    nav = Navigator.from_camera(load_scene("zoom-6").camera, speed=100.0)
    cpu = lambda q: float(de(q))  # noqa: E731
    for _ in range(400):
        if nav.move(1, 0, 1.0, cpu, min_de=state.min_de(p)) == 0.0:
            break
    d = cpu(nav.eye)
    assert vdz.DOUBLE_MIN_DE <= d < 10 * vdz.DOUBLE_MIN_DE
    assert nav.move(-1, 0, 1.0, cpu, min_de=state.min_de(p)) > 0.0 and cpu(nav.eye) > d


def test_stress_deep_only_cli(tmp_path):
    out = tmp_path / "s.json"
    r = run_cli("stress", "--deep-only", "--size", "24", "--out", str(out))
    assert r.returncode == 0, r.stdout + r.stderr
    data = json.loads(out.read_text())
    assert len(data["deep_zoom"]) == 18 and data["failed"] == 0
    assert "deep zoom zoom-12 [classic, double]" in r.stdout


def test_bench_precision_is_recorded(tmp_path):
    out = tmp_path / "b.json"
    assert main(["bench", "--scenes", "zoom-9", "--methods", "classic", "--shadows", "on", "--passes", "compute",
                 "--width", "16", "--height", "16", "--frames", "1", "--warmup", "1", "--no-ceiling", "--no-skips",
                 "--no-flip", "--precision", "auto", "--out", str(out)]) == 0
    rows = json.loads(out.read_text())["configurations"]
    assert rows and all(r["precision"] == "double" for r in rows)
    assert all(r["shadow_rays"] == "bundles" for r in rows)   # double builds march bundles


def test_view_refuses_double_with_a_non_integer_power_before_any_window():
    r = run_cli("view", "--scene", "zoom-6", "--power", "7.5", "--precision", "double")
    assert r.returncode == 2 and r.stderr.strip().count("\n") == 0
    assert r.stderr.startswith("mandelbulb: error: double precision needs an integer --power")


@pytest.mark.parametrize("iterations", [20, 30])
def test_zoom_onto_the_surface_of_more_iterations(ctx, iterations):
    """zoom_scene(iterations=N): the camera 1e-12 in front of the N-iteration surface; the double
    render meets the targets against the reference march of N iterations."""
    s = zoom.zoom_scene(1e-12, 32, 32, iterations=iterations)
    assert s.params.iterations == iterations
    assert 0.0 < de(np.asarray(s.camera.target), iterations=iterations) < 1e-15
    r = Renderer(ctx, 32, 32, precision="double")
    r.render(s)
    result = sd.compare_with_reference(r.read(), s, 1e-12)
    r.release()
    assert sd.deep_zoom_failures(result) == [] and result["hit_both"] > 500


@pytest.mark.parametrize("name", ["front", "cave"])
def test_shadow_rays_in_float_past_the_double_threshold_keep_the_image(ctx, name):
    """The double build marches a shadow ray in float once its hit threshold is SHADOW_FLOAT_TAIL
    float ulps of |origin| (shaders/shadow_march.glsl): at views where that is most of the ray, the
    image is the all-double build's (0 pixels differ at 96 x 96; the issue allows 0.1 % of lit ones)."""
    scene = dataclasses.replace(load_scene(name), width=64, height=64, shadows=True)
    frames = {}
    for key, extra in (("tail", {}), ("double", {"SHADOW_FLOAT_TAIL": None})):
        r = Renderer(ctx, 64, 64, precision="double", extra_defines=extra)
        try:
            r.render(scene)
            frames[key] = r.read()
        finally:
            r.release()
    a, b = frames["tail"], frames["double"]
    assert np.array_equal(a.hit, b.hit) and a.hit.mean() > 0.3
    lum = lambda f: f.color[..., :3].sum(axis=-1)[b.hit]
    assert (np.abs(lum(a) - lum(b)) > 1e-3).mean() <= 0.001
