"""The shadow rays' riding distance (docs/shadow-riding.md); mirrors shaders/shadow_accel.comp.

A primary ray from the light L along a unit axis evaluates balls (t_j, r_j = DE), t_{j+1} = t_j + r_j.
Each ball is shrunk to
    r'_j = f r_j - alpha_s max(D - t_j + r_j, 0)
(f: the riding factor in the near field, 1 in the far field; alpha_s: the shadow rays' hit factor;
D: the farthest start of the block's shadow rays from L), and chapter 4's neck test and far exit
(app/reference/riding.py) run on the chain of shrunk balls. A point q of a secondary line through L, within
the returned distance of L, then lies in a shrunk ball j, so its DE is at least
r_j - |q - c_j| >= alpha_s (D - t_j + r_j) >= alpha_s |q - O| for any start O of the block within D
of L: the unaccelerated shadow march from O would not stop there.
"""

from __future__ import annotations

import numpy as np

from app.reference.riding import far_exit, neck_passes


def shadow_riding_distance(ts, rs, far_field, riding_factor, shadow_alpha, farthest, sin_theta, cos_theta):
    """Distance from the light along a secondary line at angle theta within which no shadow ray of the
    block can stop; 0 if it never rides. `far_field[j]`: whether ball j is in the far field."""
    riding, t_prev, r_prev = 0.0, 0.0, 0.0
    for j, (t, r) in enumerate(zip(ts, rs)):
        if r <= 0.0:
            break
        r_ride = (r if far_field[j] else r * riding_factor) - shadow_alpha * max(farthest - t + r, 0.0)
        if r_ride <= 0.0:
            break
        if j > 0 and not neck_passes(t_prev, r_prev, t, r_ride, sin_theta, cos_theta):
            break
        riding = max(riding, far_exit(t, r_ride, sin_theta, cos_theta))
        t_prev, r_prev = t, r_ride
        if t + r > farthest:
            break
    return riding
