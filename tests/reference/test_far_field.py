"""The DE's far field (docs/de-far-field.md): at every power and bailout the bulb is where an
independent expectation puts it, not on the ball |p| = R.

The expectations share nothing with the renderer's bound logic:
- app/reference/march.py: a float64 march with its own plain escape-time DE (large escape radius,
  no far-field rule, no far radius, no bounding ball, not the scene's bailout);
- the polar axis, in closed form: on the positive z axis the bulb's map is the real map
  w -> w^p + c (theta = 0 stays 0), bounded for c > 0 exactly while w = w^p + c has a fixed point,
  i.e. up to c* = (p - 1) / p * p^(-1 / (p - 1)) (1/4 at power 2, 0.650 at power 8).

What a wrong image looked like: at power 2, bailout 2 the far radius min(2R, bailout) was R = 2 itself,
|p| - R went to 0 on the ball |p| = 2, and every ray that reached it stopped there: a sphere of radius
2 filling 85 % of a 48 x 48 front view where the bulb covers 17 %.
"""

import numpy as np
import pytest

from app.model import camera as cam
from app.cli import main
from app.reference.de import BOUND_MARGIN, FAR_RADIUS_MIN_FACTOR, far_radius, radii
from app.output.images import read_image
from app.model.params import Camera, RenderParams, Scene, bound_radius, load_scene
from app.reference.march import mask_disagreement, reference_frame, reference_march
from helpers import render

SIZE = 48
#: at most this % of the compared pixels may differ between the GPU's hit mask and the reference's:
#: silhouette pixels where the two estimates stop on either side of a grazed feature (measured
#: 0 .. 0.52 % on llvmpipe; the power-2 sphere differed on 68 %, power 2.001 on 54 %)
MASK_TOLERANCE_PCT = 2.0
#: median relative depth difference to the reference over pixels both hit: the two estimates stop
#: at different places of the same hit shell (alpha = 0.001); the sphere's was 0.1 and more
DEPTH_TOLERANCE = 0.01


def view(power, bailout=2.0, iterations=10, method="classic", steps=300, size=SIZE):
    """The stress run's power view: the whole bulb, 2.4 R away, a little from above."""
    R = bound_radius(power)
    return Scene(camera=Camera(eye=(0, -2.4 * R, 0.7 * R), target=(0, 0, 0), up=(0, 0, 1)), shadows=False,
                 params=RenderParams(power=power, bailout=bailout, iterations=iterations, steps=steps),
                 method=method, width=size, height=size)


CASES = [(p, b, 10, "classic") for p in (2.0, 2.001, 2.2, 2.5, 3.0, 5.5, 8.0, 16.0) for b in (2.0, 64.0)] + \
    [(2.0, 2.0, 1, "classic"), (2.0, 2.0, 64, "classic"), (2.0, 4.0, 10, "classic"), (2.0, 2.0, 10, "accel")]


@pytest.mark.parametrize("power,bailout,iterations,method", CASES)
def test_hit_mask_matches_the_reference_march(ctx, power, bailout, iterations, method):
    """The GPU's hit mask is the reference march's (float64, no far-field rule) on all but
    MASK_TOLERANCE_PCT of the pixels, and where both hit, the depths agree (not so on the sphere)."""
    s = view(power, bailout, iterations, method)
    frame = render(ctx, s)
    ref, decided = reference_frame(s)
    pct, compared = mask_disagreement(frame.depth, frame.steps, s.params.steps, ref, decided)
    assert compared >= 0.95 * SIZE * SIZE
    assert pct <= MASK_TOLERANCE_PCT, f"{pct:.2f} % of the pixels differ from the reference march"
    assert 0.05 < frame.hit.mean() < 0.95
    both = frame.hit & np.isfinite(ref)
    rel = np.abs(frame.depth[both] - ref[both]) / ref[both]
    assert np.median(rel) < DEPTH_TOLERANCE, f"median relative depth error {np.median(rel):.3g}"


@pytest.mark.parametrize("power", [2.0, 3.0, 8.0])
@pytest.mark.parametrize("iterations", [10, 64])
def test_the_polar_axis_meets_the_bulb_where_the_real_map_says(ctx, power, iterations):
    """A ray down the +z axis (odd image, centre pixel) hits just outside c* = (p-1)/p p^(-1/(p-1)):
    in [c*, c* + 0.1] (the hit shell of the DE's estimate at a parabolic point is wide; measured
    0.033 .. 0.047 at power 2). The sphere bug put it at z = 2. The reference march agrees."""
    c_star = (power - 1.0) / power * power ** (-1.0 / (power - 1.0))
    s = Scene(camera=Camera(eye=(0, 0, 3.0), target=(0, 0, 0), up=(0, 1, 0)), width=25, height=25,
              method="classic", params=RenderParams(power=power, iterations=iterations, steps=1000))
    frame = render(ctx, s)
    z_gpu = 3.0 - float(frame.depth[12, 12])
    depth, decided = reference_march((0, 0, 3.0), np.array([[0.0, 0.0, -1.0]]), power, iterations, 0.001)
    z_ref = 3.0 - float(depth[0])
    assert decided[0]
    for z in (z_gpu, z_ref):
        assert c_star - 1e-3 <= z <= c_star + 0.1, (z, c_star)


def test_the_spike_of_power_2_is_kept(ctx):
    """From below, the +z axis map of power 2 is bounded down to c = -2 (the orbit -2, 2, 2, ...), on
    the ball |p| = R itself: a ray up the axis must hit there, at z in [-2.01, -2]."""
    s = Scene(camera=Camera(eye=(0, 0, -3.0), target=(0, 0, 0), up=(0, 1, 0)), width=25, height=25,
              method="classic", params=RenderParams(power=2.0, steps=1000))
    z = -3.0 + float(render(ctx, s).depth[12, 12])
    assert -2.01 <= z <= -2.0 + 1e-4


def test_the_far_radius_lies_strictly_above_R_and_keeps_the_defaults():
    """F = bailout clamped to [1.5 R, 2 R] over the whole parameter box; at the scenes' power 8,
    bailout 2 it is the bailout, as before (min(2R, bailout) = 2): their images are unchanged."""
    for power in np.linspace(2.0, 16.0, 57):
        R = bound_radius(power)
        for bailout in (2.0, 2.5, 4.0, 16.0, 64.0):
            F = far_radius(power, bailout)
            assert FAR_RADIUS_MIN_FACTOR * R - 1e-12 <= F <= 2.0 * R + 1e-12
            assert F - R >= 0.5 * R - 1e-12            # far-field DE at least F - R = R / 2 > 0
            assert radii(power, bailout)["uBoundingRadius"] == pytest.approx(BOUND_MARGIN * R)
    assert far_radius(8.0, 2.0) == 2.0 == min(2.0 * bound_radius(8.0), 2.0)
    assert far_radius(2.0, 2.0) == 3.0              # was 2 = R: the sphere
    assert far_radius(8.0, 64.0) == pytest.approx(2.0 * bound_radius(8.0))


def test_render_power_2_from_the_command_line(tmp_path, capsys):
    """The issue's command, small: `mandelbulb render --scene front --power 2 --out p2.exr`. Its Z
    channel puts the hits where the reference march does, not on |p| = 2."""
    out = tmp_path / "p2.exr"
    assert main(["render", "--scene", "front", "--power", "2", "--width", "48", "--height", "48",
                 "--out", str(out)]) == 0
    capsys.readouterr()
    pixels, channels = read_image(out)
    z = pixels[..., channels.index("Z")]
    front = load_scene("front")
    s = Scene(camera=front.camera, params=RenderParams(power=2.0), width=48, height=48)
    dirs = cam.pixel_directions(front.camera.eye, front.camera.target, front.camera.up, front.camera.fov, 48, 48)
    hit = np.isfinite(z)
    radius = np.linalg.norm(np.asarray(front.camera.eye) + np.where(hit, z, 0)[..., None] * dirs, axis=-1)[hit]
    assert hit.any() and np.mean(radius > 1.99) < 0.02      # the sphere had every hit at 2.000 .. 2.001
    ref, decided = reference_frame(s)
    steps = pixels[..., channels.index("steps")]
    pct, compared = mask_disagreement(z, steps, s.params.steps, ref, decided)
    assert compared > 0.5 * 48 * 48 and pct <= MASK_TOLERANCE_PCT
