"""app/gpu/slab_sampler.py: shaders/mesh_sample.comp's slabs are the float64 DE at the grid's points, for
both fractals, whatever the slab's shape and index."""

import numpy as np
import pytest

from app.gpu.slab_sampler import SlabSampler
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
