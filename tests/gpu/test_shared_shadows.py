"""Shared shadow rays (a scene's shadow_rays "shared", shaders/shadow_groups.comp): the leader of
each 3 x 3 group of pixels marches its shadow ray and records the parts of it that its DE balls prove
clear for every ray near it; pass 3 marches the other rays with those parts skipped.

- The parts are clear: at points of rays as far from the leader's as a part allows (its offset and
  turn), an independent float64 DE (app/reference/march.py) is above the hit threshold everywhere
  inside every part.
- The shadows stay: at the benchmark views and at two views of no built-in scene, in the thesis and
  the default look, at least AGREEMENT % of the lit-facing hit pixels get the same shadow as with
  plain rays (hard: lit or not; soft: the penumbra to within SOFT_TOLERANCE), and hardly any pixel
  that plain rays find blocked is called lit.
- They cost fewer DE evaluations (a count, the same on any GPU).
"""

import dataclasses

import numpy as np
import pytest

from app.gpu.pass_programs import SHADOW_GROUP
from app.gpu.renderer import Renderer
from app.model.look import LOOKS
from app.reference.march import reference_de
from tests.gpu.test_shadow_accuracy import OTHER_VIEWS, shadow_factors
from tests.helpers import render, small_scene

SIZE = 128
AGREEMENT = 99.9          # % of the lit-facing hit pixels, as issue 26 asks
WRONGLY_LIT = 0.05        # % of them: lit with shared rays where plain rays are blocked
SOFT_TOLERANCE = 2.0 / 255.0


def views(size=SIZE):
    for name in ("front", "broccolis", "cave", "back"):
        yield name, small_scene(name, (size, size))
    for name, camera in OTHER_VIEWS.items():
        yield name, small_scene("front", (size, size), camera=camera)


def test_fragment_passes_share_shadow_rays_as_compute_ones_do(ctx):
    scene = dataclasses.replace(small_scene("cave", (96, 96)), look=LOOKS["artist"], shadow_rays="shared")
    frames = {passes: render(ctx, scene, passes=passes, count_de_evaluations=True)
              for passes in ("fragment", "compute")}
    a, b = frames["fragment"], frames["compute"]
    assert np.abs(a.color - b.color).max() <= 1.0 / 255.0
    assert a.de_evaluations["groups"] == b.de_evaluations["groups"] > 0


@pytest.mark.parametrize("look", ["thesis", "artist"])
@pytest.mark.parametrize("name,scene", list(views()), ids=[n for n, _ in views()])
def test_shared_shadows_agree_with_plain_ones(ctx, name, scene, look):
    scene = dataclasses.replace(scene, look=LOOKS[look])
    plain, facing, _ = shadow_factors(ctx, scene, "plain")
    shared, _, _ = shadow_factors(ctx, scene, "shared")
    plain, shared = plain[facing], shared[facing]
    assert facing.sum() > 1000
    if look == "thesis":   # a hard shadow
        same = (plain > 0.5) == (shared > 0.5)
        wrongly_lit = (shared > 0.5) & (plain <= 0.5)
    else:                  # a soft one: 0 where the hard shadow is
        same = np.abs(plain - shared) <= SOFT_TOLERANCE
        wrongly_lit = (shared > 0.0) & (plain == 0.0)
    agreement = 100.0 * same.mean()
    assert agreement >= AGREEMENT, (agreement, int((~same).sum()), int(facing.sum()))
    assert 100.0 * wrongly_lit.mean() <= WRONGLY_LIT, (int(wrongly_lit.sum()), int(facing.sum()))


def group_records(renderer) -> dict:
    """The groups' buffer (shaders/shadow_group_data.glsl) as arrays, one row per group."""
    raw = np.frombuffer(renderer._groups.read(), np.float32).reshape(-1, 20)
    return {"origin": raw[:, 0:3], "offset": raw[:, 3], "dir": raw[:, 4:7], "turn": raw[:, 7],
            "start": raw[:, 8:10], "stop": raw[:, 10:12], "leader": raw[:, 16].view(np.int32)}


@pytest.mark.parametrize("look", ["thesis", "artist"])
@pytest.mark.parametrize("name", ["front", "cave", "close-top"])
def test_parts_are_clear_for_every_ray_near_the_leader(ctx, rng, name, look):
    camera = OTHER_VIEWS.get(name)
    scene = small_scene("front" if camera else name, (96, 96), **({"camera": camera} if camera else {}))
    scene = dataclasses.replace(scene, look=LOOKS[look], shadow_rays="shared")
    r = Renderer(ctx, scene.width, scene.height)
    try:
        r.render(scene)
        g = group_records(r)
    finally:
        r.release()
    p = scene.params
    checked = 0
    for k in np.flatnonzero(g["leader"] >= 0):
        for j in range(2):
            a, b = float(g["start"][k, j]), float(g["stop"][k, j])
            if not b > a:
                continue
            u = np.linspace(a, b, 12, endpoint=False) + (b - a) / 24.0
            # points of rays as far off the leader's as the part allows: offset + turn u, any direction
            e = rng.normal(size=(len(u), 3))
            e /= np.linalg.norm(e, axis=1, keepdims=True)
            radius = g["offset"][k] + g["turn"][k] * u
            y = (g["origin"][k].astype(np.float64) + u[:, None] * g["dir"][k].astype(np.float64)
                 + radius[:, None] * e)
            d = reference_de(y, p.power, p.iterations)
            assert np.all(d >= p.shadow_alpha * u * (1.0 - 1e-3)), (k, j, (d / (p.shadow_alpha * u)).min())
            checked += len(u)
    assert checked > 2000, checked


def shadow_de(ctx, scene, shadow_rays) -> float:
    """Shadow DE evaluations per pixel: the frame's with shadows less the frame's without."""
    r = Renderer(ctx, scene.width, scene.height, count_de_evaluations=True)
    try:
        totals = []
        for shadows in (True, False):
            r.render(dataclasses.replace(scene, shadows=shadows, shadow_rays=shadow_rays))
            totals.append(sum(r.read().de_evaluations.values()))
    finally:
        r.release()
    return (totals[0] - totals[1]) / (scene.width * scene.height)


@pytest.mark.parametrize("name", ["cave", "broccolis"])
def test_shared_shadow_rays_cost_fewer_evaluations(ctx, name):
    scene = dataclasses.replace(small_scene(name, (240, 240)), look=LOOKS["artist"])
    ratio = shadow_de(ctx, scene, "shared") / shadow_de(ctx, scene, "plain")
    assert ratio < 0.75, ratio
