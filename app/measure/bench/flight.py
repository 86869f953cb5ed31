"""Frame times of the viewer's reduced-resolution flight on a headless GPU (no window: EGL).

The same flight logic as `mandelbulb view` (app/view/flight.py: `Flight.render_moving` with its scale
controller, `Upscaler` to the window's size) drives a scripted flight: from each scene's camera, W
held (Eq. 5.3, the viewer's clamped step and CPU DE) while the view turns 12 degrees per second,
frames at simulated 60 Hz so that every run flies the same path. The window is an offscreen RGBA8
framebuffer of the measurement's size. After the flight the view stops and is refined at full size
once.

Per frame: the scale and size drawn; the frame time, the wall ms from the frame's start to glFinish
after render + upscale (what a window waits for, and right whether or not the renderer reads its
timer queries without waiting); the GPU ms of each pass as the renderer reports them (from a timer
ring these may be an earlier frame's) and the controller's input made of them (None before any);
the GPU ms of the upscale (a timer query of its own). Per scene a summary of the frames after the
first SETTLE_FRAMES (the scale settling).
"""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np

from app.measure.bench.markdown import fnum
from app.reference.de import de as cpu_de
from app.model.params import load_scene
from app.progress import Steps

FRAME_S = 1.0 / 60.0                 # simulated frame time of Eq. 5.3: the same path on every GPU
TURN_RATE = math.radians(12.0)       # yaw while flying, radians per second
SETTLE_FRAMES = 30                   # frames left out of the summary while the scale settles


def percentile(values, q):
    return float(np.percentile(values, q)) if len(values) else math.nan


def fly(ctx, window, upscaler, scene, target_ms, frames, rows):
    """Fly `frames` frames of `scene` into the framebuffer `window`, appending one dict per frame to
    `rows` (kept when interrupted); returns the refinement's timings."""
    from app.gpu.renderer import Renderer
    from app.view.flight import Flight
    from app.view.navigation import Navigator

    width, height = window.size
    full = Renderer(ctx, width, height)
    flight = Flight(ctx, target_ms=target_ms)
    query = ctx.query(time=True)
    nav = Navigator.from_camera(scene.camera)
    p = scene.params
    de = lambda point: float(cpu_de(np.asarray(point, np.float64), p.power, p.iterations, p.bailout))  # noqa: E731
    try:
        for i in range(frames):
            nav.turn(TURN_RATE * FRAME_S, 0.0)
            nav.move(1, 0, FRAME_S, de)
            current = dataclasses.replace(scene, camera=nav.camera(), width=width, height=height)
            scale = flight.scale
            ctx.finish()
            started = time.perf_counter()
            shown, timings = flight.render_moving(current, full)
            window.use()
            with query:
                upscaler.draw(shown.color_texture, width, height)
            ctx.finish()
            wall_ms = (time.perf_counter() - started) * 1e3
            rows.append({"frame": i, "scale": scale, "size": [shown.width, shown.height],
                         "passes_ms": timings, "frame_ms": flight.last_frame_ms,
                         "upscale_ms": query.elapsed / 1e6, "wall_ms": wall_ms, "camera_de": de(nav.eye)})
        ctx.finish()
        started = time.perf_counter()
        refine = full.render(current)
        window.use()
        with query:
            upscaler.draw(full.color_texture, width, height)
        ctx.finish()
        refined = {"passes_ms": refine, "upscale_ms": query.elapsed / 1e6,
                   "wall_ms": (time.perf_counter() - started) * 1e3}
    finally:
        flight.release()
        full.release()
    return refined


def summary(rows, target_ms):
    flying = rows[SETTLE_FRAMES:]
    wall = [r["wall_ms"] for r in flying]
    gpu = [r["frame_ms"] for r in flying if r["frame_ms"] is not None]
    return {"frames": len(flying), "settle_frames_left_out": min(SETTLE_FRAMES, len(rows)),
            "frame_ms_median": percentile(wall, 50), "frame_ms_p95": percentile(wall, 95),
            "frame_ms_max": max(wall, default=math.nan),
            "over_target_fraction": float(np.mean([w > target_ms for w in wall])) if wall else math.nan,
            "reported_gpu_ms_median": percentile(gpu, 50),
            "upscale_ms_median": percentile([r["upscale_ms"] for r in flying], 50),
            "scale_min": min((r["scale"] for r in flying), default=math.nan),
            "scale_median": percentile([r["scale"] for r in flying], 50),
            "scale_max": max((r["scale"] for r in flying), default=math.nan)}


def measure_flight(ctx, m, out: dict, target_ms: float | None = None) -> None:
    """Measurement `m` (app/measure/bench/suites.py): m.frames frames of each of its scenes at its
    size, with the viewer's frame-time target unless `target_ms` says. Fills `out["scenes"]` as it
    goes; a scene cut short gets the summary of the frames it has."""
    from app.gpu.context import describe
    from app.view.flight import DEFAULT_TARGET_MS, Upscaler

    target_ms = DEFAULT_TARGET_MS if target_ms is None else target_ms
    width, height = m.size
    previous = ctx.fbo or ctx.detect_framebuffer(0)
    window = ctx.framebuffer([ctx.texture((width, height), 4)])   # a window's back buffer: RGBA8
    upscaler = Upscaler(ctx)
    out.setdefault("device", describe(ctx))
    out.update(width=width, height=height, target_ms=target_ms, frame_s=FRAME_S,
               turn_deg_per_s=math.degrees(TURN_RATE), scenes={})
    progress = Steps(len(m.scenes), m.name)
    try:
        for name in m.scenes:
            rows = []
            entry = out["scenes"][name] = {"frames": rows}
            try:
                entry["refined"] = fly(ctx, window, upscaler, load_scene(name), target_ms, m.frames, rows)
            finally:
                entry["summary"] = summary(rows, target_ms)
            progress.step(f"{name}: {fnum(entry['summary']['frame_ms_median'], '.2f')} ms median")
    finally:
        previous.use()                 # the caller's framebuffer bound again, before ours goes
        upscaler.release()
        for t in window.color_attachments:
            t.release()
        window.release()
        progress.close()


def flight_markdown(out: dict) -> str:
    lines = [f"{out.get('device')}, {out.get('width')} x {out.get('height')}, target {out.get('target_ms', 0):g} ms; "
             f"the first {SETTLE_FRAMES} frames of each flight (the scale settling) are left out of the summary", "",
             "| scene | frames | frame ms median / p95 / max (render + upscale to glFinish) | over target "
             "| reported GPU ms median | upscale ms | scale min / median / max | refined at full size: wall ms |",
             "|---|---|---|---|---|---|---|---|"]
    for name, entry in out.get("scenes", {}).items():
        s, refined = entry["summary"], entry.get("refined") or {}
        lines.append(f"| {name} | {s['frames']} | {s['frame_ms_median']:.2f} / {s['frame_ms_p95']:.2f} / "
                     f"{s['frame_ms_max']:.2f} | {100 * s['over_target_fraction']:.1f} % | "
                     f"{s['reported_gpu_ms_median']:.2f} | {s['upscale_ms_median']:.3f} | {s['scale_min']:.3f} / "
                     f"{s['scale_median']:.3f} / {s['scale_max']:.3f} | {fnum(refined.get('wall_ms'), '.1f', '-')} |")
    return "\n".join(lines)
