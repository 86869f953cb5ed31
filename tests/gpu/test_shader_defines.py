"""docs/shader-defines.md is the declaration in app/gpu/shader_defines.py, and the declaration names
exactly the defines the shaders test and the renderer builds with."""

import dataclasses
import itertools

from app.gpu import shader_defines as sd
from app.gpu.options import RenderOptions
from app.gpu.pass_programs import pass_builds
from app.gpu.precision_choice import double_possible
from app.model import shading
from app.model.look import LOOKS
from app.model.params import builtin_scenes, load_scene


def test_the_page_is_the_generated_table():
    assert sd.DOC.read_text() == sd.shader_defines_markdown()


def test_every_name_an_if_tests_is_declared():
    assert sd.tested_names() - set(sd.DEFINE_NAMES) == set()


def test_every_declared_name_is_used_by_a_shader():
    sources = sd.shader_sources()
    assert [name for name in sd.DEFINE_NAMES if not sd.files_using(name, sources)] == []
    assert len(set(sd.DEFINE_NAMES)) == len(sd.DEFINE_NAMES)


def test_a_new_switch_in_a_shader_is_caught(shader_copy):
    """The check above is only as good as this: an #ifdef of an undeclared name, even one behind a
    `defined(...)` of an #elif, is found; a name in a comment is not."""
    march = shader_copy / "march.glsl"
    march.write_text(march.read_text() + "\n#if 0\n#elif defined(SOME_NEW_SWITCH) && !defined(ANOTHER)\n#endif\n"
                                          "// #ifdef ONLY_IN_A_COMMENT\n")
    assert sd.tested_names(shader_copy) - set(sd.DEFINE_NAMES) == {"SOME_NEW_SWITCH", "ANOTHER"}


def _builds():
    """pass_builds over every built-in scene, method, shadow setting, look, shading choice and option
    that has a build (double only for the Mandelbulb of an integer power)."""
    for name in builtin_scenes():
        base = load_scene(name)
        for (method, block), shadows, look, (ao, exhausted, refine) in itertools.product(
                (("classic", 3), ("accel", 3), ("accel", 5)), (False, True), LOOKS.values(),
                itertools.product(shading.AO_MODES, shading.EXHAUSTED_RULES, (False, True))):
            scene = dataclasses.replace(base, method=method, shadows=shadows, look=look, ao=ao, exhausted=exhausted,
                                        refine_hits=refine, params=dataclasses.replace(base.params, block=block))
            for passes, precision, de, fixed, count in itertools.product(
                    ("fragment", "compute"), ("float", "double"), ("auto", "trig"), (True, False), (False, True)):
                if precision == "double" and (de == "trig" or not double_possible(scene)):
                    continue
                options = RenderOptions(passes=passes, precision=precision, de=de, fixed_iterations=fixed,
                                        count_de_evaluations=count)
                yield options, pass_builds(scene, options)


def test_every_define_the_renderer_builds_with_is_declared():
    used = set()
    for options, builds in _builds():
        used.update(options.defines())
        for stages, defines in builds.values():
            used.update(k for k, v in defines.items() if v is not None and v is not False)
    assert used - set(sd.DEFINE_NAMES) == set()
    # and the renderer's builds use most of the declaration (the rest is the bench's and the probes')
    assert {"PRECISION_DOUBLE", "SHADOW_BUNDLES", "HIT_REFINE", "FRACTAL", "COUNT_DE_EVALUATIONS"} <= used
