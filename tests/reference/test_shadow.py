"""app/reference/shadow.py's own claims, checked in float64."""

import numpy as np

from app.model.params import RenderParams
from app.reference.march import reference_de
from app.reference.shadow import FAR_RADIUS, reference_shadow


def test_no_shadow_ray_can_be_blocked_outside_the_far_radius():
    # a ray that leaves the ball |p| <= FAR_RADIUS moving outward stays outside it; there the DE
    # exceeds shadow_alpha s for every s up to |p| + 2 (its origin lies within |c| <= 2)
    p = RenderParams()
    rng = np.random.default_rng(1)
    dirs = rng.normal(size=(4000, 3))
    dirs /= np.linalg.norm(dirs, axis=-1, keepdims=True)
    for radius in (FAR_RADIUS, 1.5 * FAR_RADIUS, 3.0 * FAR_RADIUS, 10.0 * FAR_RADIUS):
        d = reference_de(radius * dirs, p.power, p.iterations)
        assert (d > p.shadow_alpha * (radius + 2.0)).all(), (radius, float(d.min()))


def test_a_ray_through_the_bulb_is_blocked_and_one_away_from_it_is_lit():
    p = RenderParams()
    origins = np.array([[0.0, -1.6, 0.0], [0.0, -1.6, 0.0]])
    lights = [np.array([0.0, 3.0, 0.0]), np.array([0.0, -1.6, -4.0])]
    for origin, light, expect in zip(origins, lights, (True, False)):
        blocked, decided = reference_shadow(origin[None], light, p.power, p.iterations, p.shadow_alpha)
        assert decided[0] and blocked[0] == expect
