"""Every skip leaves the image exactly as it is without it, for any camera and any alpha.

The skips (app/measure/bench/cli.py SKIPS) and the benchmark-only defines that turn them off:
- the bounding ball (DISABLE_BOUNDING_SKIP marches every ray to a far ball of 1000 R instead): rays
  that miss the ball of the hit region (shaders/march.glsl hitRegionRadius, docs/de-far-field.md)
  cost no DE evaluation, and marches end where they leave it;
- no shadow ray for surfaces facing away from light 1 (DISABLE_SHADOW_SKIP);
- no shadow ray for missed pixels (DISABLE_MISS_SKIP);
- no normal and no shadow ray where the step-count AO is 0, on hits whose view ray used every step
  (DISABLE_BLACK_SKIP).

Swept: camera 1e-3 .. 1000 units from a surface point of the front view (and from the bulb's centre
at 1000 units), fields of view 0.5 .. 120 degrees, alpha 1e-6 .. 0.1, shadow alpha 0.05 and 0.5,
classic, accel3 and accel5, at 16 x 16. Asserted: the same hit mask, the same depth and step count
on every hit, and the same colour on every pixel. Before the hit-region ball, the bounding skip
changed up to 544 of 576 pixels (camera 1000 away, alpha 0.1, whose hit shell is 100 units thick
around a ball of 1.16); accel also differed where pass 1 rode on past the ball without the skip.
"""

import dataclasses
import itertools

import numpy as np
import pytest

from app.model import camera as cam
from app.model.params import Camera, RenderParams, Scene
from app.reference.precision import FRONT_CENTRE_SURFACE
from app.gpu.renderer import Renderer

SIZE = 16
SKIPS = ("DISABLE_BOUNDING_SKIP", "DISABLE_SHADOW_SKIP", "DISABLE_MISS_SKIP", "DISABLE_BLACK_SKIP")
METHODS = (("classic", 3), ("accel", 3), ("accel", 5))


def sweep_views() -> list[Scene]:
    surface = np.asarray(FRONT_CENTRE_SURFACE)
    f = cam.normalize(np.array([0.0, 3.1, -0.95]))
    views = []
    for distance, fov, alpha in itertools.product((1e-3, 0.1, 1.0, 3.0, 30.0, 1000.0), (0.5, 10.0, 45.0, 120.0),
                                                  (1e-6, 1e-3, 0.01, 0.1)):
        eye = surface - distance * f
        views.append(Scene(camera=Camera(eye=tuple(eye), target=tuple(surface), up=(0, 0, 1), fov=fov),
                           params=RenderParams(alpha=alpha), width=SIZE, height=SIZE))
    # the whole bulb from far away, a wide shadow alpha, another power and bailout (another far radius)
    for alpha in (1e-3, 0.1):
        views.append(Scene(camera=Camera(eye=(0, -1000, 300), target=(0, 0, 0), up=(0, 0, 1), fov=0.3),
                           params=RenderParams(alpha=alpha), width=SIZE, height=SIZE))
    for kw in ({"shadow_alpha": 0.5}, {"shadow_alpha": 0.5, "alpha": 0.1}, {"power": 2.0, "alpha": 0.01},
               {"power": 16.0, "bailout": 64.0, "alpha": 0.05}):
        views.append(Scene(camera=Camera(eye=(0.4, -2.2, 0.9), target=(0, 0, 0), up=(0, 0, 1), fov=60),
                           params=RenderParams(**kw), width=SIZE, height=SIZE))
    return views


VIEWS = sweep_views()


@pytest.fixture(scope="module")
def renderers(gl_context):
    made = {define: Renderer(gl_context, SIZE, SIZE, count_de_evaluations=True,
                             extra_defines={define: True} if define else None) for define in (None, *SKIPS)}
    yield made
    for r in made.values():
        r.release()


@pytest.mark.parametrize("method,block", METHODS, ids=lambda x: str(x))
@pytest.mark.parametrize("define", SKIPS)
def test_a_skip_changes_no_pixel(ctx, renderers, define, method, block):
    """Over the sweep, the image with the skip is the image without it: hit mask, depth and steps of
    every hit, colour of every pixel. The build without the skip does more work (it is not the same
    program), so the comparison can fail."""
    with_skip, without = renderers[None], renderers[define]
    work_with = work_without = 0
    for view in VIEWS:
        s = dataclasses.replace(view, method=method, shadows=True,
                                params=dataclasses.replace(view.params, block=block))
        with_skip.render(s)
        a = with_skip.read()
        without.render(s)
        b = without.read()
        label = f"{define} {method}{block} eye {s.camera.eye} fov {s.camera.fov} {s.params}"
        assert np.array_equal(a.hit, b.hit), f"{int((a.hit != b.hit).sum())} pixels change hit/miss: {label}"
        assert np.array_equal(a.depth[a.hit], b.depth[b.hit]) and np.array_equal(a.steps[a.hit], b.steps[b.hit]), label
        assert np.array_equal(a.color, b.color), f"{int(np.any(a.color != b.color, axis=-1).sum())} colours: {label}"
        work_with += sum(a.de_evaluations.values())
        work_without += sum(b.de_evaluations.values())
    assert work_without > work_with
