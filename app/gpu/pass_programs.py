"""Which programs a scene's passes run: pass 1 (accel), pass 2 (march), the shadow bundles or the
shadow groups' leaders, pass 3
(shade), as fragment or compute passes, each specialised by its defines; and the cache that compiles
each once per ProgramKey (the renderer's RenderOptions, the stage files, the pass's defines)."""

from __future__ import annotations

from dataclasses import dataclass

from app.gpu.options import RenderOptions
from app.gpu.precision_choice import precision_defines
from app.gpu.program import Program
from app.reference.riding import THETA_SAFETY
from app.gpu.shaders import ShaderError
from app.gpu.specialisation import de_defines
from app.model.look import look_defines, look_of
from app.model.params import PIXEL_WORK_GROUP, WORK_GROUP, Scene
from app.model.shading import shading_defines, shadow_rays_of

#: side of the pixel tiles that share one shadow bundle, and of the coarse tiles in fine tiles
#: (shaders/shadow_bundle.comp)
BUNDLE_TILE = 8
BUNDLE_COARSE = 8
#: side of the pixel groups whose shadow rays share their leader's (shaders/shadow_groups.comp)
SHADOW_GROUP = 3
#: bytes per group in its buffer (shaders/shadow_group_data.glsl: 2 vec4, 3 vec2, 3 scalars, std430's
#: rounding to 16)
SHADOW_GROUP_BYTES = 80


def marches_bundles(precision: str) -> bool:
    """Whether light 0's shadow rays march in bundles (shaders/shadow_bundle.comp): in double, the deep
    zooms' precision. A deep zoom's shadow rays leave the surface too slowly to reach an occluder in
    their own steps (plain rays there end out of steps, counted lit), while a bundle's shared march
    reaches it for the whole tile (docs/shadow-bundles.md). In float they cost more than they save
    (docs/what-we-tried.md)."""
    return precision == "double"


def shadow_step_factor(precision: str) -> int:
    """A shadow ray's own step budget in view-ray budgets (shaders/shade.glsl SHADOW_STEP_FACTOR).
    In double, the deep zooms' precision, 4: there the DE's gradient at the surface is about 0.19,
    so a ray leaving the surface takes steps about 5x too short; with the view ray's 50 steps, 27 %
    of zoom-6's shadow rays ran out (counted lit) on their own parts of the way, mostly in the gap
    between the fine and the coarse bundle (docs/shadow-bundles.md, "Steps"). In float, 2: with the
    view ray's budget, 0.22-0.25 % of the lit-facing hit pixels at broccolis, cave and close-top (64 x 64)
    had shadow rays that ran out of steps where a float64 march to the light finds them blocked
    (tests/gpu/test_shadow_accuracy.py); twice the budget leaves none of those, for under 1 % more
    shadow DE evaluations (docs/rendering/shadows.md)."""
    return 4 if precision == "double" else 2


def pass_builds(scene: Scene, options: RenderOptions) -> dict[str, tuple[dict, dict]]:
    """The programs of a frame of `scene`, in the order they run: pass name -> (stages, defines), the
    stages' shader files and the pass's own defines (RenderOptions.defines() adds the options' own)."""
    block = scene.params.block
    accelerated = scene.method == "accel"
    common = de_defines(scene, options.de, options.fixed_iterations)
    common.update(precision_defines(options.precision, common))   # hook: app/gpu/precision_choice.py
    shading = shading_defines(scene)     # app/model/shading.py: AO term (pass 3), exhausted rays and
    ray_end = {k: shading.pop(k) for k in ("EXHAUSTED_BEST", "HIT_REFINE")}   # hit refinement (1, 2)
    out = {}
    if accelerated:
        out["pass1"] = ({"compute_shader": "accel_pass1.comp"}, {
            **common, **ray_end, "ACCELERATION_BLOCK_SIZE": block, "WORK_GROUP_X": WORK_GROUP[0],
            "WORK_GROUP_Y": WORK_GROUP[1], "RIDING_THETA_SAFETY": f"{THETA_SAFETY:.6f}"})
    march = {**common, **ray_end, "ACCELERATED": accelerated,
             "ACCELERATION_BLOCK_SIZE": block if accelerated else None}
    bundles = scene.shadows and marches_bundles(options.precision)
    shared = scene.shadows and not bundles and shadow_rays_of(scene) == "shared"   # app/model/shading.py
    shadow_steps = shadow_step_factor(options.precision)
    shade = {**common, **shading, "SHADOWS": scene.shadows, "SHADOW_BUNDLES": bundles,
             "SHADOW_GROUPS": shared, "SHADOW_GROUP": SHADOW_GROUP if shared else None,
             "SHADOW_BUNDLE_SIZE": BUNDLE_TILE if bundles else None,
             "SHADOW_BUNDLE_COARSE": BUNDLE_COARSE if bundles else None,
             "SHADOW_STEP_FACTOR": shadow_steps if scene.shadows and shadow_steps > 1 else None,
             **look_defines(look_of(scene), scene.shadows)}   # app/model/look.py: trap colour, soft shadow, sRGB
    group = {"WORK_GROUP_X": PIXEL_WORK_GROUP[0], "WORK_GROUP_Y": PIXEL_WORK_GROUP[1]}
    if options.passes == "compute":
        out["pass2"] = ({"compute_shader": "march_pass.comp"}, {**march, **group})
        pass3 = ({"compute_shader": "shade_pass.comp"}, {**shade, **group})
    else:
        out["pass2"] = ({"vertex_shader": "fullscreen.vert", "fragment_shader": "march_pass.frag"}, march)
        pass3 = ({"vertex_shader": "fullscreen.vert", "fragment_shader": "shade_pass.frag"}, shade)
    if bundles:   # between passes 2 and 3 (the dict's order is the order the passes run in)
        out["bundle"] = ({"compute_shader": "shadow_bundle.comp"}, {
            **common, "SHADOW_BUNDLE_SIZE": BUNDLE_TILE, "SHADOW_BUNDLE_COARSE": BUNDLE_COARSE})
    if shared:    # the groups' leaders, between passes 2 and 3 (an invocation per group)
        out["groups"] = ({"compute_shader": "shadow_groups.comp"}, {**shade, **group})
    out["pass3"] = pass3
    return out


@dataclass(frozen=True)
class ProgramKey:
    """What a compiled program is made of, and so its cache key."""
    options: RenderOptions                  # the renderer's build options (their own defines included)
    stages: tuple[tuple[str, str], ...]     # (stage, shader file), sorted
    defines: tuple[tuple[str, object], ...]   # the pass's and scene's defines, sorted


class PassPrograms:
    """Renderer's part: its programs, built on demand and recompiled when their files change."""

    def program(self, stages: dict[str, str], defines: dict) -> Program:
        key = ProgramKey(self.options, tuple(sorted(stages.items())), tuple(sorted(defines.items())))
        if key not in self._programs:
            self._programs[key] = Program(self.ctx, stages, {**defines, **self.options.defines()}, self.shader_dir)
        return self._programs[key]

    def programs_for(self, scene: Scene) -> dict[str, Program]:
        return {name: self.program(stages, defines)
                for name, (stages, defines) in pass_builds(scene, self.options).items()}

    def reload_changed(self) -> list[str]:
        """Recompile every program whose files changed; returns error texts (old programs kept)."""
        errors = []
        for p in self._programs.values():
            if p.changed():
                try:
                    p.compile()
                except ShaderError as e:
                    errors.append(str(e))
        return errors
