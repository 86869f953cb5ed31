"""The Mandelbox in the stills' looks: its orbit trap (shaders/fractals/mandelbox_trap.glsl) against
a float64 mirror written from that file's comment, and the artist look rendering it whole."""

import dataclasses

import numpy as np

from app.model import camera as cam
from app.reference import mandelbox
from app.model.look import LOOKS, THESIS
from helpers import render, small_scene


def box_trap_albedo(p, iterations=10):
    """float64 mirror of the box's orbit trap and shaders/orbit_trap.glsl's palette: the folds of
    fractals/mandelbox.glsl from z = c, iterates in units of the cube's half side 6."""
    mr2 = mandelbox.MIN_RADIUS ** 2
    z = p.copy()
    unit = mandelbox.CUBE_HALF_SIDE
    trap = np.concatenate([np.abs(z / unit), ((z / unit) ** 2).sum(-1, keepdims=True)], -1)
    for _ in range(iterations):
        z = np.clip(z, -1.0, 1.0) * 2.0 - z
        r2 = np.maximum((z * z).sum(-1), 1e-30)
        z = z * np.clip(np.maximum(mr2 / r2, mr2), 0.0, 1.0)[:, None] * (mandelbox.SCALE / mr2) + p
        u = z / unit
        trap = np.minimum(trap, np.concatenate([np.abs(u), (u * u).sum(-1, keepdims=True)], -1))
    mix = lambda a, b, w: a + (b - a) * np.clip(w, 0, 1)[:, None]
    a = np.broadcast_to(np.array([0.85, 0.80, 0.72]), p.shape)
    a = mix(a, np.array([0.20, 0.52, 0.58]), 2.0 * trap[:, 1])
    a = mix(a, np.array([0.18, 0.28, 0.66]), 2.0 * trap[:, 2] ** 2)
    return mix(a, np.array([0.95, 0.55, 0.22]), trap[:, 3] ** 3)


def measured_albedo(ctx, scene):
    """(hit points in float64 world space, trap-look colour / thesis-look colour there), over the hit
    pixels whose thesis colour is neither black nor clipped."""
    plain = render(ctx, scene)
    trapped = render(ctx, dataclasses.replace(scene, look=dataclasses.replace(THESIS, orbit_trap=True)))
    base = plain.color[..., :3]
    usable = plain.hit & (base.min(axis=-1) > 0.05) & (base.max(axis=-1) < 0.95)
    c = scene.camera
    rays = cam.pixel_directions(c.eye, c.target, c.up, c.fov, scene.width, scene.height)[usable]
    hits = rays * plain.depth[usable].astype(np.float64)[:, None] + np.asarray(c.eye)
    return hits, trapped.color[..., :3][usable] / base[usable]


def test_box_trap_colour_is_the_trap_of_the_hit_point(ctx):
    """Trap colour alone on the box: the render's colour over the thesis look's is the mirror's
    albedo at the hit points (from the depth): median error < 0.01, 90 % within 0.05, and it varies."""
    hits, albedo = measured_albedo(ctx, small_scene("box", (48, 48), method="classic"))
    assert len(hits) > 200
    worst = np.abs(albedo - box_trap_albedo(hits)).max(axis=-1)
    assert np.median(worst) < 0.01 and np.percentile(worst, 90) < 0.05, np.percentile(worst, [50, 90])
    assert albedo.std(axis=0).max() > 0.02          # not one flat colour


def test_box_renders_in_the_artist_look(ctx):
    """The artist look on the box: the same hit mask as the thesis look, a different colour."""
    scene = small_scene("box", (48, 48))
    thesis, artist = render(ctx, scene), render(ctx, dataclasses.replace(scene, look=LOOKS["artist"]))
    assert thesis.hit.mean() > 0.2 and np.array_equal(thesis.hit, artist.hit)
    assert np.abs(artist.color[..., :3][artist.hit] - thesis.color[..., :3][thesis.hit]).mean() > 0.02
