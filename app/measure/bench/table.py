"""Table mode: Table 6.1's scenes x shadows x methods against the reference, the skips of issue 3
timed with and without, and the DE-throughput ceiling the frames are compared with."""

from __future__ import annotations

import dataclasses

import numpy as np

from app.measure.bench.markdown import fnum
from app.measure.bench.measure import Bench, de_per_pixel, speedup, speedup_on
from app.measure.bench.methods import Method, configure, look_label, method_variants, reference_scene
from app.measure.bench.notes import SKIPS
from app.gpu.pass_programs import marches_bundles
from app.model import shading
from app.model.params import ParameterError, Scene


#: the build of the thesis' path (fragment passes, Listing 2.1's trigonometric DE, plain shadow
#: rays): where a table runs it, every other row's speed-up and image are also given against it
THESIS_PATH = ("fragment", "trig", "plain")


def _scene_text(scene: Scene) -> str:
    """The scene's name for the progress line, with its look where that is not the thesis'."""
    look = look_label(scene)
    return scene.name if look == "thesis" else f"{scene.name} ({look})"


def run_table(bench: Bench, scenes: list[Scene], methods: list[Method], shadow_modes: list[bool],
              params: dict, skips: bool, out: dict) -> dict:
    """Fills `out` as it goes, so an interrupted run leaves what it measured there."""
    configs, references, skip_rows = [], [], []
    out.update(configurations=configs, references=references, skips=skip_rows)
    for scene in scenes:
        for shadows in shadow_modes:
            base = configure(scene, methods[0], shadows, bench.width, bench.height, **params)
            ref_scene = reference_scene(base)
            ref = bench.counted_frame(ref_scene)
            references.append({"scene": scene.name, "look": look_label(scene), "shadows": shadows,
                               "params": dataclasses.asdict(ref_scene.params),
                               "de_per_pixel": de_per_pixel(ref.de_evaluations, bench.width, bench.height),
                               "hit_pct": 100.0 * float(ref.hit.mean())})
            bench.progress.step(f"{_scene_text(scene)} shadows {'on' if shadows else 'off'} reference")
            classics = {}   # build -> classic's (frame, scene, row): speed-ups compare within a build
            rows = []
            for m in methods:
                s = configure(scene, m, shadows, bench.width, bench.height, **params)
                result, frame = bench.measure(s, build=m.build)
                row = {"scene": scene.name, "look": look_label(s), "shadows": shadows, "method": m.label,
                       "passes": m.passes, "de": m.de,
                       "shadow_rays": shadow_rays_run(shading.shadow_rays_of(s), result.get("precision", "float")),
                       "ao": s.ao, "exhausted": s.exhausted,
                       "refine_hits": s.refine_hits, "pixels": bench.width * bench.height,
                       "params": dataclasses.asdict(s.params),
                       **result,
                       "error_vs_reference": bench.compare(frame, s, ref, ref_scene)}
                if m.method == "classic":
                    classics[m.build] = (frame, s, row)
                rows.append((row, frame, s, m))
                bench.progress.step(f"{_scene_text(scene)} shadows {'on' if shadows else 'off'} {m.label}: "
                                    f"{fnum(result['ms']['median'])} ms")
            baseline = classics.get(THESIS_PATH)
            for row, frame, s, m in rows:
                if baseline is not None and row is not baseline[2]:
                    row["speedup_vs_thesis_path_pct"] = speedup(baseline[2], row)[0]
                    row["error_vs_thesis_path"] = bench.compare(frame, s, baseline[0], baseline[1],
                                                                flip_kinds=("flip",))
                classic = classics.get(m.build)
                if classic is not None:
                    row["speedup_vs_classic_pct"], row["speedup_source"] = speedup(classic[2], row)
                    row["speedup_vs_classic_gpu_pct"] = speedup_on("gpu", classic[2], row)
                    row["speedup_vs_classic_wall_pct"] = speedup_on("wall", classic[2], row)
                    row["error_vs_classic"] = None if row is classic[2] else \
                        bench.compare(frame, s, classic[0], classic[1], flip_kinds=("flip",))
                    row["meets_target_vs_classic"] = shading.meets_target(row["error_vs_classic"])
                configs.append(row)
            del rows, classics, baseline
        if skips:
            skip_rows += measure_skips(bench, scene, params)
    return out


def ceiling_key(de: str, precision: str = "float") -> str:
    """The ceiling's key for a DE kind and precision: the DE kind in float ("auto"), with the
    precision after it in double ("auto double")."""
    return de if precision == "float" else f"{de} {precision}"


def shadow_rays_run(asked: str, precision: str) -> str:
    """The shadow rays a row's frame marched: bundles in double builds whatever was asked (plain or
    shared: app/gpu/pass_programs.py marches_bundles)."""
    return "bundles" if marches_bundles(precision) else asked


def measure_ceiling(ctx, scene: Scene, params: dict, des: list[str], precisions=("float",), probe=None) -> dict:
    """DE evaluations and iterations per second of the probe (app/measure/ceiling.py de_throughput, or
    `probe` with its signature), per DE kind and precision (`ceiling_key`), at the table's
    parameters; a DE kind that has no build in a precision (the trig DE or a non-integer power in
    double) is left out."""
    from app.measure.ceiling import de_throughput
    probe = probe or de_throughput
    s = dataclasses.replace(scene, params=dataclasses.replace(scene.params, **params))
    out = {}
    for precision in precisions:
        for d in des:
            try:
                out[ceiling_key(d, precision)] = probe(ctx, s, de_kind=d, precision=precision)
            except ParameterError:
                continue
    return out


def add_ceiling_fractions(result: dict) -> None:
    """Each configuration's DE evaluations and iterations of the fractal's map per second inside its
    frame, and the iteration rate as a fraction of each of the probe's point sets for the same DE kind
    and of its ceiling (`ceiling`: the most iterations per second of them). An evaluation's cost is
    its iterations, and a frame's points iterate less per evaluation than the probe's saturated ones:
    DE evaluations per second would compare unlike work."""
    ceiling = result.get("ceiling") or {}
    for c in result.get("configurations", []):
        ms, probe = c["ms"]["median"], ceiling.get(ceiling_key(c.get("de"), c.get("precision", "float")))
        if not ms or not probe or c["ms_source"] != "gpu":
            continue
        seconds = ms / 1e3
        c["de_per_second"] = c["de_per_pixel"]["total"] * c["pixels"] / seconds
        iterations = c.get("iterations_per_pixel", {}).get("total")
        if iterations is None or not probe.get("ceiling_iterations"):
            continue
        c["iterations_per_second"] = iterations * c["pixels"] / seconds
        c["ceiling_fraction"] = {k: c["iterations_per_second"] / probe[k + "_iterations"]
                                 for k in ("divergent", "coherent", "saturated", "ceiling")
                                 if probe.get(k + "_iterations")}      # a set whose timer was not trusted: none


def measure_skips(bench: Bench, scene: Scene, params: dict) -> list[dict]:
    """Each skip, timed with it (the shipping build) and without it (its define), same run."""
    m = next(v for v in method_variants() if v.method == scene.method and v.block == scene.params.block)
    s = configure(scene, m, True, bench.width, bench.height, **params)
    with_skip, with_frame = bench.measure(s)
    rows = []
    for name, what, define in SKIPS:
        without, frame = bench.measure(s, define)
        rows.append({
            "scene": scene.name, "look": look_label(s), "skip": name, "what": what, "define_without": define,
            "method": m.label,
            "shadows": True, "with_ms": with_skip["ms"], "without_ms": without["ms"],
            "ms_source": with_skip["ms_source"] if with_skip["ms_source"] == without["ms_source"] else "mixed",
            "with_passes_ms": with_skip["passes_ms"], "without_passes_ms": without["passes_ms"],
            "with_de_per_pixel": with_skip["de_per_pixel"], "without_de_per_pixel": without["de_per_pixel"],
            "saved_pct": 100.0 * (1.0 - with_skip["ms"]["median"] / without["ms"]["median"])
            if without["ms"]["median"] else None,
            "with_gpu_ms": with_skip["total_ms"], "without_gpu_ms": without["total_ms"],
            "with_wall_ms": with_skip["wall_ms"], "without_wall_ms": without["wall_ms"],
            "saved_gpu_pct": _saved(with_skip["total_ms"], without["total_ms"]),
            "saved_wall_pct": _saved(with_skip["wall_ms"], without["wall_ms"]),
            # every skip leaves the image as it is (tests/gpu/test_skips.py); a difference here is a bug
            "same_image": bool(np.array_equal(frame.color, with_frame.color)),
            "max_colour_difference": float(np.max(np.abs(frame.color - with_frame.color))),
            "pixels_differing_pct": 100.0 * float(np.mean(np.any(frame.color != with_frame.color, axis=-1))),
        })
        bench.progress.step(f"{_scene_text(scene)} skip {name}: {fnum(with_skip['ms']['median'])} ms with, "
                            f"{fnum(without['ms']['median'])} ms without")
    return rows


def _saved(with_ms: dict, without_ms: dict) -> float | None:
    a, b = with_ms["median"], without_ms["median"]
    return 100.0 * (1.0 - a / b) if a is not None and b else None
