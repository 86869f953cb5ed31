"""The double build compiles in every variant the renderer can build (issue 13 on NVIDIA).

NVIDIA's compiler refuses every implicit double -> float conversion (C7011); the first test shows
that Mesa refuses the same conversions (initialiser, assignment, argument, return value, compound
assignment), so a double variant that compiles here has none of them. Explicit conversions
(float(x), vec3(p)) are what both accept.
"""

from __future__ import annotations

import dataclasses
import itertools

import moderngl
import numpy as np
import pytest

from app.gpu.renderer import Renderer
from app.model import shading
from app.model.look import Look
from app.model.params import ParameterError, load_scene

NARROWINGS = {
    "initialiser": ("", "dvec3 a = dvec3(1.0); vec3 b = a; o = b.x;"),
    "assignment": ("", "double a = 1.0; float b; b = a; o = b;"),
    "argument": ("float f(vec3 v) { return v.x; }", "o = f(dvec3(1.0));"),
    "return value": ("vec3 g() { return dvec3(1.0); }", "o = g().x;"),
    "compound assignment": ("", "double a = 2.0; vec3 b = vec3(1.0); b *= a; o = b.x;"),
}


def _compute(body: str, decl: str = "") -> str:
    return (f"#version 430\nlayout(local_size_x = 1) in;\nlayout(std430, binding = 0) buffer B {{ float o; }};\n"
            f"{decl}\nvoid main() {{ {body} }}\n")


@pytest.mark.parametrize("kind", sorted(NARROWINGS))
def test_this_compiler_refuses_implicit_narrowing(ctx, kind):
    """The check below is only as good as this: an implicit double -> float conversion fails to
    compile here, and the same code with the conversion made explicit compiles."""
    decl, body = NARROWINGS[kind]
    with pytest.raises(moderngl.Error):
        ctx.compute_shader(_compute(body, decl))
    ctx.compute_shader(_compute("dvec3 a = dvec3(1.0); vec3 b = vec3(a); o = float(a.x) + b.x;")).release()


LOOK_FEATURES = list(itertools.product((False, True), repeat=3))   # orbit trap, soft shadows, sRGB
#: app/model/shading.py: AO term x exhausted-ray rule x refined hits
SHADING = list(itertools.product(shading.AO_MODES, shading.EXHAUSTED_RULES, (False, True)))


@pytest.mark.parametrize("passes", ("compute", "fragment"))
@pytest.mark.parametrize("counting", (False, True))
def test_every_double_variant_compiles(ctx, passes, counting):
    """Every program of the double build: classic, accel3, accel5, shadows on and off (shadow
    bundles always), every look feature on and off, every AO term, exhausted-ray rule and hit
    refinement, iterations fixed or a uniform, with and without DE counting."""
    base = load_scene("zoom-9")
    built = set()
    for fixed in (True, False):
        r = Renderer(ctx, 15, 15, passes=passes, count_de_evaluations=counting, fixed_iterations=fixed,
                     precision="double")
        for (method, block), shadows, (trap, soft, srgb), (ao, exhausted, refine) in itertools.product(
                (("classic", 3), ("accel", 3), ("accel", 5)), (False, True), LOOK_FEATURES, SHADING):
            look = Look(orbit_trap=trap, soft_shadows=soft, srgb=srgb)
            scene = dataclasses.replace(base, method=method, shadows=shadows, look=look, ao=ao,
                                        exhausted=exhausted, refine_hits=refine,
                                        params=dataclasses.replace(base.params, block=block))
            programs = r.programs_for(scene)
            assert ("bundle" in programs) == shadows
            for p in programs.values():
                assert p.defines["PRECISION_DOUBLE"]
                built.add(tuple(sorted(p.defines.items())))
        r.release()
    # per iteration mode: pass 1 of blocks 3 and 5, three pass 2s, each of 4 exhausted/refine builds;
    # pass 3 of 4 looks without shadows (no soft shadow without a shadow) and 8 with, each of 3 AO terms;
    # and with shadows the shadow-bundle pass, which double builds always run
    assert len(built) == 2 * ((2 + 3) * 4 + (4 + 8) * 3 + 1)


def test_the_double_build_renders_every_look(ctx):
    """Compiling is not all: the artist look in double, with the DE AO and refined hits, draws a
    finite image with hits."""
    scene = dataclasses.replace(load_scene("zoom-9"), width=15, height=15, shadows=True, ao="de", refine_hits=True,
                                look=Look(orbit_trap=True, soft_shadows=True, srgb=True))
    r = Renderer(ctx, 15, 15, precision="double")
    r.render(scene)
    frame = r.read()
    r.release()
    assert np.isfinite(frame.color).all() and frame.hit.any()


def test_double_refuses_the_mandelbox_and_trig(ctx):
    """Another fractal, or the trig DE, has no double build: one ParameterError sentence each."""
    box = load_scene("box")
    r = Renderer(ctx, 15, 15, precision="double")
    with pytest.raises(ParameterError, match="Mandelbulb only"):
        r.programs_for(box)
    r.release()
    r = Renderer(ctx, 15, 15, precision="double", de="trig")
    with pytest.raises(ParameterError, match="integer --power"):
        r.programs_for(load_scene("zoom-9"))
    r.release()


def test_render_refuses_the_mandelbox_in_double_and_keeps_auto_in_float(tmp_path):
    """One line and exit status 2 for `--precision double` on the box; `auto` renders it in float."""
    from helpers import run_cli
    r = run_cli("render", "--scene", "box", "--width", "15", "--height", "15", "--precision", "double",
                "--out", str(tmp_path / "box.png"))
    assert r.returncode == 2 and r.stderr.strip().count("\n") == 0
    assert r.stderr.startswith("mandelbulb: error: double precision is for the Mandelbulb only")
    assert not (tmp_path / "box.png").exists()
    r = run_cli("render", "--scene", "box", "--width", "15", "--height", "15", "--out", str(tmp_path / "box.png"))
    assert r.returncode == 0 and (tmp_path / "box.png").exists() and "double" not in r.stderr
