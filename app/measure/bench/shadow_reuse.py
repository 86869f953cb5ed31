"""How far certified reuse of light 1's shadow visibility can go (issue 26: shadow DE evaluations per
frame in a flight with the light fixed): the floor of app/reference/shadow_reuse.py per view and per
frame size, counted in float64 on the CPU from the hit points of a small GPU render (a count: the
same on any GPU, so llvmpipe measures it).

Per scene and method, the render (the measurement's size and look, shadows on, counting build)
gives the hit points that pass 3 shades (a view ray out of steps gets no shadow ray where the AO is
the steps' term). They sample the view; each frame size in `footprints` (the sample's own size
first) then sets the pixel angle: the shading normals (app/reference/shadow.py) and the footprint
t x pixel angle are that size's, and the renderer's shadow rays from the lit-facing points are
marched at that size. A row gives the plain rays' evaluations per lit-facing pixel, the share of
them at s < 0.03, the floor at delta = k x footprint for k in K (with the look's soft shadows, its
penumbra term known to 1/255 of the light; the hard shadow's floor beside it), and the floor at a
measured delta:
the rays of the same view sampled half a pixel (of that size) off in x and y, the four around each
pixel, the previous frame of a flight at the worst subpixel offset; delta is the distance from p's
ray to the nearest of their rays (origins apart plus s times the directions apart). At the sample's
own size the row also has the renderer's own count of shadow DE per pixel (shadows on less off)
beside the model's: the model counts what the renderer marches.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from app.gpu.pass_programs import shadow_step_factor
from app.gpu.precision_choice import choose_precision
from app.gpu.renderer import Renderer
from app.measure.bench.markdown import fnum
from app.measure.bench.measure import de_per_pixel
from app.measure.bench.methods import configure, look_label, parse_methods, with_looks
from app.model import camera as cam
from app.model.params import load_scene
from app.progress import Steps
from app.reference.shadow import shading_normals
from app.reference.shadow_reuse import near_field_share, renderer_shadow_rays, reuse_floor, shadow_steps

#: delta in pixel footprints: in a flight the previous frame's hit points lie about a footprint apart,
#: the nearest within 0.5-0.7 of one
K = (0.25, 0.5, 1.0)
#: the subpixel offsets (in pixels of the frame size) of the neighbouring rays of the measured delta
NEIGHBOURS = ((0.5, 0.5), (-0.5, 0.5), (0.5, -0.5), (-0.5, -0.5))


def size_label(size) -> str:
    return f"{size[0]}x{size[1]}"


def measure_shadow_reuse(ctx, m, out: dict) -> None:
    """Measurement `m` (app/measure/bench/suites.py): its scenes x looks x methods, sampled at m.size,
    at each of its frame sizes m.footprints. Fills `out["rows"]` as it goes."""
    from app.gpu.context import describe

    width, height = m.size
    sizes = [tuple(m.size)] + [tuple(s) for s in m.footprints if tuple(s) != tuple(m.size)]
    scenes = with_looks([load_scene(n) for n in m.scenes], list(m.looks) if m.looks else None)
    methods = parse_methods(",".join(m.methods))
    rows = []
    out.setdefault("device", describe(ctx))
    out.update(size=[width, height], footprints=[size_label(s) for s in sizes], k=list(K), rows=rows)
    renderer = Renderer(ctx, width, height, count_de_evaluations=True)
    progress = Steps(len(scenes) * len(methods) * len(sizes), m.name)
    try:
        for base in scenes:
            for method in methods:
                # plain shadow rays: the model's (app/reference/shadow_reuse.py)
                scene = dataclasses.replace(configure(base, method, True, width, height), shadow_rays="plain")
                dark = configure(base, method, False, width, height)
                renderer.render(dark)
                without = renderer.read()
                renderer.render(scene)
                frame = renderer.read()
                gpu = (de_per_pixel(frame.de_evaluations, width, height)["total"]
                       - de_per_pixel(without.de_evaluations, width, height)["total"])
                shaded = _shaded(scene, frame)
                for size in sizes:
                    row = _row(renderer, dark, frame, shaded, size)
                    row.update(scene=scene.name, look=look_label(scene), method=method.label,
                               sample=[width, height], pixels=width * height)
                    if size == sizes[0]:
                        row["gpu_shadow_de_per_pixel"] = gpu
                    rows.append(row)
                    progress.step(f"{scene.name} {method.label} footprint of {size_label(size)}")
    finally:
        renderer.release()
        progress.close()


def _shaded(scene, frame) -> np.ndarray:
    """The pixels pass 3 shades: hits, less the view rays out of steps where the AO is the steps'
    term (shaders/ao_steps.glsl: AO 0, no normal and no shadow)."""
    shaded = frame.hit
    if scene.ao == "steps":
        shaded = shaded & (frame.steps < scene.params.steps)
    return shaded


def _hit_points(scene, frame, jitter=(0.0, 0.0)) -> tuple[np.ndarray, np.ndarray]:
    """(points (H, W, 3), depth (H, W)) of a frame rendered with `jitter`; inf depth on a miss."""
    c = scene.camera
    j, i = np.mgrid[0:scene.height, 0:scene.width].astype(np.float64)
    dirs = cam.pixel_directions(c.eye, c.target, c.up, c.fov, scene.width, scene.height, i + jitter[0], j + jitter[1])
    depth = frame.depth.astype(np.float64)
    with np.errstate(invalid="ignore"):
        return np.asarray(c.eye, np.float64) + depth[..., None] * dirs, depth


def _rays(scene, points, depth, pixel_angle):
    """Lit-facing mask and (origins, dirs, ends) of the renderer's shadow rays from hit points (N, 3)."""
    p = scene.params
    light = np.asarray(scene.lights[0].position, np.float64)
    normals = shading_normals(points, depth, pixel_angle, p.power, p.iterations)
    facing = (normals * (light - points)).sum(-1) > 0.0
    rays = renderer_shadow_rays(points, normals, depth, light, p.alpha, p.power, p.shadow_alpha)
    return facing, rays


def _row(renderer, dark, frame, shaded, size) -> dict:
    scene, p = dark, dark.params
    precision = choose_precision(scene, "auto")
    if precision != "float":
        raise ValueError(f"{scene.name}: the model marches float builds' plain shadow rays; this view renders "
                         f"in {precision}")
    pixel_angle = cam.pixel_angle(scene.camera.fov, size[1])
    points, depth = _hit_points(scene, frame)
    points, depth = points[shaded], depth[shaded]
    facing, (origins, dirs, ends) = _rays(scene, points, depth, pixel_angle)
    origins, dirs, ends, t = origins[facing], dirs[facing], ends[facing], depth[facing]
    steps = shadow_steps(origins, dirs, ends, p.power, p.iterations, p.shadow_alpha,
                         shadow_step_factor(precision) * p.steps)
    footprint = t * pixel_angle
    look = scene.look
    penumbra_k = look.penumbra if look is not None and look.soft_shadows else None
    offset, turn = _nearest_neighbour(renderer, dark, shaded, facing, origins, dirs, size, pixel_angle)
    evaluations = int(steps.evaluations.sum())
    lit_facing = len(origins)
    return {"footprint": size_label(size), "footprint_size": list(size), "pixel_angle": pixel_angle,
            "shaded": int(shaded.sum()), "lit_facing": lit_facing,
            "blocked_pct": 100.0 * float(steps.blocked.mean()) if lit_facing else 0.0,
            "undecided_pct": 100.0 * float((~steps.decided).mean()) if lit_facing else 0.0,
            "shadow_evaluations": evaluations,
            "shadow_de_per_lit_facing": evaluations / lit_facing if lit_facing else 0.0,
            "shadow_de_per_pixel": evaluations / (scene.width * scene.height),
            "near_field_share": near_field_share(steps),
            "penumbra_k": penumbra_k,
            "floor": {f"{k:g}": reuse_floor(steps, k * footprint, penumbra_k) for k in K},
            "floor_hard": {f"{k:g}": reuse_floor(steps, k * footprint) for k in K},
            "nearest_origin_footprints": _median(offset / footprint),
            "no_neighbour_pct": 100.0 * float(np.mean(~np.isfinite(offset))) if lit_facing else 0.0,
            "floor_nearest": reuse_floor(steps, np.where(np.isfinite(offset)[:, None],
                                                         offset[:, None] + steps.s * turn[:, None], np.inf),
                                         penumbra_k)}


def _nearest_neighbour(renderer, dark, shaded, facing, origins, dirs, size, pixel_angle):
    """Per lit-facing ray, (|o - o_q|, |L - L_q|) of the nearest (by origin) of the rays of the four
    neighbouring subpixel offsets that are lit-facing shadow rays too; inf where none is."""
    offset = np.full(len(origins), np.inf)
    turn = np.zeros(len(origins))
    scale = dark.height / size[1]            # a pixel of `size` in pixels of the sample
    for dx, dy in NEIGHBOURS:
        jitter = (dx * scale, dy * scale)
        renderer.render(dark, jitter=jitter)
        points, depth = _hit_points(dark, renderer.read(), jitter)
        points, depth = points[shaded][facing], depth[shaded][facing]
        there = np.flatnonzero(np.isfinite(depth))
        q_facing, (q_origins, q_dirs, _) = _rays(dark, points[there], depth[there], pixel_angle)
        apart = np.where(q_facing, np.linalg.norm(q_origins - origins[there], axis=-1), np.inf)
        nearer = apart < offset[there]
        offset[there[nearer]] = apart[nearer]
        turn[there[nearer]] = np.linalg.norm(q_dirs - dirs[there], axis=-1)[nearer]
    return offset, turn


def _median(values) -> float | None:
    values = np.asarray(values)[np.isfinite(values)]
    return float(np.median(values)) if values.size else None


def shadow_reuse_markdown(out: dict) -> str:
    rows = out.get("rows", [])
    ks = [f"{k:g}" for k in out.get("k", K)]
    size = " x ".join(map(str, out.get("size", [])))
    lines = [f"Light 1's plain shadow rays in the float64 model, from the hit points of a {size} render "
             f"({out.get('device')}), at the pixel footprint of each frame size; floor: the least share of their DE "
             "evaluations that a certified reuse of cached rays within delta still pays (blocked rays free), "
             "delta = k x footprint, and delta measured to the nearest ray half a pixel off; with the look's soft "
             "shadows the penumbra term known to 1/255 of the light (docs/rendering/shadows.md, \"What reuse can "
             "save\"); hard: the same rays' floor for a hard shadow", "",
             "| scene | look | method | footprint of | lit-facing px | shadow DE / lit-facing px | s < 0.03 | "
             + " | ".join(f"floor k={k}" for k in ks) + " | hard, k=0.5 | nearest ray (footprints) | floor there |",
             "|---" * (10 + len(ks)) + "|"]
    for r in rows:
        lines.append(f"| {r['scene']} | {r['look']} | {r['method']} | {r['footprint']} | {r['lit_facing']} | "
                     f"{r['shadow_de_per_lit_facing']:.2f} | {100.0 * r['near_field_share']:.1f} % | "
                     + " | ".join(f"{r['floor'][k]:.4f}" for k in ks)
                     + f" | {fnum((r.get('floor_hard') or {}).get('0.5'), '.4f', '-')}"
                     + f" | {fnum(r.get('nearest_origin_footprints'), '.2f', '-')} | {r['floor_nearest']:.4f} |")
    checks = [r for r in rows if "gpu_shadow_de_per_pixel" in r]
    if checks:
        lines += ["", f"The model against the renderer's own count at {size} (shadow DE per pixel, shadows on less off):",
                  "", "| scene | look | method | renderer | model | model / renderer |", "|---|---|---|---|---|---|"]
        for r in checks:
            g, mdl = r["gpu_shadow_de_per_pixel"], r["shadow_de_per_pixel"]
            lines.append(f"| {r['scene']} | {r['look']} | {r['method']} | {g:.2f} | {mdl:.2f} | "
                         f"{fnum(mdl / g if g > 0 else None, '.3f', '-')} |")
    return "\n".join(lines)
