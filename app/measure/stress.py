"""The stress cases of `mandelbulb stress` (app/measure/stress_cli.py) and their checks: numerical
stability over extreme cameras, parameters and image sizes.

Every case renders with the real renderer and checks (`check_frame`):
- no NaN or Inf in the colour, no NaN or negative depth, step counts in [0, max steps];
- the bulb is where it should be: the hit mask agrees with the reference march on the CPU
  (app/reference/march.py: float64, its own escape-time DE with a large escape radius, no far-field
  rule and no bounding ball, so it shares none of the code's bound logic; at up to SAMPLE x SAMPLE
  pixels) on all but `MASK_TOLERANCE_PCT` of them, and where check_precision (with the GPU's
  measured depth noise) calls the view resolvable, the median relative depth error is below
  `DEPTH_TOLERANCE`;
- special expectations: the eye inside the set hits every pixel at distance 0.
Cases (`stability_cases`) cover camera distance to the surface 1e-4 .. 1000 (far outside the
bailout radius too), inside the set, at the origin, on the polar axis, power 2 .. 16 and
non-integer, iterations 1 .. 64, bailout 2 .. 64, alpha 1e-6 .. 0.1, max steps 1 .. 1000, sizes from
1 x 1 and odd sizes, each in classic and accel, and the settings where bounds interact that
`parameter_box_walk` found (power 2 and 2.001 with bailout 2: the far radius fell on R; powers
11 .. 16 with bailout 32 .. 64: float32 overflow). `compare_methods` checks that accel shows no
surface behind classic's beyond the epsilon (see its docstring for what was measured). The CI
suite (tests/measure/test_stress.py) runs the same cases small; this command runs them larger, walks
the parameter box, renders a tiled 7680 x 4320 frame, measures the float32 zoom limit of the GPU at
hand, and writes JSON.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from app.model import camera as cam
from app.model.params import Camera, RenderParams, Scene, bound_radius, load_scene
from app.reference.precision import FRONT_CENTRE_SURFACE, check_precision
from app.reference.march import mask_disagreement, reference_frame

SAMPLE = 48
MASK_TOLERANCE_PCT = 5.0
DEPTH_TOLERANCE = 0.02
#: accel may tunnel (compare_methods) on at most this fraction of classic's hit pixels, over all
#: views together; at the default riding factor 0.8: 4.9e-5 on llvmpipe, 1.2e-4 (3x3) and 8.1e-5 (5x5)
#: on the H100; at the thesis' k = 1 the H100 gives 4.3e-4, which fails
TUNNELLED_MAX_FRACTION = 3e-4


@dataclass
class Case:
    name: str
    scene: Scene
    expect_all_hit_at_zero: bool = False
    notes: list[str] = field(default_factory=list)


def looking_at(point, direction, distance, fov=45.0, **scene_kw) -> Scene:
    """A camera `distance` away from `point`, back along `direction`, looking at it."""
    d = cam.normalize(direction)
    eye = np.asarray(point, np.float64) - distance * d
    up = (0.0, 0.0, 1.0) if abs(d[2]) < 0.9 else (0.0, 1.0, 0.0)
    return Scene(name=scene_kw.pop("name", "stress"), camera=Camera(eye=tuple(eye), target=tuple(point), up=up,
                                                                    fov=fov), **scene_kw)


def power_view(params: RenderParams, size: int, near: bool = False) -> Scene:
    """The whole bulb of `params.power` from 2.4 R, a little from above (near: from 1.4 R, off-centre)."""
    R = bound_radius(params.power)
    eye = (0.3 * R, -1.3 * R, 0.4 * R) if near else (0, -2.4 * R, 0.7 * R)
    return Scene(camera=Camera(eye=eye, target=(0, 0, 0), up=(0, 0, 1)), params=params, width=size, height=size)


def stability_cases(size: int = 32, methods=("classic", "accel")) -> list[Case]:
    """The stress grid at size x size pixels (odd sizes where the case is about sizes)."""
    front = load_scene("front")
    f = np.subtract(front.camera.target, front.camera.eye)
    surface = np.asarray(FRONT_CENTRE_SURFACE)
    cases = []

    def add(name, scene, **kw):
        for m in methods:
            for block in ((3, 5) if m == "accel" else (3,)):
                s = dataclasses.replace(scene, method=m, params=dataclasses.replace(scene.params, block=block))
                cases.append(Case(f"{name} [{m}{block if m == 'accel' else ''}]", s, **kw))

    # camera distance to the surface: 1e-4 .. 1000, the fov keeping the bulb in view when far
    for delta in (1e-4, 1e-3, 1e-2, 0.1, 1.0, 10.0, 100.0, 1000.0):
        fov = 45.0 if delta < 2 else math.degrees(2 * math.atan(1.6 / delta))
        cases_scene = looking_at(surface if delta < 2 else (0.0, 0.0, 0.0), f,
                                  delta if delta < 2 else delta + 0.87, fov=fov, width=size, height=size,
                                  shadows=True)
        add(f"distance {delta:g}", cases_scene)
    # inside the set, at the origin (r = 0 in the DE), on the polar axis (x = y = 0), exactly
    inside = Scene(camera=Camera(eye=(0.05, -0.05, 0.02), target=(1, -1, 0.3), up=(0, 0, 1)),
                   width=size, height=size)
    add("eye inside the set", inside, expect_all_hit_at_zero=True)
    add("eye at the origin", dataclasses.replace(inside, camera=Camera(eye=(0, 0, 0), target=(0, -1, 0.2),
                                                                         up=(0, 0, 1))),
        expect_all_hit_at_zero=True)
    odd = size | 1   # odd: the centre pixel's ray is exactly the polar axis
    for z in (3.0, -3.0):
        add(f"polar axis from z = {z:g}", Scene(camera=Camera(eye=(0, 0, z), target=(0, 0, 0), up=(0, 1, 0)),
                                               width=odd, height=odd))
    _parameter_cases(add, front, f, size)
    # image sizes: 1 x 1 and odd sizes
    for w, h in ((1, 1), (2, 1), (1, 3), (5, 7), (17, 13), (size | 1, (size // 2) | 1)):
        add(f"size {w}x{h}", dataclasses.replace(front, width=w, height=h))
    return cases



def _parameter_cases(add, front: Scene, f, size: int) -> None:
    """The stress cases of the parameters: each extreme alone, and where bounds interact."""
    # powers, iterations, bailout, alpha, steps
    for power in (2.0, 3.0, 5.5, 8.0, 12.0, 16.0):
        add(f"power {power:g}", power_view(RenderParams(power=power), size))
    base = dataclasses.replace(front, width=size, height=size)
    for kw in ({"iterations": 1}, {"iterations": 64}, {"bailout": 64.0}, {"bailout": 64.0, "iterations": 30},
               {"alpha": 1e-6}, {"alpha": 0.1}, {"steps": 1}, {"steps": 1000}, {"steps": 1000, "alpha": 1e-5}):
        label = ", ".join(f"{k} {v:g}" for k, v in kw.items())
        add(label, dataclasses.replace(base, params=dataclasses.replace(base.params, **kw)))
    # far outside the bailout radius with a large bailout
    add("eye at 100 with bailout 64", looking_at((0, 0, 0), f, 100.0, fov=2.0, width=size, height=size,
                                                  params=RenderParams(bailout=64.0)))
    # where bounds interact (parameter_box_walk on the code before its fixes): at power 2 (and up to
    # about 2.001) with bailout 2 the far radius min(2R, bailout) was R itself and every ray stopped
    # on the ball |p| = R; from power 11 with bailout 64 (14 with 32) |z|^p overflowed float32
    for label, kw in (("power 2, bailout 2, iterations 1", {"power": 2.0, "iterations": 1}),
                      ("power 2.001", {"power": 2.001}), ("power 2, bailout 64", {"power": 2.0, "bailout": 64.0}),
                      ("power 12, bailout 64", {"power": 12.0, "bailout": 64.0}),
                      ("power 14, bailout 32", {"power": 14.0, "bailout": 32.0}),
                      ("power 16, bailout 64, iterations 64", {"power": 16.0, "bailout": 64.0, "iterations": 64})):
        add(label, power_view(RenderParams(**kw), size))


def sample_pixels(width: int, height: int, n: int = SAMPLE):
    """Integer pixel coordinates (i, j) of an at most n x n grid over the image (all where small)."""
    i = np.unique(np.linspace(0, width - 1, min(n, width)).round().astype(int))
    j = np.unique(np.linspace(0, height - 1, min(n, height)).round().astype(int))
    jj, ii = np.meshgrid(j, i, indexing="ij")
    return ii, jj


def _reference_and_warning(s, sample: int, measured_noise, references: dict | None):
    """(reference depth, decided, precision warning) of a case's view, from `references` if there."""
    c = s.camera
    key = (c.eye, c.target, c.up, c.fov, s.width, s.height, dataclasses.astuple(dataclasses.replace(s.params, block=3)),
           sample, measured_noise)
    if references is None or key not in references:
        ii, jj = sample_pixels(s.width, s.height, sample)
        value = (*reference_frame(s, i=ii, j=jj), check_precision(s, measured_noise))
        if references is None:
            return value
        references[key] = value
    return references[key]


def check_frame(case: Case, frame, measured_noise: float | None = None, sample: int = SAMPLE,
                references: dict | None = None) -> dict:
    """Run every expectation on one rendered frame; returns {failures: [...], ...numbers}.
    `references`: a dict kept across calls, where the float64 march and the precision check of a
    view are kept for the next case of the same view (the methods of a view share them: neither
    reads the method or the block)."""
    s = case.scene
    failures = []
    if not np.isfinite(frame.color).all():
        failures.append(f"{int((~np.isfinite(frame.color)).sum())} colour values are NaN or Inf")
    if np.isnan(frame.depth).any() or (frame.depth < 0).any():
        failures.append("depth has NaN or negative values")
    if not (np.isfinite(frame.steps).all() and frame.steps.min() >= 0 and frame.steps.max() <= s.params.steps):
        failures.append(f"step counts outside [0, {s.params.steps}]")
    out = {"case": case.name, "size": [s.width, s.height], "method": s.method, "block": s.params.block,
           "hit_pct": 100.0 * float(frame.hit.mean())}
    if case.expect_all_hit_at_zero:
        if not (frame.hit.all() and np.all(frame.depth == 0.0)):
            failures.append("the eye is inside the set, but not every pixel hits at distance 0")
    else:
        ii, jj = sample_pixels(s.width, s.height, sample)
        ref, decided, warning = _reference_and_warning(s, sample, measured_noise, references)
        got = frame.depth[jj, ii]
        # left out: rays the reference leaves undecided, and GPU rays that ran out of the scene's
        # steps (a miss by the renderer's rule, not by where the bulb is)
        mask, compared = mask_disagreement(got, frame.steps[jj, ii], s.params.steps, ref, decided)
        out["mask_disagreement_pct"] = mask
        out["mask_pixels_compared"] = compared
        out["precision_warning"] = warning
        if mask > MASK_TOLERANCE_PCT and warning is None:
            failures.append(f"hit mask differs from the reference march on {mask:.1f}% of the sampled pixels "
                            f"and the precision check does not warn")
        both = np.isfinite(ref) & np.isfinite(got)
        if both.any():
            rel = float(np.median(np.abs(got[both] - ref[both]) / np.maximum(ref[both], 1e-30)))
            out["depth_rel_error_median"] = rel
            tolerance = max(DEPTH_TOLERANCE, s.params.alpha)   # accel stops elsewhere in the alpha t shell
            if warning is None and rel > tolerance:
                failures.append(f"median relative depth error {rel:.3g} against the reference march "
                                f"(> {tolerance:g}) in a view the precision check calls resolvable")
    out["failures"] = failures
    return out


def compare_methods(classic, accel, scene: Scene) -> dict:
    """accel against classic on one view. `behind`: pixels hit by both where accel's surface lies
    behind classic's by more than the hit shell 2 alpha t, or that classic hits and accel misses
    with steps to spare. Most are not tunnelling: classic stopped in the epsilon shell of a feature
    its ray passes near without touching. `tunnelled`: those where a float64 march from classic's
    hit with alpha / 1000 comes that close to the set before accel's hit, i.e. accel passed a thin
    feature that classic shows.

    Cause: Listing 2.1's DE is not a strict lower bound near the set, so a ball of radius DE can
    hold a thin feature that a secondary ray rides through. Shrinking the balls by alpha t barely
    helps (50 -> 43 on 480 llvmpipe views); riding in balls of k x DE does (`riding_factor`; README:
    1.9e-4 of hits at k = 1, 2.0e-5 at k = 0.75, where classic passes accel's surfaces as often)."""

    from app.reference.de import de

    c, a = classic.depth.astype(np.float64), accel.depth.astype(np.float64)
    p = scene.params
    alpha = p.alpha
    behind = (np.isfinite(c) & np.isfinite(a) & (a > c * (1.0 + 2.0 * alpha) + 1e-6)) | \
        (np.isfinite(c) & ~np.isfinite(a) & (accel.steps < p.steps))
    tunnelled = 0
    if behind.any():
        jj, ii = np.nonzero(behind)
        cm = scene.camera
        dirs = cam.pixel_directions(cm.eye, cm.target, cm.up, cm.fov, scene.width, scene.height, ii, jj)
        eye = np.asarray(cm.eye, np.float64)
        t = c[behind].copy()
        t_end = np.where(np.isfinite(a[behind]), a[behind] * (1.0 - 2.0 * alpha), 1e3)
        close = np.zeros(len(t), bool)
        active = np.ones(len(t), bool)
        for _ in range(20000):
            idx = np.flatnonzero(active)
            if idx.size == 0:
                break
            d = de(eye + t[idx, None] * dirs[idx], p.power, p.iterations, p.bailout)
            stop = d < alpha / 1000.0 * t[idx]
            close[idx[stop]] = True
            active[idx[stop]] = False
            go = idx[~stop]
            t[go] += d[~stop]
            active[go[(t[go] > t_end[go]) | (np.linalg.norm(eye + t[go, None] * dirs[go], axis=1) > 3.0)]] = False
        tunnelled = int(close.sum())
    return {"behind_pixels": int(behind.sum()), "tunnelled_pixels": tunnelled,
            "classic_hits": int(np.isfinite(c).sum())}
