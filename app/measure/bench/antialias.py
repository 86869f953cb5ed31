"""Antialiasing error: the mean LDR-FLIP of 1, 4 and 16 samples against a 64-sample render of the
same scene, look and filter (app/gpu/antialias.py), per scene and reconstruction filter. An image's
error, not a time: the same on any GPU."""

from __future__ import annotations

import dataclasses

from app.measure.bench.markdown import fnum
from app.model.look import FILTERS, LOOKS, DEFAULT_LOOK
from app.model.params import load_scene
from app.progress import Steps

COUNTS = (1, 4, 16)
REFERENCE_SAMPLES = 64


def measure_antialias(ctx, m, out: dict) -> None:
    """Measurement `m` (app/measure/bench/suites.py): each of its scenes in its first look (else the
    default look) at its size, with every filter. Fills `out["rows"]` as it goes."""
    from app.measure.metrics import flip
    from app.gpu.antialias import render_image
    from app.gpu.context import describe
    from app.gpu.renderer import Renderer

    width, height = m.size
    base_look = LOOKS[m.looks[0] if m.looks else DEFAULT_LOOK]
    rows = []
    out.setdefault("device", describe(ctx))
    out.update(width=width, height=height, reference_samples=REFERENCE_SAMPLES, rows=rows)
    progress = Steps(len(FILTERS) * len(m.scenes), m.name)
    r = Renderer(ctx, width, height)
    try:
        for filter_name in FILTERS:
            look = dataclasses.replace(base_look, filter=filter_name)
            for name in m.scenes:
                scene = dataclasses.replace(load_scene(name), width=width, height=height, look=look)

                def image(samples):
                    return render_image(r, dataclasses.replace(scene, look=dataclasses.replace(look, samples=samples)))
                ref = image(REFERENCE_SAMPLES)
                errors = {n: flip(image(n).color[..., :3], ref.color[..., :3]) for n in COUNTS}
                rows.append({"scene": name, "filter": filter_name, "flip": errors})
                progress.step(f"{filter_name} {name}: " + " ".join(f"{n}: {e:.4f}" for n, e in errors.items()))
    finally:
        r.release()
        progress.close()


def antialias_markdown(out: dict) -> str:
    columns = " | ".join(f"FLIP, {n} sample{'s' if n > 1 else ''}" for n in COUNTS)
    lines = [f"Mean FLIP against {out.get('reference_samples')} samples, {out.get('width')} x {out.get('height')}, "
             f"{out.get('device')}", "", f"| filter | scene | {columns} |", "|---|---|" + "---|" * len(COUNTS)]
    for row in out.get("rows", []):
        e = row["flip"]
        cells = " | ".join(fnum(e.get(n), ".4f") for n in COUNTS)
        lines.append(f"| {row['filter']} | {row['scene']} | {cells} |")
    return "\n".join(lines)
