"""Sweep mode: alpha x steps x iterations x methods against one reference per scene; one point per
setting (cost, error), the Pareto front, and whether the shipped defaults lie on it."""

from __future__ import annotations

import dataclasses
import itertools
import math

import numpy as np

from app.measure.bench.markdown import fnum
from app.measure.bench.measure import Bench, de_per_pixel
from app.measure.bench.methods import Method, configure, look_label, reference_scene
from app.model import shading
from app.model.params import PARAMETERS, Scene


SWEEP_ALPHA = (0.0003, 0.001, 0.003, 0.01)


SWEEP_STEPS = (30, 50, 100)


SWEEP_ITERATIONS = (6, 10, 14)


ERROR_METRICS = {   # name -> (key in the comparison, lower is better?)
    "flip_lighting": ("flip_lighting", True), "flip": ("flip", True),
    "depth_median": ("depth_rel_error_median", True), "depth_p99": ("depth_rel_error_p99", True),
    "mask": ("hit_mask_disagreement_pct", True), "psnr": ("psnr_db", False),
}


def sweep_settings(alphas, steps, iterations, methods: list[Method]) -> list[dict]:
    """Every combination; the methods vary fastest, so an interrupted sweep has compared them all
    at each setting it reached."""
    return [{"alpha": a, "steps": s, "iterations": it, "method": m.label}
            for a, s, it, m in itertools.product(alphas, steps, iterations, methods)]


def run_sweep(bench: Bench, scenes: list[Scene], methods: list[Method], shadows: bool, params: dict,
              alphas, steps, iterations, out: dict) -> dict:
    """Fills `out` as it goes, so an interrupted run leaves what it measured there."""
    by_label = {m.label: m for m in methods}
    settings = sweep_settings(alphas, steps, iterations, methods)
    configs, references = [], []
    out.update(configurations=configs, references=references, settings=settings)
    refs = {}
    for scene in scenes:
        base = configure(scene, methods[0], shadows, bench.width, bench.height, **params)
        ref_scene = reference_scene(base, alpha=min(alphas), iterations=max(iterations))
        ref = bench.counted_frame(ref_scene)
        refs[id(scene)] = (ref, ref_scene)
        references.append({"scene": scene.name, "look": look_label(scene), "shadows": shadows,
                           "params": dataclasses.asdict(ref_scene.params),
                           "de_per_pixel": de_per_pixel(ref.de_evaluations, bench.width, bench.height)})
        bench.progress.step(f"{scene.name} reference")
    # setting by setting, every scene for each: an interrupted sweep leaves whole settings
    for st in settings:
        m = by_label[st["method"]]
        for scene in scenes:
            ref, ref_scene = refs[id(scene)]
            s = configure(scene, m, shadows, bench.width, bench.height,
                          **{**params, "alpha": st["alpha"], "steps": st["steps"], "iterations": st["iterations"]})
            result, frame = bench.measure(s, build=m.build)     # the method's passes, DE, shadow rays
            configs.append({"scene": scene.name, "look": look_label(s), "shadows": shadows, **st,
                            "passes": m.passes, "de": m.de, "shadow_rays": shading.shadow_rays_of(s),
                            "params": dataclasses.asdict(s.params),
                            **result, "error_vs_reference": bench.compare(frame, s, ref, ref_scene)})
            bench.progress.step(f"{scene.name} {_setting_label(st)}: {fnum(result['ms']['median'])} ms")
    return out


def _setting_label(st: dict) -> str:
    return f"{st['method']} alpha {st['alpha']:g} steps {st['steps']} iterations {st['iterations']}"


def aggregate_sweep(configs: list[dict], settings: list[dict], error: str, cost: str) -> list[dict]:
    """One point per setting: cost (mean over scenes of the median GPU ms, or of DE evaluations per
    pixel) and error (mean over scenes), with `pareto` marking the non-dominated points. A setting
    not measured on every scene (an interrupted sweep) is no point: its cost and error are None."""
    key, lower_better = ERROR_METRICS[error]
    n_scenes = len({(c["scene"], c.get("look")) for c in configs})   # a scene in each look
    points = []
    for st in settings:
        rows = [c for c in configs if all(c[k] == st[k] for k in ("alpha", "steps", "iterations", "method"))]
        if len(rows) < n_scenes:
            rows = []
        errs = [c["error_vs_reference"][key] for c in rows]
        errs = [(-e if not lower_better else e) for e in errs if e is not None and math.isfinite(e)]
        gpu = [c["total_ms"]["median"] for c in rows]
        points.append({**st, "error": float(np.mean(errs)) if errs else None,
                       "gpu_ms": float(np.mean(gpu)) if rows and None not in gpu else None,
                       "wall_ms": float(np.mean([c["wall_ms"]["median"] for c in rows])) if rows else None,
                       "de_per_pixel": float(np.mean([c["de_per_pixel"]["total"] for c in rows])) if rows else None})
    # time on one clock for every point: GPU where every measured point has a trusted GPU total,
    # else wall time for all (a front over mixed clocks would compare different things)
    measured = [p for p in points if p["wall_ms"] is not None]
    clock = "gpu" if measured and all(p["gpu_ms"] is not None for p in measured) else "wall"
    for p in points:
        p["clock"] = clock if cost == "time" else "de"
        p["time_ms"] = p["gpu_ms"] if clock == "gpu" else p["wall_ms"]
        p["ms_source"] = clock
        p["cost"] = p["time_ms"] if cost == "time" else p["de_per_pixel"]
    mark_pareto(points)
    for p in points:
        p["error_display"] = p["error"] if lower_better or p["error"] is None else -p["error"]
    return points


def mark_pareto(points: list[dict], flag: str = "pareto") -> None:
    """points[i][flag] = no other point has cost <= and error <= with one of them strictly less."""
    valid = [p for p in points if p["cost"] is not None and p["error"] is not None]
    for p in points:
        p[flag] = p in valid and not any(
            q is not p and q["cost"] <= p["cost"] and q["error"] <= p["error"]
            and (q["cost"] < p["cost"] or q["error"] < p["error"]) for q in valid)


def defaults_verdict(points: list[dict]) -> dict:
    """Whether the shipped defaults (the scene files' method and block, params' defaults) are on the front."""
    d = {"alpha": PARAMETERS["alpha"].default, "steps": PARAMETERS["steps"].default,
         "iterations": PARAMETERS["iterations"].default, "method": f"accel{PARAMETERS['block'].default}"}
    match = [p for p in points if all(p[k] == d[k] for k in d)]
    if not match:
        return {"defaults": d, "swept": False, "on_front": None, "dominated_by": [],
                "text": f"the shipped defaults ({_setting_label(d)}) were not among the swept settings"}
    p = match[0]
    dominators = [q for q in points if q is not p and q["cost"] is not None and q["error"] is not None
                  and p["cost"] is not None and p["error"] is not None
                  and q["cost"] <= p["cost"] and q["error"] <= p["error"]
                  and (q["cost"] < p["cost"] or q["error"] < p["error"])]
    if not dominators:
        text = f"the shipped defaults ({_setting_label(d)}) are on the Pareto front"
    else:
        best = min(dominators, key=lambda q: (q["error"], q["cost"]))
        text = (f"the shipped defaults ({_setting_label(d)}) are NOT on the Pareto front: "
                f"{_setting_label(best)} is both cheaper and more accurate ({len(dominators)} settings dominate them)")
    return {"defaults": d, "swept": True, "on_front": not dominators,
            "dominated_by": [{k: q[k] for k in ("alpha", "steps", "iterations", "method")} for q in dominators],
            "text": text}
