"""Error of a render against a reference render of the same view (same camera, same size).

    hit-mask disagreement   % of pixels hit in one image and missed in the other
    relative depth error    |t - t_ref| / t_ref over the pixels hit in both: median and 99th percentile
    PSNR                    10 log10(1 / MSE) over the RGB values in [0, 1], in dB (+inf: identical)
    FLIP                    NVIDIA's LDR-FLIP (package `flip-evaluator`), mean over the image, in [0, 1]
                            (0: identical); default viewing conditions (67 pixels per degree); the
                            colours are display values, as the PNG stores them, so sRGB input

The step-count ambient occlusion (`--ao steps`, Eq. 5.1, AO = 1 - steps / max steps) is normalised
by each render's own max steps, so a reference with many more steps is lit differently everywhere.
The `*_lighting` metrics therefore compare `lighting_image`s, the colour with that AO divided out
again (hits only; the background is kept): they see geometry, normals and shadows, not AO's scale.
The other AO modes (app/model/shading.py) do not depend on the steps: their lighting image is the colour.

FLIP needs the optional `flip-evaluator` (`pip install -e '.[bench]'`); everything else is numpy.
"""

from __future__ import annotations

import math

import numpy as np


class MetricUnavailable(RuntimeError):
    """An optional metric's package is not installed; str() is one sentence for the user."""


def hit_mask_disagreement(depth: np.ndarray, reference_depth: np.ndarray) -> float:
    """Percent of pixels hit (finite depth) in exactly one of the two images."""
    hit, ref_hit = np.isfinite(depth), np.isfinite(reference_depth)
    _same_shape(hit, ref_hit)
    return 100.0 * float(np.count_nonzero(hit != ref_hit)) / hit.size


def relative_depth_error(depth: np.ndarray, reference_depth: np.ndarray) -> dict:
    """Median and 99th percentile of |t - t_ref| / t_ref where both hit; None where no pixel does.

    A reference hit at t_ref = 0 (the eye inside the set) counts with the absolute error instead.
    """
    _same_shape(depth, reference_depth)
    both = np.isfinite(depth) & np.isfinite(reference_depth)
    if not both.any():
        return {"median": None, "p99": None, "pixels": 0}
    t = depth[both].astype(np.float64)
    t_ref = reference_depth[both].astype(np.float64)
    err = np.abs(t - t_ref) / np.where(t_ref > 0.0, t_ref, 1.0)
    return {"median": float(np.median(err)), "p99": float(np.percentile(err, 99)), "pixels": int(both.sum())}


def psnr(rgb: np.ndarray, reference_rgb: np.ndarray) -> float:
    """PSNR in dB of RGB images with values in [0, 1]; +inf for identical images."""
    _same_shape(rgb, reference_rgb)
    mse = float(np.mean((np.asarray(rgb, np.float64) - np.asarray(reference_rgb, np.float64)) ** 2))
    return math.inf if mse == 0.0 else 10.0 * math.log10(1.0 / mse)


def flip_available() -> bool:
    try:
        import flip_evaluator  # noqa: F401
    except ImportError:
        return False
    return True


def flip(rgb: np.ndarray, reference_rgb: np.ndarray) -> float:
    """Mean LDR-FLIP of `rgb` against `reference_rgb` (both (H, W, 3) in [0, 1], sRGB display values)."""
    _same_shape(rgb, reference_rgb)
    try:
        import flip_evaluator
    except ImportError:
        raise MetricUnavailable("the FLIP metric needs the package flip-evaluator "
                                "(pip install flip-evaluator, or pip install -e '.[bench]')") from None
    ref = np.ascontiguousarray(np.clip(reference_rgb, 0.0, 1.0), dtype=np.float32)
    test = np.ascontiguousarray(np.clip(rgb, 0.0, 1.0), dtype=np.float32)
    _, mean, _ = flip_evaluator.evaluate(ref, test, "LDR", inputsRGB=True, applyMagma=False,
                                         computeMeanError=True)
    return float(mean)


def lighting_image(frame, max_steps: int, ao: str = "steps") -> np.ndarray:
    """RGB with the step-count AO (Eq. 5.1) divided out on hits, clipped to [0, 1]; with another
    `ao` mode (not made of steps) the RGB as it is."""
    rgb = np.asarray(frame.color[..., :3], np.float64)
    if ao != "steps":
        return np.clip(rgb, 0.0, 1.0)
    ao = 1.0 - np.asarray(frame.steps, np.float64) / float(max_steps)
    scale = np.where(frame.hit & (ao > 0.0), 1.0 / np.where(ao > 0.0, ao, 1.0), 1.0)
    return np.clip(rgb * scale[..., None], 0.0, 1.0)


FLIP_KINDS = ("flip", "flip_lighting")


def compare(frame, reference, *, flip_kinds=FLIP_KINDS, max_steps: int | None = None,
            reference_max_steps: int | None = None, ao: str = "steps") -> dict:
    """Every metric of a Frame against a reference Frame (app.gpu.frame.Frame). With both max steps
    given, also PSNR (and FLIP) of the lighting images, AO divided out (`ao`: both renders' AO
    mode, app/model/shading.py). FLIP (about a second per
    megapixel on two cores) only for the kinds in `flip_kinds`; the others are None."""
    rgb, ref_rgb = frame.color[..., :3], reference.color[..., :3]
    depth_error = relative_depth_error(frame.depth, reference.depth)
    out = {
        "hit_mask_disagreement_pct": hit_mask_disagreement(frame.depth, reference.depth),
        "depth_rel_error_median": depth_error["median"],
        "depth_rel_error_p99": depth_error["p99"],
        "psnr_db": psnr(rgb, ref_rgb),
        "flip": flip(rgb, ref_rgb) if "flip" in flip_kinds else None,
    }
    if max_steps is not None and reference_max_steps is not None:
        light, ref_light = lighting_image(frame, max_steps, ao), lighting_image(reference, reference_max_steps, ao)
        out["psnr_lighting_db"] = psnr(light, ref_light)
        out["flip_lighting"] = flip(light, ref_light) if "flip_lighting" in flip_kinds else None
    return out


def _same_shape(a: np.ndarray, b: np.ndarray) -> None:
    if np.shape(a) != np.shape(b):
        raise ValueError(f"images of different sizes: {np.shape(a)} and {np.shape(b)}")
