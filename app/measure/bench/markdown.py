"""bench's markdown: the table mode's time, error and skip tables and the sweep's Pareto table."""

from __future__ import annotations

import math

from app.measure.bench.notes import CLOCKS_NOTE, IDLE_NOTE
from app.model import shading


def fnum(x, fmt: str = ".3f", none: str = "n/a") -> str:
    if x is None:
        return none
    if isinstance(x, float) and math.isinf(x):
        return "inf"
    return format(x, fmt)


def _ratio(pct) -> str:
    """A speed-up percentage 100 (a / b - 1) as the ratio a / b."""
    return "-" if pct is None else f"{1.0 + pct / 100.0:.2f}x"


def _gpu(spread_ms: dict, fmt: str = ".3f") -> str:
    """A GPU timer reading, or "-" where there is no trusted one."""
    return fnum(spread_ms["median"], fmt, "-") if spread_ms and spread_ms.get("n") else "-"


def shading_note(cfg: list[dict]) -> str:
    """The error table's note: issue 12's target and the shading settings of its rows."""
    return (shading.TARGET_NOTE + f" AO: {', '.join(sorted({c.get('ao', '-') for c in cfg}))}; exhausted "
            f"rays: {', '.join(sorted({c.get('exhausted', '-') for c in cfg}))}; refined hits: "
            f"{', '.join(sorted({'on' if c.get('refine_hits') else 'off' for c in cfg}))} (app/model/shading.py).")


def _giga(x):
    return None if x is None else x / 1e9


def ceiling_markdown(ceiling: dict) -> str:
    """The probe's rates per DE kind, and which point set is the ceiling of the last column."""
    parts = []
    for de, probe in ceiling.items():
        rates = ", ".join(f"{k} {fnum(_giga(probe[k + '_iterations']), '.1f', '-')} G "
                          f"({fnum(_giga(probe[k]), '.1f', '-')} G DE/s, "
                          f"{probe[k + '_iterations_per_evaluation']:.2f} per evaluation"
                          + (f", SM clock {probe[k + '_sm_clock_mhz']:.0f} of {probe['sm_clock_max_mhz']:.0f} MHz"
                             if probe.get(k + "_sm_clock_mhz") and probe.get("sm_clock_max_mhz") else "") + ")"
                          for k in ("saturated", "coherent", "divergent") if k in probe)
        parts.append(f"DE {de}: {rates}; ceiling: {probe.get('ceiling_kind') or '-'}")
    return ("Ceiling (`app/measure/ceiling.py`; GPU timer queries, `-` where the driver's are not trusted), "
            "iterations of the fractal's map per second: " + "; ".join(parts)
            + ". `iterations/s of ceiling` is each frame's iterations per second over the ceiling's.")


def _scene(row: dict, looks: bool) -> str:
    """A row's scene, with its look where a table runs more than one."""
    return f"{row['scene']} ({row.get('look', 'thesis')})" if looks else row["scene"]


#: the passes a frame may run, in the order they run (app/gpu/pass_programs.py pass_builds)
PASS_ORDER = ("pass1", "pass2", "bundle", "groups", "pass3")


def table_markdown(result: dict) -> str:
    cfg = result["configurations"]
    looks = len({c.get("look") for c in cfg + result.get("skips", [])}) > 1
    # pass1 to pass3 always; the shadow bundles' and groups' passes where a row ran them
    passes = [k for k in PASS_ORDER if k in ("pass1", "pass2", "pass3") or any(k in c["passes_ms"] for c in cfg)]
    lines = ["### Time", "",
             "| scene | shadows | method | GPU ms/frame | GPU IQR | GPU min..max | wall ms/frame | "
             + "".join(f"{k} GPU ms | " for k in passes)
             + "fps (wall) | speed-up vs classic, GPU | speed-up vs classic, wall "
             "| vs thesis path | DE/px | iterations/s of ceiling |", "|---" * (13 + len(passes)) + "|"]
    for c in cfg:
        g, w, p = c["total_ms"], c["wall_ms"], c["passes_ms"]
        trusted = bool(g.get("n"))
        lines.append(
            f"| {_scene(c, looks)} | {'yes' if c['shadows'] else 'no'} | {c['method']} | {_gpu(g)} | "
            + (f"{fnum(g['q1'])}..{fnum(g['q3'])} | {fnum(g['min'])}..{fnum(g['max'])}" if trusted else "- | -")
            + f" | {fnum(w['median'])} | "
            + " | ".join(_gpu(p.get(k)) for k in passes)
            + f" | {fnum(1000.0 / w['median'] if w['median'] else None, '.1f', '-')} | "
              f"{_pct(c.get('speedup_vs_classic_gpu_pct'), c['method'] == 'classic')} | "
              f"{_pct(c.get('speedup_vs_classic_wall_pct'), c['method'] == 'classic')} | "
              f"{_ratio(c.get('speedup_vs_thesis_path_pct'))} | {fnum(c['de_per_pixel']['total'], '.1f')} | "
              f"{fnum((c.get('ceiling_fraction') or {}).get('ceiling'), '.0%', '-')} |")
    lines += ["", CLOCKS_NOTE]
    if result.get("ceiling"):
        lines += ["", ceiling_markdown(result["ceiling"])]
    lines += ["", "### Error", "",
              "| scene | shadows | method | mask % | depth med | depth p99 | FLIP | FLIP (no AO) | PSNR dB "
              "| vs classic: mask % | FLIP | PSNR dB | target |", "|---" * 13 + "|"]
    for c in cfg:
        e, v = c["error_vs_reference"], c.get("error_vs_classic") or {}
        lines.append(
            f"| {_scene(c, looks)} | {'yes' if c['shadows'] else 'no'} | {c['method']} | "
            f"{fnum(e['hit_mask_disagreement_pct'], '.2f')} | {fnum(e['depth_rel_error_median'], '.1e')} | "
            f"{fnum(e['depth_rel_error_p99'], '.1e')} | {fnum(e['flip'], '.4f')} | {fnum(e.get('flip_lighting'), '.4f')} | "
            f"{fnum(e['psnr_db'], '.1f')} | {fnum(v.get('hit_mask_disagreement_pct'), '.2f', '-')} | "
            f"{fnum(v.get('flip'), '.4f', '-')} | {fnum(v.get('psnr_db'), '.1f', '-')} | "
            f"{ {True: 'met', False: 'missed', None: '-'}[c.get('meets_target_vs_classic')]} |")
    lines += ["", shading_note(cfg)]
    if result.get("skips"):
        lines += ["", "### Skips (shadows on; the shipping build with the skip, and without it)", "",
                  "| scene | skip | method | GPU ms with | GPU ms without | saved, GPU | wall ms with | wall ms without "
                  "| saved, wall | DE/px with | DE/px without | same image |",
                  "|---|---|---|---|---|---|---|---|---|---|---|---|"]
        for s in result["skips"]:
            lines.append(
                f"| {_scene(s, looks)} | {s['what']} | {s['method']} | {_gpu(s['with_gpu_ms'])} | "
                f"{_gpu(s['without_gpu_ms'])} | {_pct(s['saved_gpu_pct'])} | {fnum(s['with_wall_ms']['median'])} | "
                f"{fnum(s['without_wall_ms']['median'])} | {_pct(s['saved_wall_pct'])} | "
                f"{fnum(s['with_de_per_pixel']['total'], '.1f')} | {fnum(s['without_de_per_pixel']['total'], '.1f')} | "
                f"{'yes' if s['same_image'] else fnum(s['pixels_differing_pct'], '.2g') + '% of pixels differ'} |")
        lines += ["", f"Also: {IDLE_NOTE}."]
    return "\n".join(lines)


def _pct(x, blank: bool = False) -> str:
    """A signed percentage, "-" where there is none (or for classic against itself)."""
    return "-" if blank or x is None else f"{x:+.1f}%"


def sweep_markdown(points: list[dict], error: str, cost: str, verdict: dict) -> str:
    clock = next((p["ms_source"] for p in points), "gpu")
    axis = ("GPU ms" if clock == "gpu" else "wall ms") if cost == "time" else "DE/px"
    lines = [f"| Pareto | method | alpha | steps | iterations | GPU ms | wall ms | DE/px | {error} |",
             "|---|---|---|---|---|---|---|---|---|"]
    for p in sorted(points, key=lambda p: (p["cost"] if p["cost"] is not None else math.inf)):
        lines.append(f"| {'*' if p['pareto'] else ''} | {p['method']} | {p['alpha']:g} | {p['steps']} | "
                     f"{p['iterations']} | {fnum(p['gpu_ms'], '.3f', '-')} | {fnum(p['wall_ms'], '.3f', '-')} | "
                     f"{fnum(p['de_per_pixel'], '.1f')} | {fnum(p['error_display'], '.4g')} |")
    lines += ["", f"`*`: Pareto-optimal in ({axis}, {error}), both means over the scenes"
                  + (" (wall time for every point: the GPU timer was not trusted for all of them)"
                     if cost == "time" and clock == "wall" else "")
                  + f". {verdict['text'][0].upper()}{verdict['text'][1:]}.", "", CLOCKS_NOTE]
    return "\n".join(lines)
