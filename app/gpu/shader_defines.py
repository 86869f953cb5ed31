"""Every #define a program of shaders/ is built with, declared once: its name, what sets it and what it
does. docs/shader-defines.md is generated from this declaration (`python -m app.gpu.shader_defines`
writes it), with the shader files that use each name read from shaders/ itself.

tests/gpu/test_shader_defines.py checks that the page is the generated text, that every name an #if,
#ifdef, #ifndef or #elif of shaders/ tests is declared here, that every name declared here is used in
shaders/, and that every define the renderer builds its programs with is declared. Macros a shader
file defines for its own use and never tests (real, rayReal, the loop's TRACE_* names, constants such
as SHADOW_MAX_STEPS) are not listed: they are part of the file, not of the build.
"""

from __future__ import annotations

import re
import sys
from dataclasses import dataclass
from pathlib import Path

from app.gpu.shaders import SHADER_DIR


@dataclass(frozen=True)
class ShaderDefine:
    name: str
    source: str    # what sets it: an option, a scene key, a parameter, a module's constant, a shader file
    meaning: str   # what it does to the program


SHADER_DEFINES = (
    # the scene, its parameters and its shading
    ShaderDefine("FRACTAL", "the scene's `fractal`, where it is not the Mandelbulb",
                 "the fractal file, `shaders/fractals/NAME.glsl`, that `fractal.glsl` and `orbit_trap.glsl` "
                 "include; the loader (`app/gpu/shaders.py`) puts the name in place, it is no #define"),
    ShaderDefine("POWER_INTEGER", "the parameter `power` where it is an integer and `RenderOptions.de` is auto",
                 "the power compiled in, with the trig-free power map (`fractals/bulb_power.glsl`); without it "
                 "the power is the uniform uPower and the map takes Listing 2.1's trigonometry"),
    ShaderDefine("ITERATIONS", "the parameter `iterations` where `RenderOptions.fixed_iterations`",
                 "the fractal's iteration count compiled in; without it, the uniform uIterations"),
    ShaderDefine("ACCELERATED", "the scene's `method`: accel",
                 "pass 2 starts each pixel at its ring's riding distance out of pass 1 (section 5.1)"),
    ShaderDefine("ACCELERATION_BLOCK_SIZE", "the parameter `block` (3 or 5), with the method accel",
                 "the side of pass 1's acceleration blocks, in pixels; the rings and RayAccelerationData follow"),
    ShaderDefine("SHADOWS", "the scene's `shadows`",
                 "light 0 casts a shadow: pass 3 marches a shadow ray from every hit that faces the light"),
    ShaderDefine("AO_STEPS", "the scene's `ao`: steps (the default)",
                 "ambient occlusion from the view ray's step count, 1 - steps / max steps (Eq. 5.1)"),
    ShaderDefine("AO_DE", "the scene's `ao`: de",
                 "ambient occlusion from five DE samples along the normal (`ao_de.glsl`)"),
    ShaderDefine("AO_NONE", "the scene's `ao`: none", "no ambient-occlusion term"),
    ShaderDefine("EXHAUSTED_BEST", "the scene's `exhausted`: best (the default)",
                 "a view ray out of steps inside its hit region shows a hit at its best candidate, the "
                 "point of smallest DE / t (`exhausted_best.glsl`; pass 1 hands pass 2 its primary's)"),
    ShaderDefine("HIT_REFINE", "the scene's `refine_hits`",
                 "a hit marches on to DE < alpha t / 256, at most 64 more evaluations (`hit_refine.glsl`)"),
    ShaderDefine("SHADOW_GROUPS", "the scene's `shadow_rays`: shared, where it has shadows, in a float build",
                 "pass 3 reads each pixel's shadow group: the leader's shadow itself, or for a follower the parts "
                 "of its ray the leader's march proved clear (`shadow_group_data.glsl`; the groups' pass "
                 "`shadow_groups.comp` marches the leaders)"),
    ShaderDefine("SHADOW_GROUP", "with SHADOW_GROUPS: `SHADOW_GROUP` = 3 (`app/gpu/pass_programs.py`)",
                 "the side of a shadow group, in pixels"),
    ShaderDefine("ORBIT_TRAP_COLOUR", "the look's `orbit_trap`",
                 "the surface colour from the hit point's orbit trap (`orbit_trap.glsl`)"),
    ShaderDefine("SOFT_SHADOWS", "the look's `soft_shadows`, where the scene has shadows",
                 "light 0's shadow with a penumbra, min k DE / t along the shadow ray (`soft_shadow.glsl`)"),
    ShaderDefine("SRGB_OUTPUT", "the look's `srgb` (pass 3 and the antialiasing's accumulate and resolve)",
                 "the lit colour is linear radiance, stored sRGB-encoded; samples are averaged in linear light"),
    # the renderer's options (app/gpu/options.py)
    ShaderDefine("PRECISION_DOUBLE", "`RenderOptions.precision`: double",
                 "positions, ray parameters and the DE in double (`precision.glsl`; docs/double-precision.md)"),
    ShaderDefine("SHADOW_FLOAT_TAIL", "with PRECISION_DOUBLE: `SHADOW_FLOAT_TAIL_ULPS` = 1024 "
                                      "(`app/gpu/precision_choice.py`)",
                 "a shadow ray marches in float (`DEFloat`, `sphereTraceFloat`) once its hit threshold is this "
                 "many float ulps of its origin's distance from 0"),
    ShaderDefine("SHADOW_BUNDLES", "`RenderOptions.precision`: double, where the scene has shadows "
                                   "(`pass_programs.marches_bundles`)",
                 "light 0's shadow rays jump over the parts the shadow-bundle pass found clear (the loop's "
                 "MARCH_SKIPS hook; docs/shadow-bundles.md)"),
    ShaderDefine("SHADOW_BUNDLE_SIZE", "with SHADOW_BUNDLES: `BUNDLE_TILE` = 8 (`app/gpu/pass_programs.py`)",
                 "the side of a fine bundle's tile, in pixels"),
    ShaderDefine("SHADOW_BUNDLE_COARSE", "with SHADOW_BUNDLES: `BUNDLE_COARSE` = 8 (`app/gpu/pass_programs.py`)",
                 "the side of a coarse bundle's tile, in fine tiles: the bundle pass's work group"),
    ShaderDefine("SHADOW_STEP_FACTOR", "`RenderOptions.precision`, where the scene has shadows: 2 in float, "
                                       "4 in double (`pass_programs.shadow_step_factor`); 1 where it is not given",
                 "a shadow ray's own step budget, in view-ray budgets"),
    ShaderDefine("COUNT_DE_EVALUATIONS", "`RenderOptions.count_de_evaluations`; the ceiling probe's counting "
                                         "dispatch (`app/measure/ceiling.py`)",
                 "every invocation counts its DE evaluations and the fractal's iterations in them into its own "
                 "slot (`de_counter.glsl`)"),
    # constants of the passes
    ShaderDefine("WORK_GROUP_X", "`WORK_GROUP` (pass 1) and `PIXEL_WORK_GROUP` (compute passes 2 and 3), "
                                 "`app/model/params.py`", "a compute pass's work-group width"),
    ShaderDefine("WORK_GROUP_Y", "as WORK_GROUP_X", "a compute pass's work-group height"),
    ShaderDefine("RIDING_THETA_SAFETY", "`THETA_SAFETY` (`app/reference/riding.py`), pass 1",
                 "the factor on the rings' widest angle that covers float32 rounding in the riding test"),
    # benchmarks: RenderOptions.extra_defines
    ShaderDefine("DISABLE_BOUNDING_SKIP", "the bench's skip timings (`RenderOptions.extra_defines`)",
                 "every ray is marched, bounded by a ball of 1000 R instead of its hit region"),
    ShaderDefine("DISABLE_SHADOW_SKIP", "the bench's skip timings (`RenderOptions.extra_defines`)",
                 "surfaces facing away from light 0 march a shadow ray too"),
    ShaderDefine("DISABLE_MISS_SKIP", "the bench's skip timings (`RenderOptions.extra_defines`)",
                 "missed pixels march light 0's shadow ray too"),
    ShaderDefine("DISABLE_BLACK_SKIP", "the bench's skip timings (`RenderOptions.extra_defines`)",
                 "the normal and shadow of a pixel that the step-count AO blacks out are computed anyway"),
    # the DE probes (app/measure/ceiling.py)
    ShaderDefine("SAMPLES", "`SAMPLES` (`app/measure/ceiling.py`)",
                 "DE evaluations per invocation of the throughput probe (`de_throughput.comp`)"),
    ShaderDefine("CHAIN", "`CHAIN` (`app/measure/ceiling.py`)",
                 "dependent DE evaluations per invocation of the latency probe (`de_latency.comp`)"),
    ShaderDefine("COHERENT", "the ceiling probe's coherent point set (`app/measure/ceiling.py`)",
                 "a work group's invocations evaluate neighbouring points (no divergence)"),
    ShaderDefine("SATURATED", "the ceiling probe's saturated point set (`app/measure/ceiling.py`)",
                 "points whose orbits never escape: every evaluation runs all its iterations"),
    # set by a shader file
    ShaderDefine("AO_ZERO_AT_MAX_STEPS", "`ao_steps.glsl`",
                 "the AO term is 0 for a view ray that used every step, so pass 3 skips such a pixel's normal "
                 "and shadow (the black-pixel skip)"),
    ShaderDefine("BULB_POWER_BITS", "`fractals/bulb_power.glsl`",
                 "defines the power's bit macros once where the file is included once per precision"),
    ShaderDefine("PRECISION_GLSL", "`precision.glsl`", "its include guard"),
    ShaderDefine("SHADOW_HINT_GLSL", "`shadow_hint.glsl`", "its include guard"),
)

DEFINE_NAMES = tuple(d.name for d in SHADER_DEFINES)
SHADER_SUFFIXES = (".glsl", ".comp", ".frag", ".vert")
DOC = Path(__file__).resolve().parents[2] / "docs" / "shader-defines.md"

_COMMENT = re.compile(r"//[^\n]*|/\*.*?\*/", re.S)
_CONDITION = re.compile(r"^\s*#\s*(if|ifdef|ifndef|elif)\b(.*)$", re.M)
_IDENTIFIER = re.compile(r"\b[A-Za-z_]\w*\b")


def shader_sources(shader_dir: Path = SHADER_DIR) -> dict[str, str]:
    """Every shader file's text without its comments, by its path under shaders/."""
    root = Path(shader_dir)
    return {p.relative_to(root).as_posix(): _COMMENT.sub("", p.read_text())
            for p in sorted(root.rglob("*")) if p.suffix in SHADER_SUFFIXES}


def tested_names(shader_dir: Path = SHADER_DIR) -> set[str]:
    """The names that an #if, #ifdef, #ifndef or #elif of shaders/ tests."""
    names = set()
    for text in shader_sources(shader_dir).values():
        for _, condition in _CONDITION.findall(text):
            names.update(n for n in _IDENTIFIER.findall(condition) if n != "defined")
    return names


def files_using(name: str, sources: dict[str, str]) -> list[str]:
    pattern = re.compile(rf"\b{re.escape(name)}\b")
    return [path for path, text in sources.items() if pattern.search(text)]


def shader_defines_markdown(shader_dir: Path = SHADER_DIR) -> str:
    """docs/shader-defines.md: the declaration as a table, with the files that use each name."""
    sources = shader_sources(shader_dir)
    lines = ["# Shader defines", "",
             "Every `#define` a program of `shaders/` is built with: what sets it, which files use it, and what "
             "it does. Generated from the declaration in `app/gpu/shader_defines.py` by "
             "`python -m app.gpu.shader_defines`; `tests/gpu/test_shader_defines.py` checks that this page is that "
             "text and that the declaration and the shaders' `#if`s name the same defines. The renderer's "
             "options are `app/gpu/options.py`; a program's defines are part of its cache key.", "",
             "| define | set by | used in | what it does |", "|---|---|---|---|"]
    for d in SHADER_DEFINES:
        used = ", ".join(f"`{f}`" for f in files_using(d.name, sources))
        lines.append(f"| `{d.name}` | {d.source} | {used} | {d.meaning} |")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    """Write docs/shader-defines.md (or the path given)."""
    argv = sys.argv[1:] if argv is None else argv
    out = Path(argv[0]) if argv else DOC
    out.write_text(shader_defines_markdown())
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
