"""DE evaluations and iterations of the fractal's map per pixel, per pass: a count of work, the same on
any GPU (so llvmpipe measures it), from the counting build (COUNT_DE_EVALUATIONS).

Per scene, look, method and shadow-ray kind, shadows off and on; a row with shadows on also gets
`shadow_de_per_pixel`, its DE evaluations per pixel less those of the same configuration without
shadows (what the shadow rays cost, whatever pass marches them), and `shadow_de_vs_plain`, that
cost over the plain shadow rays' in the same method and look. A frame's iterations at a GPU's
ceiling (the probe's iterations per second, app/measure/ceiling.py) are the fastest it could run.
"""

from __future__ import annotations

import dataclasses

from app.measure.bench.markdown import fnum
from app.measure.bench.measure import de_per_pixel
from app.measure.bench.methods import configure, look_label, parse_methods, with_looks
from app.model.shading import SHADOW_RAY_KINDS
from app.gpu.renderer import Renderer
from app.model.params import load_scene
from app.progress import Steps


def measure_counts(ctx, m, out: dict) -> None:
    """Measurement `m` (app/measure/bench/suites.py): its scenes x looks x shadows x methods x
    shadow-ray kinds (with shadows off only the first kind: without shadows they are one build) at
    its size. Fills `out["rows"]` as it goes."""
    from app.gpu.context import describe

    width, height = m.size
    methods = parse_methods(",".join(m.methods))
    shadow_modes = {"both": (False, True), "on": (True,), "off": (False,)}[m.shadows]
    scenes = with_looks([load_scene(n) for n in m.scenes], list(m.looks) if m.looks else None)
    renderer = Renderer(ctx, width, height, count_de_evaluations=True)
    runs = [(s, shadows, method, kind) for s in scenes for shadows in shadow_modes for method in methods
            for kind in (SHADOW_RAY_KINDS if shadows else SHADOW_RAY_KINDS[:1])]
    progress = Steps(len(runs), m.name)
    rows = []
    out.setdefault("device", describe(ctx))
    out.update(size=[width, height], rows=rows)
    try:
        for base, shadows, method, kind in runs:
            scene = dataclasses.replace(configure(base, method, shadows, width, height), shadow_rays=kind)
            renderer.render(scene)
            frame = renderer.read()
            rows.append({"scene": scene.name, "look": look_label(scene), "shadows": shadows,
                         "method": method.label, "shadow_rays": kind, "pixels": width * height,
                         "de_per_pixel": de_per_pixel(frame.de_evaluations, width, height),
                         "iterations_per_pixel": de_per_pixel(frame.de_iterations, width, height),
                         "hit_pct": 100.0 * float(frame.hit.mean())})
            progress.step(f"{scene.name} shadows {'on' if shadows else 'off'} {method.label} {kind}")
    finally:
        renderer.release()
        progress.close()
        add_shadow_costs(rows)


def add_shadow_costs(rows: list[dict]) -> None:
    """Each shadows-on row's shadow DE evaluations per pixel (its total less the shadows-off row's of
    the same scene, look and method) and their ratio to the plain shadow rays' of the same."""
    def key(r):
        return r["scene"], r["look"], r["method"]
    off = {key(r): r for r in rows if not r["shadows"]}
    for r in rows:
        if r["shadows"] and key(r) in off:
            r["shadow_de_per_pixel"] = r["de_per_pixel"]["total"] - off[key(r)]["de_per_pixel"]["total"]
    plain = {key(r): r for r in rows if r["shadows"] and r["shadow_rays"] == "plain" and "shadow_de_per_pixel" in r}
    for r in rows:
        base = plain.get(key(r))
        if "shadow_de_per_pixel" in r and base is not None and base["shadow_de_per_pixel"] > 0:
            r["shadow_de_vs_plain"] = r["shadow_de_per_pixel"] / base["shadow_de_per_pixel"]


def counts_markdown(out: dict) -> str:
    rows = out.get("rows", [])
    passes = sorted({p for r in rows for p in r["de_per_pixel"] if p != "total"})
    lines = [f"DE evaluations and iterations per pixel, per pass, {' x '.join(map(str, out.get('size', [])))}, "
             f"{out.get('device')} (counts: the same on any GPU)", "",
             "| scene | look | shadows | method | shadow rays | DE/px | " + " | ".join(f"{p} DE/px" for p in passes)
             + " | iterations/px | shadow DE/px | vs plain |",
             "|---" * (9 + len(passes)) + "|"]
    for r in rows:
        de = r["de_per_pixel"]
        lines.append(f"| {r['scene']} | {r['look']} | {'on' if r['shadows'] else 'off'} | {r['method']} | "
                     f"{r['shadow_rays']} | {de['total']:.2f} | "
                     + " | ".join(fnum(de.get(p), ".2f", "-") for p in passes)
                     + f" | {r['iterations_per_pixel']['total']:.1f} | "
                     + f"{fnum(r.get('shadow_de_per_pixel'), '.2f', '-')} | "
                       f"{fnum(r.get('shadow_de_vs_plain'), '.2f', '-')} |")
    return "\n".join(lines)
