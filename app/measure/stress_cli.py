"""`mandelbulb stress`: numerical stability over extreme cameras, parameters and image sizes.
The cases and checks are app/measure/stress.py's; the walk, the views and the zoom limit
app/measure/stress_walk.py's. It writes JSON of every result and prints the failures."""

from __future__ import annotations

import dataclasses
import signal
import sys
import time
from pathlib import Path

from app.measure.bench.methods import parse_methods
from app.measure.depth_noise import measure_depth_noise
from app.reference.precision import resolution_limit
from app.measure.results import check_target, gpu_info, write_json
from app.measure.stress import Case, check_frame, stability_cases
from app.measure.stress_deep import deep_zoom_summary, stress_deep_zoom
from app.measure.stress_walk import WALK_BAILOUTS, WALK_ITERATIONS, WALK_POWERS, compare_over_views, \
    parameter_box_walk, random_views, tunnelling_summary, zoom_limit_measurement
from app.errors import UserError
from app.model.params import load_scene
from app.progress import Steps


def add_arguments(parser) -> None:
    parser.add_argument("--size", type=int, default=256, help="image side of the stress cases (default 256)")
    parser.add_argument("--views", type=int, default=48, help="random views for the accel-vs-classic check")
    parser.add_argument("--methods", default="accel3,accel5",
                        help="accel methods checked against classic for tunnelling (bench labels, e.g. accel3@0.75)")
    parser.add_argument("--big", default="7680x4320", help="one large tiled frame, WxH ('none' to skip)")
    parser.add_argument("--no-walk", dest="walk", action="store_false",
                        help=f"skip the walk of the parameter box ({len(WALK_POWERS)} powers x {len(WALK_BAILOUTS)} "
                             f"bailouts x {len(WALK_ITERATIONS)} iterations x 2 views x classic, accel at 32 x 32)")
    parser.add_argument("--out", help="JSON results file (default: mandelbulb-stress-NNN.json here, a new name)")
    parser.add_argument("--replace", action="store_true", help="allow --out to overwrite a file")
    parser.add_argument("--gpu", type=int, default=0, help="EGL device index of the GPU to render on")
    parser.add_argument("--deep-only", action="store_true",
                        help="run only the deep-zoom cases (zoom-6, zoom-9, zoom-12 in double and float)")


def run(args) -> int:
    from app.gpu.context import headless_context

    big, accel_methods, out = _check_args(args)
    ctx = headless_context(args.gpu)
    started = time.perf_counter()
    steps = Steps(0, "stress")
    data = {"mandelbulb_stress": 1, "complete": False, "gpu": gpu_info(ctx), "size": args.size,
            "gpu_depth_noise_world_units": None, "float32_zoom_limit_960px_world_units": None,
            "cases": [], "parameter_box": [], "accel_vs_classic": [], "tunnelling": {}, "big_frame": None,
            "zoom": [], "deep_zoom": []}
    # Ctrl-C or a SIGTERM (e.g. from `timeout`) stops the measuring; what was measured is written, as bench does
    previous_sigterm = signal.signal(signal.SIGTERM, _interrupt)
    interrupted = False
    try:
        _measure(ctx, args, big if not args.deep_only else None, accel_methods, steps, data)
        data["complete"] = True
    except KeyboardInterrupt:
        interrupted = True
    finally:
        signal.signal(signal.SIGTERM, previous_sigterm)
        steps.close()           # ends the progress line: what follows starts on a line of its own
    if interrupted:
        sys.stderr.write(f"mandelbulb: interrupted after {steps.done} steps; writing what was measured\n")
    data["failed"] = sum(bool(r["failures"]) for r in data["deep_zoom"] + data["cases"] + data["parameter_box"]
                         + list(data["tunnelling"].values()) + ([data["big_frame"]] if data["big_frame"] else []))
    data["seconds"] = time.perf_counter() - started
    _report(ctx, data, big, out)
    return 130 if interrupted else 1 if data["failed"] else 0


def _measure(ctx, args, big, accel_methods, steps: Steps, data: dict) -> None:
    """Every part of the stress run into `data`, each stored as soon as it is measured (an interrupted
    run keeps the parts before the one it stopped in, and the cases measured so far)."""
    from app.gpu.renderer import Renderer

    full = not args.deep_only
    noise = data["gpu_depth_noise_world_units"] = measure_depth_noise(ctx)
    renderer = Renderer(ctx, args.size, args.size)
    try:
        # hook: the deep-zoom cases of issue 13 (app/measure/stress_deep.py), in double against the float64 march
        data["deep_zoom"] = stress_deep_zoom(renderer, args.size, progress=steps.step)
        references = {}   # a view's float64 march, shared by its methods
        for case in stability_cases(args.size) if full else []:
            renderer.resize(case.scene.width, case.scene.height)
            renderer.render(case.scene)
            data["cases"].append(check_frame(case, renderer.read(), noise, references=references))
            steps.step(f"{case.name}: {'; '.join(data['cases'][-1]['failures']) or 'ok'}")
        if args.walk and full:
            data["parameter_box"] = parameter_box_walk(renderer, progress=steps.step)
        data["accel_vs_classic"] = compare_over_views(renderer, random_views(args.views if full else 0, args.size),
                                                      accel_methods, steps.step)
        data["tunnelling"] = tunnelling_summary(data["accel_vs_classic"], accel_methods)
        if big is not None:
            data["big_frame"] = _big_frame(ctx, renderer, big, noise, steps)
        if full:
            data["zoom"] = zoom_limit_measurement(ctx, renderer, 96, noise)
    finally:
        renderer.release()
    data["float32_zoom_limit_960px_world_units"] = resolution_limit(
        dataclasses.replace(load_scene("front"), width=960, height=960), noise)


def _interrupt(signum, frame):
    raise KeyboardInterrupt


def _check_args(args):
    """(big frame size or None, accel methods, output path), every one checked before any GPU work."""
    from app.output.images import unique_path

    if not 1 <= args.size <= 4096 or args.views < 0:
        raise UserError("--size must be in [1, 4096] and --views at least 0")
    big = None
    if args.big.lower() != "none":
        try:
            big = tuple(int(x) for x in args.big.lower().split("x"))
            assert len(big) == 2 and 1 <= min(big) and max(big) <= 16384
        except (ValueError, AssertionError):
            raise UserError(f"--big must be WxH (e.g. 7680x4320) or none, got {args.big!r}") from None
    accel_methods = parse_methods(args.methods)
    if any(m.method != "accel" for m in accel_methods):
        raise UserError("--methods lists accel methods only (classic is what they are checked against)")
    out = Path(args.out) if args.out is not None else \
        Path(unique_path(Path("."), "mandelbulb-stress", (".json",)) + ".json")
    check_target(out, args.replace)
    return big, accel_methods, out


def _big_frame(ctx, renderer, big: tuple[int, int], noise: float, steps: Steps) -> dict:
    """One large frame of the front view, tiled by the renderer, checked like a stress case."""
    s = dataclasses.replace(load_scene("front"), width=big[0], height=big[1])
    renderer.resize(*big)
    t0 = time.perf_counter()
    timings = renderer.render(s)
    ctx.finish()
    frame = renderer.read()
    result = check_frame(Case(f"front {big[0]}x{big[1]} (tiled)", s), frame, noise, sample=64)
    result.update(gpu_ms=timings, wall_s=time.perf_counter() - t0)
    steps.step(f"{big[0]}x{big[1]}: {'; '.join(result['failures']) or 'ok'}")
    return result


def _report(ctx, data: dict, big, out: Path) -> None:
    """The JSON first, then the summary and every failure on stdout (of the parts measured)."""
    from app.gpu.context import describe

    data["device"] = describe(ctx)
    write_json(data, out)
    results, walk, tunnelling = data["cases"], data["parameter_box"], data["tunnelling"]
    noise, limit_960, big_result = data["gpu_depth_noise_world_units"], data["float32_zoom_limit_960px_world_units"], \
        data["big_frame"]
    print(f"mandelbulb stress on {describe(ctx)}{'' if data['complete'] else ' (interrupted)'}: {len(results)} cases, "
          f"{len(walk)} renders of the parameter box, {len(data['accel_vs_classic'])} accel-vs-classic comparisons"
          f"{', one ' + 'x'.join(map(str, big)) + ' frame' if big_result else ''}: {data['failed']} failed.")
    if limit_960 is not None:
        print(f"GPU depth noise {noise:.2g} world units: at 960 x 960 (fov 45, alpha 0.001) float32 runs out "
              f"within {limit_960:.2g} of the surface.")
    for label, t in (tunnelling.items() if data["accel_vs_classic"] else ()):
        print(f"{label} (riding factor {t['riding_factor']:g}): passes a surface that classic shows on "
              f"{t['tunnelled_fraction']:.2g} of classic's hits; classic passes one that accel shows on "
              f"{t['classic_passes_accel_fraction']:.2g} of accel's (the check's own float32 floor).")
    for r in walk:
        for f in r["failures"]:
            print(f"FAIL parameter box power {r['power']:g} bailout {r['bailout']:g} iterations {r['iterations']} "
                  f"({r['view']}, {r['method']}): {f}")
    for line in deep_zoom_summary(data["deep_zoom"]) if data["deep_zoom"] else ():
        print(line)
    for r in data["deep_zoom"] + results + list(tunnelling.values()) + ([big_result] if big_result else []):
        for f in r["failures"]:
            print(f"FAIL {r.get('case', 'accel vs classic')}: {f}")
    print(f"wrote {out}")
