"""The stress run's wider checks: accel against classic over random views (tunnelling), the walk of
the parameter box against the reference march, and where float32 runs out when zooming in."""

from __future__ import annotations

import dataclasses
import itertools

import numpy as np

from app.measure.bench.methods import configure
from app.reference.precision import FRONT_CENTRE_SURFACE, check_precision, march_float64
from app.reference.march import mask_disagreement, reference_frame
from app.measure.stress import MASK_TOLERANCE_PCT, TUNNELLED_MAX_FRACTION, compare_methods, looking_at, power_view, \
    sample_pixels
from app.model import camera as cam
from app.model.params import PARAMETERS, Camera, RenderParams, Scene, load_scene


def compare_over_views(renderer, views: list[Scene], accel_methods, progress=None) -> list[dict]:
    """compare_methods of each accel method (bench.Method) against classic on each view, and the same
    check with the roles swapped: how often classic passes a surface that accel shows, i.e. the
    float32 noise floor of the check itself. With a counting renderer, also the DE evaluations
    per pass."""
    rows = []
    for k, view in enumerate(views):
        renderer.resize(view.width, view.height)
        renderer.render(dataclasses.replace(view, method="classic"))
        classic = renderer.read()
        for m in accel_methods:
            renderer.render(configure(view, m, view.shadows, view.width, view.height))
            accel = renderer.read()
            c = compare_methods(classic, accel, view)
            reverse = compare_methods(accel, classic, view)
            c.update(view=k, method=m.label, alpha=view.params.alpha, failures=[],
                     reverse_tunnelled_pixels=reverse["tunnelled_pixels"], accel_hits=reverse["classic_hits"],
                     pixels=view.width * view.height, classic_de_evaluations=dict(classic.de_evaluations),
                     accel_de_evaluations=dict(accel.de_evaluations))
            rows.append(c)
        if progress:
            progress(f"[view {k + 1}/{len(views)}] accel vs classic")
    return rows


def tunnelling_summary(rows: list[dict], accel_methods) -> dict:
    """Per accel method over all views: the fraction of classic's hits where accel passed a surface
    classic shows, the reverse fraction (the floor), and a failure above TUNNELLED_MAX_FRACTION."""
    out = {}
    for m in accel_methods:
        mine = [r for r in rows if r["method"] == m.label]
        hits = sum(r["classic_hits"] for r in mine)
        frac = sum(r["tunnelled_pixels"] for r in mine) / max(hits, 1)
        floor = sum(r["reverse_tunnelled_pixels"] for r in mine) / max(sum(r["accel_hits"] for r in mine), 1)
        out[m.label] = {
            "riding_factor": m.riding_factor if m.riding_factor is not None else PARAMETERS["riding_factor"].default,
            "tunnelled_fraction": frac, "classic_passes_accel_fraction": floor,
            "behind_fraction": sum(r["behind_pixels"] for r in mine) / max(hits, 1), "classic_hits": hits,
            "failures": [f"{m.label} tunnels through thin features on {frac:.2g} of classic's hits "
                         f"(> {TUNNELLED_MAX_FRACTION:g}; classic passes accel's surfaces on {floor:.2g})"]
            if frac > TUNNELLED_MAX_FRACTION else []}
    return out


#: the parameter box of the issue, walked on a grid that holds its corners and the settings where
#: bounds meet: power 2 (R = bailout 2), 2.001, the powers where |z|^p of a bailout of 32 or 64
#: passes float32's sqrt(max) (11 .. 16)
WALK_POWERS = (2.0, 2.001, 2.3, 3.0, 4.0, 5.5, 8.0, 10.0, 11.0, 12.0, 14.0, 16.0)


WALK_BAILOUTS = (2.0, 2.5, 4.0, 8.0, 16.0, 32.0, 64.0)


WALK_ITERATIONS = (1, 2, 3, 5, 10, 30, 64)


def parameter_box_walk(renderer, size: int = 32, powers=WALK_POWERS, bailouts=WALK_BAILOUTS,
                       iterations=WALK_ITERATIONS, methods=("classic", "accel"), progress=None) -> list[dict]:
    """Every (power, bailout, iterations) of the grid, from afar (the whole bulb) and from near, per
    method at 300 steps: the hit mask against the reference march (all size x size pixels). A setting
    fails where more than MASK_TOLERANCE_PCT of the pixels differ or a colour is NaN/Inf. This is how
    the interacting settings among the stress cases were found."""
    rows = []
    references = {}   # the reference march reads the camera, size, power, iterations and alpha only
    grid = list(itertools.product(powers, bailouts, iterations))
    for k, (power, bailout, its) in enumerate(grid):
        params = RenderParams(power=power, bailout=bailout, iterations=its, steps=300)
        for near in (False, True):
            for method in methods:
                s = dataclasses.replace(power_view(params, size, near), method=method)
                renderer.resize(size, size)
                renderer.render(s)
                frame = renderer.read()
                c = s.camera
                key = (c.eye, c.target, c.up, c.fov, size, power, its, params.alpha)
                if key not in references:
                    references[key] = reference_frame(s)
                ref, decided = references[key]
                pct, compared = mask_disagreement(frame.depth, frame.steps, params.steps, ref, decided)
                failures = []
                if pct > MASK_TOLERANCE_PCT:
                    failures.append(f"hit mask differs from the reference march on {pct:.1f}% of the pixels")
                if not np.isfinite(frame.color).all():
                    failures.append("colour values are NaN or Inf")
                rows.append({"power": power, "bailout": bailout, "iterations": its,
                             "view": "near" if near else "whole", "method": method, "mask_disagreement_pct": pct,
                             "pixels_compared": compared, "hit_pct": 100.0 * float(frame.hit.mean()),
                             "failures": failures})
        if progress and (k + 1) % 20 == 0:
            progress(f"[parameter box {k + 1}/{len(grid)}] "
                     f"{sum(bool(r['failures']) for r in rows)} settings x views x methods failed so far")
    return rows


def zoom_limit_measurement(ctx, renderer, size: int, noise: float) -> list[dict]:
    """Depth error in pixels against float64 for cameras ever closer to the front surface point,
    with whether check_precision warns: where float32 runs out on this GPU."""
    front = load_scene("front")
    f = np.subtract(front.camera.target, front.camera.eye)
    rows = []
    for delta in (1.0, 0.3, 0.1, 0.03, 0.01, 1e-3, 1e-4, 1e-5, 1e-6):
        s = looking_at(FRONT_CENTRE_SURFACE, f, delta, width=size, height=size, method="classic", shadows=False,
                        params=RenderParams(steps=300))
        renderer.resize(size, size)
        renderer.render(s)
        frame = renderer.read()
        ii, jj = sample_pixels(size, size, 32)
        ref, _ = march_float64(s, i=ii, j=jj)
        got = frame.depth[jj, ii].astype(np.float64)
        both = np.isfinite(ref) & np.isfinite(got)
        footprint = ref[both] * cam.pixel_angle(s.camera.fov, size)
        err_px = float(np.median(np.abs(got[both] - ref[both]) / footprint)) if both.any() else None
        rows.append({"distance": delta, "depth_error_px_median": err_px,
                     "warning_exact_float32": check_precision(s) is not None,
                     "warning_measured_noise": check_precision(s, noise) is not None})
    return rows


def random_views(n: int, size: int, seed: int = 5) -> list[Scene]:
    rng = np.random.default_rng(seed)
    views = []
    for _ in range(n):
        d = rng.normal(size=3)
        d /= np.linalg.norm(d)
        eye = d * rng.uniform(1.15, 2.5)
        target = rng.normal(size=3) * 0.3
        up = (0, 0, 1) if abs(d[2]) < 0.9 else (0, 1, 0)
        views.append(Scene(camera=Camera(eye=tuple(eye), target=tuple(target), up=up), shadows=False,
                           params=RenderParams(alpha=float(rng.choice([0.001, 0.003, 0.01]))),
                           width=size, height=size))
    return views
