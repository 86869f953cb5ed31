"""Where float32 runs out: the check's numbers, its warnings, and that renders really degrade where
it warns and not where it is silent (against the float64 march)."""

import dataclasses

import numpy as np
import pytest

from app.measure.depth_noise import measure_depth_noise
from app.reference import precision as pr
from app.measure import stress
from app.model.params import Camera, RenderParams, load_scene
from app.gpu.renderer import Renderer

FRONT = load_scene("front")
F = np.subtract(FRONT.camera.target, FRONT.camera.eye)


def zoomed(delta, size=960, **kw):
    return stress.looking_at(pr.FRONT_CENTRE_SURFACE, F, delta, width=size, height=size, **kw)


def test_float32_ulp():
    assert pr.float32_ulp(1.0) == 2.0 ** -23
    assert pr.float32_ulp(0.87) == 2.0 ** -24
    assert pr.float32_ulp(1000.0) == 2.0 ** -14


def test_front_surface_point_is_on_the_centre_ray_and_the_surface():
    from app.reference.de import de
    p = np.asarray(pr.FRONT_CENTRE_SURFACE)
    assert 0 <= de(p) < 1e-6
    v = p - np.asarray(FRONT.camera.eye)
    assert np.linalg.norm(np.cross(v, F)) < 1e-3 * np.linalg.norm(v) * np.linalg.norm(F)   # within 0.1 deg


def test_the_zoom_limits_stated_in_the_docstring():
    """Exact float32: 1.4e-4 world units at 960 x 960 (about 13,000x), 6.2e-4 at 7680 x 4320."""
    assert pr.resolution_limit(zoomed(1e-3)) == pytest.approx(1.38e-4, rel=0.02)
    big = dataclasses.replace(zoomed(1e-3), width=7680, height=4320)
    assert pr.resolution_limit(big) == pytest.approx(6.2e-4, rel=0.02)


def test_built_in_scenes_are_resolvable():
    for name in ("front", "broccolis", "cave", "back"):
        assert pr.check_precision(load_scene(name)) is None


@pytest.mark.parametrize("delta,warns", [(1e-2, False), (1e-3, False), (3e-4, False), (1e-4, True), (1e-5, True)])
def test_warns_below_the_limit_only(delta, warns):
    w = pr.check_precision(zoomed(delta))
    assert (w is not None) == warns
    if warns:
        assert "float32 runs out" in w and w.count(".") >= 1


def test_warns_for_a_telephoto_zoom_and_a_tiny_alpha_and_the_inside():
    tele = dataclasses.replace(FRONT, camera=dataclasses.replace(FRONT.camera, fov=0.0005))
    assert "pixel spans" in pr.check_precision(tele)
    small = zoomed(3e-5, size=48)
    assert "hit threshold" in pr.check_precision(small)
    inside = dataclasses.replace(FRONT, camera=Camera(eye=(0.05, -0.05, 0.02), target=(1, -1, 0), up=(0, 0, 1)))
    assert "inside" in pr.check_precision(inside)


def test_measured_noise_moves_the_limit_out():
    n = 1e-4
    assert pr.resolution_limit(zoomed(1e-3), n) > 1000 * pr.resolution_limit(zoomed(1e-3))
    assert pr.check_precision(load_scene("cave"), 1e-2) is not None


def test_renders_degrade_where_the_check_warns_and_not_where_it_is_silent(ctx):
    """With this GPU's measured depth noise n: ten times farther than the pixel-footprint bound
    (t pixel_angle = 2 n) the float32 render's median depth error is well below half a pixel, ten
    times nearer well above; the check is silent at the first (when alpha t > n there too) and
    warns at the second."""
    noise = measure_depth_noise(ctx)
    assert noise >= pr.float32_ulp(0.87) / 4
    size = 32
    footprint_limit = noise / (pr.MAX_DEPTH_ERROR_PX * pr.pixel_angle(zoomed(1.0, size=size)))
    r = Renderer(ctx, size, size)
    errors = {}
    for factor in (10.0, 0.1):
        delta = footprint_limit * factor
        s = zoomed(delta, size=size, method="classic", shadows=False, params=RenderParams(steps=300))
        warning = pr.check_precision(s, noise)
        if factor < 1:
            assert warning is not None
        else:
            assert (warning is None) == (s.params.alpha * pr.nearest_surface(s) >= noise)
        r.render(s)
        got = r.read().depth.astype(np.float64)
        ref, _ = pr.march_float64(s)
        both = np.isfinite(ref) & np.isfinite(got)
        footprint = ref[both] * pr.pixel_angle(s)
        errors[factor] = float(np.median(np.abs(got[both] - ref[both]) / footprint))
    r.release()
    assert errors[10.0] < 0.25
    assert errors[0.1] > 2 * pr.MAX_DEPTH_ERROR_PX


def test_the_shortcut_from_the_eye_gives_the_marched_answer(monkeypatch):
    """check_precision settles a view from DE at the eye alone where resolved_beyond says it may; over
    views from the built-in scenes' cameras to 1e-7 from the surface, telephoto to wide, tiny to large
    alpha and images, with and without a measured noise, it gives the warning the march gives."""
    rng = np.random.default_rng(7)
    scenes = [load_scene(n) for n in ("front", "broccolis", "cave", "back")]
    for delta in np.geomspace(1e-7, 1.0, 12):
        for _ in range(3):
            fov = float(rng.uniform(0.01, 90.0))
            size = int(rng.choice([48, 960, 7680]))
            alpha = float(10 ** rng.uniform(-6, -1))
            s = zoomed(float(delta), size=size)
            s = dataclasses.replace(s, camera=dataclasses.replace(s.camera, fov=fov),
                                    params=dataclasses.replace(s.params, alpha=alpha))
            scenes.append(s)
    taken = 0
    for s in scenes:
        for noise in (None, 1e-5):
            fast = pr.check_precision(s, noise)
            d_eye = float(pr.fractals.cpu_de(s.fractal, s.camera.eye, s.params))
            taken += pr.resolved_beyond(s, d_eye, noise)
            with monkeypatch.context() as m:
                m.setattr(pr, "resolved_beyond", lambda *a: False)
                marched = pr.check_precision(s, noise)
            assert fast == marched, (s.camera, s.params.alpha, noise)
    assert taken >= 8          # the shortcut is taken (the built-in views among them), not dead code
    assert pr.resolved_beyond(load_scene("front"), float(pr.fractals.cpu_de("mandelbulb", FRONT.camera.eye,
                                                                              FRONT.params)))
