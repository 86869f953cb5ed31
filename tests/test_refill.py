"""Pass 2 with refill (Renderer(refill=True), shaders/march_refill.comp): lanes take a new ray as
soon as theirs ends, and every ray takes the steps march_pass.comp takes, so the image, the depths
and the DE evaluations per pixel are the same to the bit."""

import dataclasses

import numpy as np
import pytest

from app.analysis.bench.methods import configure, parse_methods
from app.gpu.renderer import Renderer, refill_split
from app.model.params import load_scene

CLASSIC, ACCEL3 = parse_methods("classic,accel3")


def frames(ctx, scene, **kw):
    out = []
    for refill in (False, True):
        r = Renderer(ctx, scene.width, scene.height, count_de_evaluations=True, refill=refill, **kw)
        try:
            r.render(scene)
            out.append(r.read())
        finally:
            r.release()
    return out


@pytest.mark.parametrize("precision,name", [("float", "front"), ("float", "cave"), ("double", "zoom-9")])
@pytest.mark.parametrize("method", [CLASSIC, ACCEL3], ids=lambda m: m.label)
@pytest.mark.parametrize("exhausted", ["best", "miss"])
def test_refill_draws_the_same_image(ctx, precision, name, method, exhausted):
    scene = dataclasses.replace(configure(load_scene(name), method, True, 40, 40), exhausted=exhausted)
    plain, refill = frames(ctx, scene, precision=precision)
    assert np.array_equal(plain.hit, refill.hit) and plain.hit.any()
    assert np.array_equal(plain.depth, refill.depth, equal_nan=True)
    assert np.array_equal(plain.color, refill.color)
    assert plain.de_evaluations == refill.de_evaluations


def test_refill_covers_odd_sizes_and_tiles(ctx):
    """37 x 23 pixels in tiles of 24 x 16: blocks of 8 x 4 overhang every tile's edges."""
    scene = configure(load_scene("broccolis"), ACCEL3, True, 37, 23)
    out = []
    for refill in (False, True):
        r = Renderer(ctx, 37, 23, refill=refill, tile=(24, 16))
        try:
            r.render(scene)
            out.append(r.read())
        finally:
            r.release()
    assert np.array_equal(out[0].depth, out[1].depth, equal_nan=True) and np.array_equal(out[0].color, out[1].color)


def test_refill_is_left_out_where_its_march_does_not_apply(ctx):
    """Hit refinement and the relaxed step rules keep march_pass.comp."""
    scene = dataclasses.replace(configure(load_scene("front"), ACCEL3, False, 16, 16), refine_hits=True)
    r = Renderer(ctx, 16, 16, refill=True)
    relaxed = Renderer(ctx, 16, 16, refill=True, relaxation="keinert")
    try:
        assert "march_pass.comp" in str(r.programs_for(scene)["pass2"].stages)
        plain = dataclasses.replace(scene, refine_hits=False)
        assert "march_refill.comp" in str(r.programs_for(plain)["pass2"].stages)
        assert "march_pass.comp" in str(relaxed.programs_for(plain)["pass2"].stages)
    finally:
        r.release()
        relaxed.release()


def test_refill_split():
    rays, per_group = refill_split(960, 960)
    assert rays == 960 * 960 and per_group % 64 == 0 and rays // per_group >= 1
    assert refill_split(37, 23) == (5 * 6 * 32, 64)      # 5 x 6 blocks of 8 x 4; a ray per lane
    big, group = refill_split(3840, 2160)
    assert group > per_group                              # more rays per lane where there are more rays
