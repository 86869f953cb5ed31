"""Every built-in scene shows its subject at its defaults (the command's: artist look, shadows, auto
precision), and where a view comes out black `render` says why in one line (app/output/black_view.py)."""

import dataclasses
import json

import numpy as np
import pytest

from app.cli import commands as cli
from app.cli import main
from app.gpu.antialias import render_image
from app.gpu.precision_choice import choose_precision
from app.gpu.renderer import Renderer
from app.model.params import SCENE_DIR, load_scene
from app.output.black_view import BLACK, black_view_warning

BUILT_IN = sorted(p.stem for p in SCENE_DIR.glob("*.json"))


def render_defaults(ctx, name: str, size: int = 48, *flags):
    """The scene as `mandelbulb render --scene NAME` would draw it, at size x size."""
    argv = ["render", "--scene", name, "--width", str(size), "--height", str(size), *flags]
    scene = cli.scene_from_args(cli.build_parser(argv).parse_args(argv))
    r = Renderer(ctx, size, size, precision=choose_precision(scene, "auto"))
    try:
        return scene, render_image(r, scene)
    finally:
        r.release()


@pytest.mark.parametrize("name", BUILT_IN)
def test_every_built_in_scene_shows_its_subject(ctx, name):
    """Hit pixels exist, more than a third of them are lit (not black in an 8-bit file) and their mean
    display value is above 0.05; the deep zooms more than half lit (their dark part: rays that graze the
    surface and use all 50 steps, AO 0). The cave is a view from inside, dark by nature; no warning."""
    scene, frame = render_defaults(ctx, name)
    hit = frame.hit
    colour = frame.color[..., :3][hit]
    lit = (colour.max(axis=-1) >= BLACK).mean()
    assert hit.mean() > 0.4 and colour.mean() > 0.05
    assert lit > (0.5 if name.startswith("zoom-") else 1 / 3), f"{name}: {lit:.2f} of the hit pixels lit"
    assert black_view_warning(scene, frame) is None


def zoom_under_front_lights(tmp_path) -> str:
    """zoom-9's camera under the front view's lights: light 1 shadowed, lights 2 and 3 facing away."""
    scene = dataclasses.replace(load_scene("zoom-9"), lights=load_scene("front").lights).to_dict()
    path = tmp_path / "dark.json"
    path.write_text(json.dumps({k: scene[k] for k in ("name", "camera", "lights")}))
    return str(path)


def warnings_of(capsys) -> list[str]:
    return [line for line in capsys.readouterr().err.splitlines() if line.startswith("mandelbulb: warning:")]


def test_a_black_view_is_named_with_its_reason(tmp_path, capsys):
    """`render` exits 0 and writes the file, and says in one line why it is black: the shadow and the
    lights that face away; a camera that looks away from the bulb; rays out of steps (AO of steps 0);
    a black light 1 with shadows off. A poster says the same from its tiles."""
    base = ["render", "--width", "40", "--height", "40", "--out", str(tmp_path / "x.png")]
    dark = zoom_under_front_lights(tmp_path)
    cases = [([*base, "--scene", dark], "every hit pixel is in light 1's shadow and lights 2 and 3 face away"),
             ([*base, "--scene", dark, "--tile", "21x21"],
              "every hit pixel is in light 1's shadow and lights 2 and 3 face away"),
             ([*base, "--target", "0,-10,0.95"], "no ray hits the fractal: the camera looks away from it"),
             ([*base, "--steps", "2"], "used all its 2 steps")]
    black = json.loads(open(dark).read())
    black["lights"][0]["color"] = [0, 0, 0]
    (tmp_path / "black.json").write_text(json.dumps(black))
    cases.append(([*base, "--scene", str(tmp_path / "black.json"), "--no-shadows"],
                  "light 1 is black and lights 2 and 3 face away"))
    for argv, reason in cases:
        assert main(argv) == 0
        [line] = warnings_of(capsys)
        assert line.startswith("mandelbulb: warning: the image is black: ") and reason in line, (argv, line)
        assert (tmp_path / "x.png").exists()
    assert main([*base, "--scene", "zoom-9"]) == 0
    assert warnings_of(capsys) == []


def test_the_warning_is_computed_from_the_frame(ctx):
    """The same frame with every hit pixel's colour set to 1/255 (an 8-bit 1) is not black; at 0.25/255
    (an 8-bit 0) it is."""
    scene, frame = render_defaults(ctx, "front", 24)
    assert black_view_warning(scene, frame) is None
    frame.color[..., :3][frame.hit] = 1.0 / 255.0
    assert black_view_warning(scene, frame) is None
    frame.color[..., :3][frame.hit] = 0.25 / 255.0
    assert black_view_warning(scene, frame).startswith("the image is black: ")
