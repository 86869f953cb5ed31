"""Light 1's shadow, as the renderer draws it, against an independent float64 march to the light
(app/reference/shadow.py): at the four benchmark views and at two views of no built-in scene, in the
thesis look (a hard shadow) and the default look (a soft one, 0 exactly where the hard shadow is),
with plain and with shared shadow rays (the scene's shadow_rays, app/model/shading.py: SHADOW_RAY_KINDS).

The renderer's shadow of a pixel is read from two renders with lights 2 and 3 black, shadows on and
off: their ratio is the shadow factor (the AO and the colour are the same in both). The compared
pixels are the hit pixels that face light 1 (lit with shadows off) and whose reference march ended.
Metric: the share of them on which renderer and reference agree (hard: factor > 0.5 is lit; soft:
factor 0 is blocked), at least AGREEMENT, and the share the renderer calls lit that the reference
finds blocked, at most WRONGLY_LIT pixels: a shadow ray that runs out of steps counts lit, so that is
the error a short step budget makes.
"""

import dataclasses

import numpy as np
import pytest

from app.model.shading import SHADOW_RAY_KINDS
from app.model import camera as cam
from app.model.look import LOOKS
from app.model.params import Camera, Light
from app.reference.shadow import reference_shadow, shading_normals, shadow_origins
from tests.helpers import render, small_scene

SIZE = 64
AGREEMENT = 99.8     # % of the compared pixels
WRONGLY_LIT = 2      # pixels: 6-8 at broccolis, cave and close-top with the view ray's step budget for
                     # shadow rays (pass_programs.shadow_step_factor 1), 0-2 with twice that

#: views of no built-in scene: around the bulb, at a distance, and close to its surface
OTHER_VIEWS = {
    "side-below": Camera(eye=(1.9, 1.6, -1.2), target=(0.1, -0.1, 0.1), up=(0, 0, 1), fov=40),
    "close-top": Camera(eye=(-0.45, -0.62, 1.05), target=(-0.2, -0.2, 0.55), up=(0, 0, 1), fov=55),
}


def views():
    for name in ("front", "broccolis", "cave", "back"):
        yield name, small_scene(name, (SIZE, SIZE))
    for name, camera in OTHER_VIEWS.items():
        yield name, small_scene("front", (SIZE, SIZE), camera=camera)


def light_one_only(scene):
    dark = [Light(light.position, (0.0, 0.0, 0.0)) for light in scene.lights[1:]]
    return dataclasses.replace(scene, lights=[scene.lights[0], *dark])


def shadow_factors(ctx, scene, shadow_rays):
    """Light 1's shadow per pixel (the ratio of renders with shadows on and off, lights 2 and 3
    black), the mask of the hit pixels that face light 1, and the frame without shadows."""
    scene = light_one_only(scene)
    off = render(ctx, dataclasses.replace(scene, shadows=False))
    on = render(ctx, dataclasses.replace(scene, shadows=True, shadow_rays=shadow_rays))
    unshadowed = off.color[..., :3].sum(-1)
    facing = off.hit & (unshadowed > 0)
    return on.color[..., :3].sum(-1) / np.where(facing, unshadowed, 1.0), facing, off


@pytest.mark.parametrize("shadow_rays", SHADOW_RAY_KINDS)
@pytest.mark.parametrize("look", ["thesis", "artist"])
@pytest.mark.parametrize("name,scene", list(views()), ids=[n for n, _ in views()])
def test_shadow_agrees_with_a_float64_march_to_the_light(ctx, name, scene, look, shadow_rays):
    scene = dataclasses.replace(scene, look=LOOKS[look])
    factor, facing, off = shadow_factors(ctx, scene, shadow_rays)
    factor = factor[facing]
    lit = factor > 0.5 if look == "thesis" else factor > 0.0

    c, p = scene.camera, scene.params
    dirs = cam.pixel_directions(c.eye, c.target, c.up, c.fov, SIZE, SIZE)[facing]
    depth = off.depth[facing].astype(np.float64)
    points = np.asarray(c.eye, np.float64) + depth[:, None] * dirs
    normals = shading_normals(points, depth, cam.pixel_angle(c.fov, SIZE), p.power, p.iterations)
    blocked, decided = reference_shadow(shadow_origins(points, depth, normals, p.alpha),
                                        scene.lights[0].position, p.power, p.iterations, p.shadow_alpha)
    n = int(decided.sum())
    assert n > 0.9 * facing.sum() > 100, (n, int(facing.sum()))
    assert 0 < blocked[decided].mean() < 1, "the view has both lit and shadowed pixels"
    agreement = 100.0 * float(np.mean((lit == ~blocked)[decided]))
    wrongly_lit = int((lit & blocked & decided).sum())
    assert agreement >= AGREEMENT, (agreement, wrongly_lit, n)
    assert wrongly_lit <= WRONGLY_LIT, (agreement, wrongly_lit, n)
