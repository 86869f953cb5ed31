"""app/gpu/slab_sampler.py: shaders/mesh_sample.comp's slabs are the float64 DE at the grid's points, for
both fractals, whatever the slab's shape and index."""

import numpy as np
import pytest

from app.gpu.slab_sampler import AlbedoSampler, SlabSampler
from app.model import fractals
from app.model.params import load_scene


@pytest.mark.parametrize("name, origin, step", [("front", (-1.2, -1.1, -0.4), 0.05), ("box", (-6.5, -5.0, -3.0), 0.3)])
def test_a_slab_is_the_de_at_its_grid_points(ctx, name, origin, step):
    scene = load_scene(name)
    nx, ny = 37, 29                       # not multiples of the 8 x 8 work group
    with SlabSampler(ctx, scene, origin, step, nx, ny) as sampler:
        for k in (0, 11):
            got = sampler.slab(k)
            i, j = np.mgrid[0:nx, 0:ny]
            points = np.asarray(origin) + step * np.stack([i, j, np.full_like(i, k)], axis=-1)
            want = fractals.cpu_de(scene.fractal, points, scene.params)
            assert got.shape == (nx, ny)
            assert np.abs(got - want).max() < 1e-4 * max(1.0, np.abs(want).max())
            assert np.ptp(got) > 0            # the slab holds a varying field, not a constant


def orbit_trap_albedo(points, params):
    """shaders/orbit_trap.glsl's albedo with fractals/mandelbulb_trap.glsl's orbit, in float64 numpy (the
    trig power map)."""
    from app.reference import de as bulb

    escape = bulb.radii(params.power, params.bailout)["uEscapeRadius"]
    p = params.power
    z = points.copy()
    trap = np.concatenate([np.abs(z), np.sum(z * z, axis=1, keepdims=True)], axis=1)
    live = np.ones(len(z), bool)
    for _ in range(params.iterations):
        live &= np.sum(z * z, axis=1) <= escape * escape
        r = np.linalg.norm(z, axis=1)
        theta = np.where(r > 0, np.arccos(np.clip(z[:, 2] / np.maximum(r, 1e-300), -1, 1)), 0.0)
        phi = np.arctan2(z[:, 1], z[:, 0])
        zn = (r ** p)[:, None] * np.stack([np.sin(p * theta) * np.cos(p * phi), np.sin(p * phi) * np.sin(p * theta),
                                           np.cos(p * theta)], axis=1) + points
        z = np.where(live[:, None], zn, z)
        visit = np.concatenate([np.abs(z), np.sum(z * z, axis=1, keepdims=True)], axis=1)
        trap = np.where(live[:, None], np.minimum(trap, visit), trap)

    def mix(a, b, t):
        return a + (np.asarray(b) - a) * np.clip(t, 0, 1)[:, None]
    albedo = np.tile([0.85, 0.80, 0.72], (len(z), 1))
    albedo = mix(albedo, [0.20, 0.52, 0.58], 2 * trap[:, 1])
    albedo = mix(albedo, [0.18, 0.28, 0.66], 2 * trap[:, 2] ** 2)
    return mix(albedo, [0.95, 0.55, 0.22], trap[:, 3] ** 3)


def test_vertex_albedo_is_the_orbit_trap_colour(ctx, rng):
    scene = load_scene("front")
    points = rng.uniform(-1.1, 1.1, (4000, 3))
    with AlbedoSampler(ctx, scene) as albedo:
        got = albedo(points)
    want = orbit_trap_albedo(points, scene.params)
    close = np.abs(got - want).max(axis=1) < 2e-3
    assert close.mean() > 0.97               # an orbit that escapes on the last step may differ in float32
    assert got.std(axis=0).min() > 0.02      # colours vary over the points
