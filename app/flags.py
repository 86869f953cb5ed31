"""The command-line flags that several commands share (render, view, bench, animate), and the helpers
that turn them into a Scene: the bottom of the CLI, imported by app/cli/, app/output/ and app/view/, which
import nothing of each other through it."""

from __future__ import annotations

import argparse

from app.errors import UserError
from app.gpu.precision_choice import add_precision_argument
from app.model import shading
from app.model.look import add_look_arguments, look_from_args
from app.model.params import METHODS, PARAMETERS, Camera, RenderParams, Scene, builtin_scenes, load_scene, parse_vector


def flag_name(name: str) -> str:
    return "--" + name.replace("_", "-")


def add_scene_arguments(p: argparse.ArgumentParser) -> None:
    """The flags shared by render, view and bench: scene, size, method, parameters, camera."""
    p.add_argument("--scene", default="front", help=f"built-in scene ({', '.join(builtin_scenes())}) or path to a .json scene file")
    p.add_argument("--width", type=int, help="image width in pixels (scene's default: 960)")
    p.add_argument("--height", type=int, help="image height in pixels (scene's default: 960)")
    p.add_argument("--method", choices=METHODS, help="classic: one ray per pixel; accel: the thesis' method")
    p.add_argument("--shadows", action=argparse.BooleanOptionalAction, default=None,
                   help="hard shadow of light 1")
    shading.add_arguments(p)      # --ao, --exhausted, --refine-hits
    shading.add_shadow_rays_argument(p)
    for spec in PARAMETERS.values():
        p.add_argument(flag_name(spec.name), dest=spec.name, metavar=spec.kind.__name__.upper(),
                       help=f"{spec.meaning} [{spec.thesis_name}; {spec.low}..{spec.high}, default {spec.default}]")
    p.add_argument("--eye", help="camera position x,y,z")
    p.add_argument("--target", help="point looked at x,y,z")
    p.add_argument("--up", help="up vector x,y,z")
    p.add_argument("--fov", help="vertical field of view in degrees")
    p.add_argument("--gpu", type=int, default=0, help="EGL device index of the GPU to render on")
    p.add_argument("--passes", choices=("auto", "fragment", "compute"), default="auto",
                   help="passes 2 and 3 as fragment or compute shaders; auto: the faster on this GPU, "
                        "measured once and cached per GPU and driver")
    add_look_arguments(p)   # app/model/look.py: --look, the shading features, --samples, --filter
    add_precision_argument(p)   # app/gpu/precision_choice.py: --precision


def add_ray_argument(p: argparse.ArgumentParser, what: str) -> None:
    """--ray [ADDRESS] and --gpus-per-task, shared by render (posters) and animate."""
    p.add_argument("--ray", nargs="?", const="", default=None, metavar="ADDRESS",
                   help=f"spread the {what} over a Ray cluster at ADDRESS (e.g. 'auto' or HOST:6379); without "
                        f"an address start a local one (needs the extra: pip install -e '.[ray]')")
    p.add_argument("--gpus-per-task", type=float, default=1.0,
                   help="--ray: GPUs each task asks for (default 1; 0.5 runs two tasks per GPU); on a "
                        "cluster without GPUs each task takes one CPU and renders on --gpu (e.g. llvmpipe)")


def parse_size(text: str, flag: str) -> tuple[int, int]:
    """'WxH' -> (W, H), both in [1, 16384]."""
    try:
        w, h = (int(x) for x in text.lower().split("x"))
    except ValueError:
        raise UserError(f"{flag} must be WIDTHxHEIGHT, e.g. 1920x1080, got {text!r}")
    if not (1 <= w <= 16384 and 1 <= h <= 16384):
        raise UserError(f"{flag} sides must be in [1, 16384], got {text!r}")
    return w, h


def scene_from_args(args) -> Scene:
    """The scene file, overridden by every flag given."""
    scene = load_scene(args.scene)
    params = {spec.name: getattr(scene.params, spec.name) for spec in PARAMETERS.values()}
    for spec in PARAMETERS.values():
        value = getattr(args, spec.name, None)
        if value is not None:
            params[spec.name] = spec.check(value)
    cam = scene.camera
    camera = Camera(eye=parse_vector(args.eye, "eye") if args.eye is not None else cam.eye,
                    target=parse_vector(args.target, "target") if args.target is not None else cam.target,
                    up=parse_vector(args.up, "up") if args.up is not None else cam.up,
                    fov=args.fov if args.fov is not None else cam.fov)
    return Scene(name=scene.name, description=scene.description, camera=camera, lights=scene.lights,
                 params=RenderParams(**params),
                 method=args.method or scene.method,
                 shadows=scene.shadows if args.shadows is None else args.shadows,
                 width=args.width if args.width is not None else scene.width,
                 height=args.height if args.height is not None else scene.height, fractal=scene.fractal,
                 look=look_from_args(args, scene.look),
                 **{"ao": scene.ao, "exhausted": scene.exhausted, "refine_hits": scene.refine_hits,
                    "shadow_rays": scene.shadow_rays,
                    **shading.overrides(args)})


def one_line(text: str) -> str:
    """A message as one line: line breaks and other control characters (e.g. inside a user's
    argument that argparse quotes as is) are written as escapes."""
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)
