"""`mandelbulb stress`'s deep-zoom cases (issue 13): the zoom scenes (app/model/zoom.py) in double,
checked against the float64 reference march, and in float, reported."""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from app.measure.stress import sample_pixels
from app.model.params import Scene
from app.model.zoom import ZOOM_DEPTHS, zoom_scene


def compare_with_reference(frame, scene: Scene, depth: float, i=None, j=None, reference=None) -> dict:
    """A render against the float64 reference march (app/reference/march.py) of the same rays:
    hit-mask agreement over settled pixels (both decided: the reference within its steps, the
    render a hit or a miss with steps to spare), the median |t - t_ref| / depth over pixels hit in
    both (depth: the camera-to-surface distance), NaN/Inf counts. Pixels (i, j): all by default;
    `reference`: reference_frame(scene, i, j) where already computed."""
    from app.reference.march import reference_frame
    if i is None:
        j, i = np.mgrid[0:scene.height, 0:scene.width]
    ref, decided = reference if reference is not None else reference_frame(scene, i=i, j=j)
    got = frame.depth[j, i].astype(np.float64)
    steps = frame.steps[j, i]
    gpu_hit = np.isfinite(got)
    settled = decided & (gpu_hit | (steps < scene.params.steps))
    agree = float(np.mean((gpu_hit == np.isfinite(ref))[settled])) if settled.any() else math.nan
    both = gpu_hit & np.isfinite(ref)
    rel = float(np.median(np.abs(got[both] - ref[both]) / depth)) if both.any() else math.nan
    return {"depth": depth, "settled_pixels": int(settled.sum()), "mask_agreement": agree,
            "hit_both": int(both.sum()), "depth_error_median_rel": rel,
            "nan_inf_colour": int((~np.isfinite(frame.color)).sum()),
            "nan_depth": int(np.isnan(frame.depth).sum())}


#: deep-zoom targets of issue 13 (mandelbulb stress, tests/gpu/test_double.py)
MASK_AGREEMENT_MIN = 0.99
DEPTH_ERROR_MAX_REL = 1e-3


def deep_zoom_failures(result: dict) -> list[str]:
    out = []
    if not result["mask_agreement"] >= MASK_AGREEMENT_MIN:
        out.append(f"hit mask agrees with the float64 march on {100 * result['mask_agreement']:.2f}% of "
                   f"{result['settled_pixels']} settled pixels (< {100 * MASK_AGREEMENT_MIN:g}%)")
    if not result["depth_error_median_rel"] <= DEPTH_ERROR_MAX_REL:
        out.append(f"median depth error {result['depth_error_median_rel']:.3g} of the camera-to-surface "
                   f"distance (> {DEPTH_ERROR_MAX_REL:g})")
    if result["nan_inf_colour"] or result["nan_depth"]:
        out.append(f"{result['nan_inf_colour']} colour values and {result['nan_depth']} depths are NaN/Inf")
    return out


def stress_deep_zoom(renderer, size: int, sample: int = 48, progress=None) -> list[dict]:
    """`mandelbulb stress`'s deep-zoom cases: the zoom scenes at size x size with shadows, classic,
    accel3 and accel5, in double (checked: deep_zoom_failures) and in float (reported: where float
    fails), against the reference march on an at most sample x sample grid of their pixels."""
    from app.reference.march import reference_frame
    rows = []
    before = renderer.precision
    for name, depth in ZOOM_DEPTHS.items():
        base = zoom_scene(depth, size, size, shadows=True)
        ii, jj = sample_pixels(size, size, sample)
        reference = reference_frame(base, i=ii, j=jj)
        for method, block in (("classic", 3), ("accel", 3), ("accel", 5)):
            scene = dataclasses.replace(base, method=method, params=dataclasses.replace(base.params, block=block))
            for precision in ("double", "float"):
                renderer.precision = precision
                renderer.resize(size, size)
                renderer.render(scene)
                result = compare_with_reference(renderer.read(), scene, depth, ii, jj, reference)
                label = f"{name} [{method}{block if method == 'accel' else ''}, {precision}]"
                failures = deep_zoom_failures(result)
                result.update(case=label, scene=name, method=method, block=block, precision=precision,
                              size=[size, size], failures=failures if precision == "double" else [],
                              float_fails=bool(failures) if precision == "float" else None)
                rows.append(result)
                if progress:
                    progress(f"[deep zoom] {label}: mask {100 * result['mask_agreement']:.2f}%, depth error "
                             f"{result['depth_error_median_rel']:.2g}"
                             + (f": {'; '.join(failures)}" if failures and precision == "double" else ""))
    renderer.precision = before
    return rows


def deep_zoom_summary(rows: list[dict]) -> list[str]:
    """`mandelbulb stress`'s lines on the double cases (the float rows are reported in the JSON only)."""
    return [f"deep zoom {r['case']}: hit mask agrees with the float64 march on {100 * r['mask_agreement']:.2f}% of "
            f"{r['settled_pixels']} settled pixels, median depth error {r['depth_error_median_rel']:.2g} of the "
            f"distance{'' if not r['failures'] else ': FAIL'}" for r in rows if r["precision"] == "double"]
