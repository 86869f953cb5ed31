"""Golden images of the artist look (the default of `render` and `view`; the thesis look's goldens
are tests/test_golden.py's), each scene at 64 x 64, accel 3x3, shadows on, and front with 4 samples.

What a correct image looks like: the bulb coloured bone, amber and teal-blue by the orbit trap,
soft-edged shadows of light 1, brighter mid-tones than the thesis look (sRGB); the 4-sample front
has graded silhouette edges. Same comparison and regeneration as tests/test_golden.py."""

import dataclasses

import pytest

from app.gpu.antialias import render_image
from app.model.look import LOOKS
from app.gpu.renderer import Renderer
from helpers import small_scene
from test_golden import check_golden

CASES = [(scene, 1) for scene in ("front", "broccolis", "cave", "back")] + [("front", 4)]


@pytest.mark.parametrize("case", CASES, ids=lambda c: f"{c[0]}_artist_{c[1]}spp")
def test_golden_artist_look(gl_context, request, case):
    name, samples = case
    scene = small_scene(name, (64, 64), method="accel", block=3, shadows=True)
    scene = dataclasses.replace(scene, look=dataclasses.replace(LOOKS["artist"], samples=samples))
    r = Renderer(gl_context, 64, 64)
    try:
        frame = render_image(r, scene)
    finally:
        r.release()
    check_golden(request, f"{name}_accel3_artist_{samples}spp", frame)
