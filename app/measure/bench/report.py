"""The end of a bench run: every number into the JSON file (first, so that nothing that fails
later loses a measurement), the markdown on stdout, the sweep's plot."""

from __future__ import annotations

import dataclasses
import sys

from app.measure.bench import plot as plotting
from app.measure.bench.markdown import sweep_markdown, table_markdown
from app.measure.bench.methods import describe_reference, reference_params
from app.measure.bench.notes import IDLE_NOTE
from app.measure.bench.sweep import aggregate_sweep, defaults_verdict
from app.measure.results import gpu_info, write_json
from app.model.params import RenderParams
from app.output.atomic import write_text

NOTES = ["speedup_vs_classic_pct = 100 (classic median ms / median ms - 1), as Table 6.1's 'speed up'",
         "flip/psnr_db compare the displayed images; flip_lighting/psnr_lighting_db divide the "
         "step-count AO (Eq. 5.1, normalised by each render's max steps) out first",
         "de_per_pixel comes from a separate counting build (COUNT_DE_EVALUATIONS), never timed",
         IDLE_NOTE]


def reference_text(args, pl) -> str:
    return (("per scene and shadow setting: " if not args.sweep else "per scene: ")
            + describe_reference(reference_params(RenderParams(**{**dataclasses.asdict(pl.scenes[0].params),
                                                                  **pl.params}),
                                                  **({"alpha": min(pl.alphas), "iterations": max(pl.iterations)}
                                                     if args.sweep else {}))))


def finish(args, pl, ctx, result: dict, *, stopped_by: str | None, done: int, started, noise,
           command: list[str] | None = None, echo: bool = True, extra: dict | None = None) -> None:
    """Write the JSON (and the markdown file of a suite's measurement), print the tables unless
    `echo` is off. stopped_by: None for a complete run, else what stopped it (app/measure/bench/
    stops.py: "interrupted" or "time cap")."""
    from app.gpu.context import describe

    data = {
        "mandelbulb_bench": 1, "mode": "sweep" if args.sweep else "table",
        "complete": stopped_by is None, "stopped_by": stopped_by, "steps_done": done, "steps_planned": pl.steps,
        "gpu": gpu_info(ctx), "driver": ctx.info.get("GL_VERSION"), "device": describe(ctx),
        "resolution": [pl.width, pl.height], "frames": pl.frames, "warmup": args.warmup,
        "started_utc": started.isoformat(timespec="seconds"),
        "command": command or ["mandelbulb", *sys.argv[1:]],
        "reference": reference_text(args, pl),
        "gpu_depth_noise_world_units": noise,
        "notes": NOTES,
        **(extra or {}),
        **result,
    }
    header = (f"mandelbulb bench on {describe(ctx)}, {pl.width} x {pl.height}, median of {pl.frames} frames "
              f"after {args.warmup} warm-up frames.\nReference: {data['reference']}."
              + (f"\n**Incomplete**: {'stopped at its time cap' if stopped_by == 'time cap' else 'interrupted'} "
                 f"after {done} of {pl.steps} steps." if stopped_by else ""))
    if args.sweep:
        points = aggregate_sweep(result["configurations"], result["settings"], args.error, args.cost)
        verdict = defaults_verdict(points)
        data["sweep"] = {"error": args.error, "cost": args.cost, "points": points, "defaults": verdict}
        text = header + "\n\n" + sweep_markdown(points, args.error, args.cost, verdict)
        if pl.plot is not None:
            data["plot"] = str(pl.plot)
    else:
        text = header + "\n\n" + table_markdown(result)
    write_json(data, pl.out)          # what was measured is on disk before anything else can fail
    if pl.markdown is not None:
        title = f"## {extra['measurement']}\n\n{extra['what']}.\n\n" if extra and "what" in extra else ""
        write_text(pl.markdown, title + text + "\n")
    if echo:
        print(text)
    if pl.plot is not None:
        plotting.write_plot(points, pl.plot, cost=args.cost, error=args.error,
                            title=f"{describe(ctx)}\n{pl.width} x {pl.height}, scenes: "
                                  f"{', '.join(dict.fromkeys(s.name for s in pl.scenes))}, "
                                  f"shadows {'on' if pl.shadow_modes[0] else 'off'}")
    if echo:
        print(f"\nwrote {pl.out}" + (f" and {pl.plot}" if pl.plot is not None else ""))
