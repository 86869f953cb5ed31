"""One configuration measured: its GPU and wall time, DE evaluations per pixel and frame, with the
renderers (one per build) cached on one GL context; speed-ups between two measurements."""

from __future__ import annotations

import numpy as np

from app.measure import metrics
from app.gpu.frame_timing import time_frames
from app.model.params import Scene
from app.progress import Steps


def speedup(classic: dict, row: dict) -> tuple[float | None, str]:
    """Table 6.1's speed up, 100 (classic ms / ms - 1), from GPU time where both have it, else wall time."""
    for key, source in (("total_ms", "gpu"), ("wall_ms", "wall")):
        a, b = classic[key]["median"], row[key]["median"]
        if a and b:
            return 100.0 * (a / b - 1.0), source
    return None, "none"


def speedup_on(clock: str, classic: dict, row: dict) -> float | None:
    """The speed up on one clock ("gpu": timer queries, "wall": perf_counter around render + finish),
    None where either side has no trusted reading on it: never one clock against another."""
    key = "total_ms" if clock == "gpu" else "wall_ms"
    a, b = classic[key]["median"], row[key]["median"]
    return 100.0 * (a / b - 1.0) if a and b else None


def de_per_pixel(counts: dict[str, int], width: int, height: int) -> dict:
    n = width * height
    out = {k: v / n for k, v in counts.items()}
    out["total"] = sum(counts.values()) / n
    return out


#: a build's (passes, DE) where it names fewer (its shadow rays are the scene's, not the renderer's)
BUILD_DEFAULTS = ("compute", "auto")


class Bench:
    """One GL context, the renderers (one per build) and the reference frames, cached."""

    def __init__(self, ctx, width: int, height: int, *, frames: int, warmup: int,
                 flip_kinds=metrics.FLIP_KINDS, progress=None):
        from app.gpu.renderer import Renderer
        self.ctx, self.width, self.height = ctx, width, height
        self.frames, self.warmup, self.flip_kinds = frames, warmup, tuple(flip_kinds)
        self._Renderer = Renderer
        self._renderers: dict[tuple, object] = {}
        self.progress = progress or Steps(0)
        self.precision = "float"   # --precision, resolved per scene (app/gpu/precision_choice.py)

    def _precision(self, renderer, scene: Scene):
        from app.gpu.precision_choice import choose_precision
        renderer.precision = choose_precision(scene, self.precision)
        return renderer

    def renderer(self, counting: bool = False, define: str | None = None, build: tuple = ("compute", "auto")):
        """build: (passes, de[, shadow_rays]), as Method.build gives it; one renderer per distinct
        (passes, de) build (the COUNT_DE_EVALUATIONS skip is the counting build). The shadow rays are
        the scene's (configure sets them from the method): both kinds render with one renderer."""
        if define == "COUNT_DE_EVALUATIONS":
            counting, define = True, None
        passes, de = (tuple(build) + BUILD_DEFAULTS[len(build):])[:2]
        key = (counting, define, passes, de)
        if key not in self._renderers:
            self._renderers[key] = self._Renderer(self.ctx, self.width, self.height, count_de_evaluations=counting,
                                                  extra_defines={define: True} if define else {},
                                                  passes=passes, de=de)
        return self._renderers[key]

    def release(self):
        for r in self._renderers.values():
            r.release()
        self._renderers.clear()

    def counted_frame(self, scene: Scene, define: str | None = None, build: tuple[str, str] = ("compute", "auto")):
        r = self._precision(self.renderer(counting=True, define=define, build=build), scene)
        r.render(scene)
        return r.read()

    def measure(self, scene: Scene, define: str | None = None,
                build: tuple[str, str] = ("compute", "auto")) -> tuple[dict, object]:
        """Timing, DE counts and the frame of one configuration."""
        r = self._precision(self.renderer(define=define, build=build), scene)
        timing = time_frames(self.ctx, r, scene, self.frames, self.warmup)
        frame = r.read()
        counted = self.counted_frame(scene, define, build)
        result = {
            **timing,
            "fps": (1000.0 / timing["ms"]["median"]) if timing["ms"]["median"] else None,
            "de_per_pixel": de_per_pixel(counted.de_evaluations, self.width, self.height),
            "iterations_per_pixel": de_per_pixel(counted.de_iterations, self.width, self.height),
            "counting_build_identical": bool(np.array_equal(counted.color, frame.color)
                                             and np.array_equal(counted.depth, frame.depth)),
            "hit_pct": 100.0 * float(frame.hit.mean()),
            "finite": bool(np.isfinite(frame.color).all() and not np.isnan(frame.depth).any()),
            "precision": r.precision,
        }
        return result, frame

    def compare(self, frame, scene: Scene, ref_frame, ref_scene: Scene, flip_kinds=metrics.FLIP_KINDS) -> dict:
        kinds = tuple(k for k in self.flip_kinds if k in flip_kinds)
        return metrics.compare(frame, ref_frame, flip_kinds=kinds, max_steps=scene.params.steps,
                               reference_max_steps=ref_scene.params.steps, ao=scene.ao)
