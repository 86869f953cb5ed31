"""Command line: `mandelbulb render|view|bench|stress|animate|mesh|shaders`. Parsing and messages only.

Every user error ends with one line `mandelbulb: error: ...` and exit status 2; no tracebacks.
"""

from __future__ import annotations

import argparse
import importlib
import shutil
import sys
import time
from pathlib import Path

from app.errors import UserError
from app.flags import add_ray_argument, add_scene_arguments, one_line, parse_size, scene_from_args  # noqa: F401 (importable here)
from app.model.look import describe_look
from app.model.params import ParameterError


class _Parser(argparse.ArgumentParser):
    def error(self, message):            # one line, not usage + error
        raise UserError(message)


def cmd_render(args) -> int:
    from app.gpu.antialias import render_image
    from app.gpu.context import describe, headless_context
    from app.output.black_view import black_view_warning
    from app.output.images import check_output, write_frame
    from app.gpu.precision_choice import choose_precision, precision_message
    from app.gpu.renderer import Renderer

    scene = scene_from_args(args)
    out = Path(args.out) if args.out is not None else Path(f"{scene.name}.png")
    check_output(out)           # a file that cannot be written is found before rendering, not after
    precision = choose_precision(scene, args.precision)   # hook: app/gpu/precision_choice.py
    args.precision_used = precision
    # deep zooms: say so rather than silently draw noise, and name the precision in use
    message = precision_message(scene, precision)
    if message:
        kind = "note" if message.startswith("precision double:") else "warning"
        print(f"mandelbulb: {kind}: {message}", file=sys.stderr)
    tile = parse_size(args.tile, "--tile")
    if args.ray is not None or scene.width > tile[0] or scene.height > tile[1]:
        from app.output.poster import poster_command    # larger than a tile: a poster, tile by tile
        return poster_command(args, scene, out, tile)
    from app.gpu.pass_choice import resolve
    ctx = headless_context(args.gpu)
    renderer = Renderer(ctx, scene.width, scene.height, passes=resolve(ctx, args.passes), precision=precision)
    started = time.perf_counter()
    several = len(list(renderer.tiles(scene.params.block))) > 1 or scene.look.samples > 1
    show = (lambda f: print(f"\rrendering {100 * f:3.0f}%", end="", file=sys.stderr, flush=True)) \
        if several and sys.stderr.isatty() else None
    frame = render_image(renderer, scene, progress=show)    # app/gpu/antialias.py: the look's samples
    if show:
        print(file=sys.stderr)
    seconds = time.perf_counter() - started
    existed = out.exists()
    write_frame(frame, out, {"mandelbulb:scene": scene.to_json()})
    print(f"{'replaced' if existed else 'wrote'} {out} ({scene.width}x{scene.height}, {scene.method}"
          f"{f' {scene.params.block}x{scene.params.block}' if scene.method == 'accel' else ''}, shadows "
          f"{'on' if scene.shadows else 'off'}{describe_look(scene.look)}, {seconds:.2f} s on {describe(ctx)})")
    warning = black_view_warning(scene, frame)      # from the frame read back anyway: a few DEs on the CPU
    if warning:
        print(f"mandelbulb: warning: {warning}", file=sys.stderr)
    return 0


def cmd_shaders(args) -> int:
    """`mandelbulb shaders [--copy DIR]`: where the shipped shaders are, or a copy of them to edit live
    (`mandelbulb view --shaders DIR`). An existing non-empty folder is never written into."""
    from app.gpu.shaders import SHADER_DIR

    files = sorted(p for p in SHADER_DIR.rglob("*") if p.is_file() and p.suffix in SHADER_SUFFIXES)
    if args.copy is None:
        print(f"{SHADER_DIR} ({len(files)} files); `mandelbulb shaders --copy DIR` copies them to edit")
        return 0
    dest = Path(args.copy)
    if dest.exists() and not dest.is_dir():
        raise UserError(f"cannot copy the shaders to {str(dest)!r}: it is a file")
    if dest.is_dir() and any(dest.iterdir()):
        raise UserError(f"{str(dest)!r} is not empty: copy the shaders into a new or empty folder")
    try:
        for f in files:
            target = dest / f.relative_to(SHADER_DIR)
            target.parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(f, target)
    except OSError as e:
        raise UserError(f"cannot copy the shaders to {str(dest)!r}: {e.strerror or e}")
    print(f"copied {len(files)} shaders to {dest}; edit them live with `mandelbulb view --shaders {dest}`")
    return 0


#: what a shader folder holds (app/gpu/shaders.py reads these; pyproject ships the same)
SHADER_SUFFIXES = (".glsl", ".comp", ".frag", ".vert")


def build_parser(argv: list[str] | None = None) -> argparse.ArgumentParser:
    """The command line. With `argv`, only the subcommand it names is built in full (the others'
    modules, the viewer's glfw and ImGui among them, are not imported for it); without, all are."""
    named = next((a for a in argv if not a.startswith("-")), None) if argv is not None else None
    parser = _Parser(prog="mandelbulb", description="Real-time Mandelbulb explorer and renderer.")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    r = sub.add_parser("render", help="render a scene headless (EGL) to a PNG or EXR file")
    add_scene_arguments(r)
    r.add_argument("--out", help="output .png or .exr (EXR adds channels Z and steps); default SCENE.png")
    r.add_argument("--tile", default="1920x1080",
                   help="WxH: an image larger than this is a poster, rendered tile by tile into targets of this "
                        "size and streamed to the file, its finished tiles kept beside it (.OUT.DIGEST.poster/) "
                        "until it is done, so that the same command resumes a stopped poster (default 1920x1080; "
                        "rounded down to the block size)")
    add_ray_argument(r, "poster's tiles")
    r.set_defaults(func=cmd_render)
    s = sub.add_parser("shaders", help="show the shipped shaders' folder, or copy them to edit live",
                       description="Show where the shipped shaders are, or copy them into a folder of "
                                   "one's own for `mandelbulb view --shaders DIR`.")
    s.add_argument("--copy", metavar="DIR", help="copy the shipped shaders into DIR (new or empty)")
    s.set_defaults(func=cmd_shaders)
    # the other subcommands live in their own modules: add_arguments(parser) and run(args) -> int
    for name, module, text in (("view", "view.viewer", "open a live window (glfw) on a scene"),
                               ("bench", "measure.bench.cli", "benchmark run time against error (Table 6.1 and more)"),
                               ("stress", "measure.stress_cli", "stress-test numerical stability on the GPU"),
                               ("animate", "output.animate", "render a camera path (keyframes) to frames or a video"),
                               ("mesh", "output.mesh", "export the fractal's surface as a mesh (.stl, .ply, .glb, .obj)")):
        if argv is not None and name != named:
            sub.add_parser(name, help=text)        # listed in --help, not built
            continue
        mod = importlib.import_module(f"app.{module}")
        p = sub.add_parser(name, help=text, description=(mod.__doc__ or text).strip().splitlines()[0])
        mod.add_arguments(p)
        p.set_defaults(func=mod.run)
    return parser


def _refuse_bare_double_dash(argv: list[str]) -> None:
    """Python 3.11's argparse drops an option value of exactly "--" (`--method=--`) and stores [],
    past the option's type and choices: refuse it before parsing."""
    for arg in argv:
        if arg.startswith("--") and arg.endswith("=--"):
            raise UserError(f"argument {arg[:-3]}: expected a value, got '--'")


def main(argv=None) -> int:
    from app.gpu.context import GLError
    from app.output.images import ImageError
    from app.gpu.shaders import ShaderError

    argv = sys.argv[1:] if argv is None else list(argv)
    try:
        _refuse_bare_double_dash(argv)
        args = build_parser(argv).parse_args(argv)
        return args.func(args)
    except (UserError, ParameterError, GLError, ImageError) as e:
        print(f"mandelbulb: error: {one_line(str(e))}", file=sys.stderr)
        return 2
    except ShaderError as e:
        print(f"mandelbulb: shader error:\n{e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("mandelbulb: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
