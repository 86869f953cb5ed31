"""Issue 10's and 13's targets against one GPU call's results (bench/run_gpu_session3.sh): each
target, what was measured, and how far from it. Usage: python bench/targets.py RESULTS_DIR > targets.md

Reads table-960.json (both pass types, one or both DEs, the ceiling), shadow-rays-960.json,
table-4k.json, shadow-rays-diff.md, front-float-960.json, front-double-960.json, the zoom-4k-*.json
files and zoom-960-shadows.json; a missing file or row leaves its lines out. Rows are found by their
fields (method, passes, DE, shadow rays), whatever tags their labels carry. Times are GPU timer queries (medians);
a row without a trusted GPU time is left out rather than compared on another clock."""

from __future__ import annotations

import json
import re
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from app.analysis.bench.table import ceiling_key  # noqa: E402

SCENES = ("front", "broccolis", "cave", "back")
WORDS = {"riding": "riding", "bundles": "bundled", "relaxed": "over-relaxed"}


def load(folder: Path, name: str) -> dict | None:
    path = folder / name
    return json.loads(path.read_text()) if path.exists() else None


def gpu_ms(row: dict) -> float | None:
    t = row.get("total_ms") or {}
    return t.get("median") if t.get("n") else None


def rows(result: dict | None, **match) -> list[dict]:
    if result is None:
        return []
    return [r for r in result["configurations"] if all(r.get(k) == v for k, v in match.items())]


def method_of(row: dict) -> str:
    return row["method"].split("/")[0]


def find(result: dict | None, method: str, **match) -> dict | None:
    """The row of `method` (its label before any /BUILD tags) whose fields equal `match`; a row
    written before the shadow_rays field existed takes it from its label's tags, else plain."""
    for r in (result or {}).get("configurations", []):
        tagged = next((t for t in r["method"].split("/")[1:] if t in WORDS or t == "plain"), "plain")
        fields = {"shadow_rays": tagged, **r}
        if method_of(r) == method and all(fields.get(k) == v for k, v in match.items()):
            return r
    return None


def span(values: list[float], spec=".2f", suffix="") -> str:
    values = [v for v in values if v is not None]
    if not values:
        return "-"
    lo, hi = min(values), max(values)
    return f"{lo:{spec}}{suffix}" if lo == hi else f"{lo:{spec}}-{hi:{spec}}{suffix}"


def header(result: dict | None) -> str:
    if result is None:
        return ""
    gpu = result.get("gpu")
    return f"{gpu['renderer']} ({gpu['version']})" if isinstance(gpu, dict) else str(gpu)


def ceiling_of(row: dict, *results: dict | None, precision: str | None = None) -> float | None:
    """The most iterations per second of the probe for the row's DE build (its DE kind in its
    precision, or in `precision`), from the first of `results` that measured it; None where none did."""
    key = ceiling_key(row.get("de", "auto"), precision or row.get("precision", "float"))
    for result in results:
        probe = ((result or {}).get("ceiling") or {}).get(key) or {}
        if probe.get("ceiling_iterations"):
            return probe["ceiling_iterations"]
    return None


def at_ceiling(row: dict, budget_ms: float, ceiling: float | None) -> str:
    """The frame's iterations of the fractal's map at the probe's `ceiling` (iterations/s): the fastest
    this frame's work can run (no pass iterates faster than the probe), per pass, and how much of the
    ceiling the frame reached as measured; against the target's budget, whether the target needs
    fewer iterations."""
    its = row.get("iterations_per_pixel") or {}
    if not ceiling or not its.get("total") or not gpu_ms(row):
        return "-"
    floor = lambda n: 1e3 * n * row["pixels"] / ceiling   # noqa: E731  (ms)
    passes = " / ".join(f"{p} {floor(n):.2f}" for p, n in its.items() if p != "total")
    total = floor(its["total"])
    verdict = (f"out of reach with these iterations: {total / budget_ms:.1f}x the budget even at the ceiling"
               if total > budget_ms else f"needs {100 * total / budget_ms:.0f} % of the ceiling")
    return (f"{total:.2f} ms ({passes}); measured at {100 * total / gpu_ms(row):.0f} % of the ceiling; {verdict}")


def issue10(folder: Path) -> list[str]:
    t960, t4k, rays = load(folder, "table-960.json"), load(folder, "table-4k.json"), load(folder, "shadow-rays-960.json")
    out = ["### Issue 10", "", "| target | measured | met? |", "|---|---|---|"]
    floors = []
    # 4K with shadows, the default method (accel3, compute passes, trig-free DE, plain shadow rays)
    for scene in SCENES:
        r = find(t4k, "accel3", scene=scene, shadow_rays="plain")
        ms = gpu_ms(r) if r else None
        if ms:
            fps = 1000.0 / ms
            out.append(f"| 3840 x 2160 with shadows >= 500 fps, {scene} | {fps:.0f} fps ({ms:.3f} ms) | "
                       f"{'yes' if fps >= 500 else f'no: {500 / fps:.2f}x too slow'} |")
            if fps < 500:
                floors.append((f"3840 x 2160 with shadows, {scene}, accel3 (budget 2 ms)",
                               at_ceiling(r, 2.0, ceiling_of(r, t4k, t960))))
    for kind, words in (("bundles", "shadow bundles"), ("relaxed", "over-relaxed shadow rays")):
        for scene in SCENES:
            r = find(t4k, "accel3", scene=scene, shadow_rays=kind)
            if r and gpu_ms(r):
                fps = 1000.0 / gpu_ms(r)
                out.append(f"| ... with {words}, {scene} | {fps:.0f} fps | {'yes' if fps >= 500 else 'no'} |")
                if fps < 500:
                    floors.append((f"... with {words}, {scene}", at_ceiling(r, 2.0, ceiling_of(r, t4k, t960))))
    # accel against classic at 960, per pass type, with and without shadows
    for passes in ("compute", "fragment"):
        for shadows, goal in ((False, 2.5), (True, 2.0)):
            ratios, de_ratios = [], []
            for scene in SCENES:
                c = find(t960, "classic", scene=scene, shadows=shadows, passes=passes, de="auto")
                a = find(t960, "accel3", scene=scene, shadows=shadows, passes=passes, de="auto")
                if c and a and gpu_ms(c) and gpu_ms(a):
                    ratios.append(gpu_ms(c) / gpu_ms(a))
                if c and a:
                    de_ratios.append(a["de_per_pixel"]["total"] / c["de_per_pixel"]["total"])
            if ratios:
                out.append(f"| 960 x 960 {passes}, shadows {'on' if shadows else 'off'}: accel3 >= {goal}x classic | "
                           f"{span(ratios, '.2f', 'x')} ({len(ratios)} of {len(SCENES)} scenes) | {'yes' if min(ratios) >= goal else 'no'} |")
            if de_ratios:
                cap = 0.5 if shadows else 0.4
                out.append(f"| 960 x 960 {passes}, shadows {'on' if shadows else 'off'}: DE/px accel3 <= {cap}x classic | "
                           f"{span(de_ratios, '.2f', 'x')} | {'yes' if max(de_ratios) <= cap else 'no'} |")
    # shadow rays accelerated: DE/px against classic with plain shadow rays
    for kind in ("riding", "bundles", "relaxed"):
        de_ratios, speed = [], []
        for scene in SCENES:
            c = find(rays, "classic", scene=scene, shadow_rays="plain")
            a = find(rays, "accel3", scene=scene, shadow_rays=kind)
            p = find(rays, "accel3", scene=scene, shadow_rays="plain")
            if c and a:
                de_ratios.append(a["de_per_pixel"]["total"] / c["de_per_pixel"]["total"])
            if p and a and gpu_ms(p) and gpu_ms(a):
                speed.append(gpu_ms(p) / gpu_ms(a))
        if de_ratios:
            out.append(f"| 960 x 960 shadows on, {WORDS[kind]} shadow rays: DE/px accel3 <= 0.5x classic | {span(de_ratios, '.2f', 'x')}"
                       f" (frame {span(speed, '.2f', 'x')} as fast as plain shadow rays) | "
                       f"{'yes' if max(de_ratios) <= 0.5 else 'no'} |")
    # the ceiling
    for passes in ("compute", "fragment"):
        fr = [r["ceiling_fraction"]["ceiling"] for r in rows(t960, passes=passes, de="auto")
              if (r.get("ceiling_fraction") or {}).get("ceiling") is not None]
        if fr:
            out.append(f"| iterations/s inside a frame >= 50 % of the ceiling, {passes} passes | "
                       f"{span([100 * f for f in fr], '.0f', ' %')} | {'yes' if min(fr) >= 0.5 else 'no'} |")
    # the image against the thesis' path (classic, fragment passes, trig DE)
    for method in ("classic", "accel3"):
        errs = [r["error_vs_thesis_path"] for r in rows(t960, passes="compute", de="auto")
                if method_of(r) == method and r.get("error_vs_thesis_path")]
        if errs:
            mask = max(e["hit_mask_disagreement_pct"] for e in errs)
            flips = [e["flip"] for e in errs if e.get("flip") is not None]
            out.append(f"| {method}, compute, trig-free against the thesis' path: masks agree >= 99.9 %, FLIP <= 0.005 | "
                       f"masks differ on <= {mask:.3f} %, FLIP {span(flips, '.4f')} | "
                       f"{'yes' if mask <= 0.1 and flips and max(flips) <= 0.005 else 'no'} |")
    out += floors_table("Missed frame rates at the ceiling (the frame's iterations at the probe's best rate, "
                        "ms: total (per pass)):", floors)
    diff = folder / "shadow-rays-diff.md"
    if diff.exists():
        for kind in ("riding", "bundles", "relaxed"):
            pct = [float(m.group(1)) for m in re.finditer(rf", {kind}: .*\(([0-9.]+) % of lit pixels changed\)", diff.read_text())]
            if pct:
                out.append(f"| {WORDS[kind]} shadow rays change <= 0.1 % of lit pixels (light 0's shadow) | {span(pct, '.3f', ' %')} | "
                           f"{'yes' if max(pct) <= 0.1 else 'no'} |")
    return out


def issue13(folder: Path) -> list[str]:
    out = ["", "### Issue 13", "", "| target | measured | met? |", "|---|---|---|"]
    f, d = load(folder, "front-float-960.json"), load(folder, "front-double-960.json")
    for method in ("classic", "accel3"):
        a, b = find(f, method), find(d, method)
        if a and b and gpu_ms(a) and gpu_ms(b):
            x = gpu_ms(b) / gpu_ms(a)
            out.append(f"| front, 960 x 960 with shadows, {method}: double <= 4x float | {x:.2f}x "
                       f"({gpu_ms(a):.3f} -> {gpu_ms(b):.3f} ms) | {'yes' if x <= 4 else 'no'} |")
    floors = []
    t960 = load(folder, "table-960.json")
    for name, label in (("zoom-4k-noshadows.json", "3840 x 2160, no shadows"), ("zoom-4k-shadows.json", "3840 x 2160, shadows"),
                        ("zoom-960-shadows.json", "960 x 960, shadows")):
        result = load(folder, name)
        for r in rows(result):
            ms = gpu_ms(r)
            if ms:
                fps = 1000.0 / ms
                out.append(f"| {r['scene']} ({r['precision']}), {label}, {r['method']}: >= 60 fps | "
                           f"{fps:.1f} fps ({ms:.1f} ms; DE/px {r['de_per_pixel']['total']:.1f}) | "
                           f"{'yes' if fps >= 60 else f'no: {60 / fps:.1f}x too slow'} |")
                if fps < 60:
                    # a double row without its own ceiling: float's, an upper bound on double's rate
                    # (no GPU iterates faster in double), so the time is a lower bound
                    own = ceiling_of(r, result, t960)
                    text = at_ceiling(r, 1000.0 / 60, own or ceiling_of(r, result, t960, precision="float"))
                    floors.append((f"{r['scene']}, {label}, {r['method']} (budget 16.7 ms)",
                                   text if own or text == "-" else text + " (float's ceiling: a lower bound)"))
    return out + floors_table("Missed frame rates at the ceiling of the row's DE build (ms: total (per pass)):",
                              floors)


def floors_table(title: str, floors: list[tuple[str, str]]) -> list[str]:
    """Markdown lines of the missed frame rates at the ceiling, none where nothing was missed."""
    if not floors:
        return []
    return ["", title, "", "| frame | at the ceiling |", "|---|---|", *(f"| {what} | {text} |" for what, text in floors)]


def main() -> int:
    if len(sys.argv) != 2:
        sys.stderr.write("usage: python bench/targets.py RESULTS_DIR\n")
        return 2
    folder = Path(sys.argv[1])
    if not folder.is_dir():
        sys.stderr.write(f"bench/targets.py: no folder {folder}\n")
        return 2
    first = next((load(folder, n) for n in ("table-960.json", "table-4k.json") if (folder / n).exists()), None)
    print(f"Targets on {header(first) or 'an unknown GPU'} (`bench/targets.py`, GPU timer queries, medians):\n")
    print("\n".join(issue10(folder) + issue13(folder)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
