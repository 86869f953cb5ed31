"""Which programs a scene's passes run: pass 1 (accel), pass 2 (march), the shadow bundles, pass 3 (shade), as fragment or compute passes, each specialised by its defines and cached by them."""

from __future__ import annotations

from app.gpu.specialisation import de_defines
from app.gpu.precision_choice import precision_defines
from app.gpu.program import Program
from app.gpu.riding import THETA_SAFETY
from app.gpu.shaders import ShaderError
from app.model.look import look_defines, look_of
from app.model.shading import shading_defines
from app.model.params import PIXEL_WORK_GROUP, WORK_GROUP, Scene

#: side of the pixel tiles that share one shadow bundle, and of the coarse tiles in fine tiles
#: (shaders/shadow_bundle.comp)
BUNDLE_TILE = 8
BUNDLE_COARSE = 8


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
    between the fine and the coarse bundle (docs/shadow-bundles.md, "Steps")."""
    return 4 if precision == "double" else 1


class PassPrograms:
    """Renderer's part: its programs, built on demand and recompiled when their files change."""

    def program(self, stages: dict[str, str], defines: dict) -> Program:
        defines = {**defines, **self.extra_defines}
        if self.count_de:
            defines["COUNT_DE_EVALUATIONS"] = True
        key = (tuple(sorted(stages.items())), tuple(sorted(defines.items())))
        if key not in self._programs:
            self._programs[key] = Program(self.ctx, stages, defines, self.shader_dir)
        return self._programs[key]

    def programs_for(self, scene: Scene) -> dict[str, Program]:
        block = scene.params.block
        accelerated = scene.method == "accel"
        common = de_defines(scene, self.de_kind, self.fixed_iterations)
        common.update(precision_defines(self.precision, common))   # hook: app/gpu/precision_choice.py
        shading = shading_defines(scene)     # app/model/shading.py: AO term (pass 3), exhausted rays and
        ray_end = {k: shading.pop(k) for k in ("EXHAUSTED_BEST", "HIT_REFINE")}   # hit refinement (1, 2)
        out = {}
        if accelerated:
            out["pass1"] = self.program({"compute_shader": "accel_pass1.comp"}, {
                **common, **ray_end, "ACCELERATION_BLOCK_SIZE": block, "WORK_GROUP_X": WORK_GROUP[0],
                "WORK_GROUP_Y": WORK_GROUP[1], "RIDING_THETA_SAFETY": f"{THETA_SAFETY:.6f}"})
        march = {**common, **ray_end, "ACCELERATED": accelerated,
                 "ACCELERATION_BLOCK_SIZE": block if accelerated else None}
        bundles = scene.shadows and marches_bundles(self.precision)
        shadow_steps = shadow_step_factor(self.precision)
        shade = {**common, **shading, "SHADOWS": scene.shadows, "SHADOW_BUNDLES": bundles,
                 "SHADOW_BUNDLE_SIZE": BUNDLE_TILE if bundles else None,
                 "SHADOW_BUNDLE_COARSE": BUNDLE_COARSE if bundles else None,
                 "SHADOW_STEP_FACTOR": shadow_steps if scene.shadows and shadow_steps > 1 else None,
                 **look_defines(look_of(scene), scene.shadows)}   # app/model/look.py: trap colour, soft shadow, sRGB
        if self.passes == "compute":
            group = {"WORK_GROUP_X": PIXEL_WORK_GROUP[0], "WORK_GROUP_Y": PIXEL_WORK_GROUP[1]}
            out["pass2"] = self.program({"compute_shader": "march_pass.comp"}, {**march, **group})
            pass3 = self.program({"compute_shader": "shade_pass.comp"}, {**shade, **group})
        else:
            out["pass2"] = self.program({"vertex_shader": "fullscreen.vert", "fragment_shader": "march_pass.frag"},
                                        march)
            pass3 = self.program({"vertex_shader": "fullscreen.vert", "fragment_shader": "shade_pass.frag"}, shade)
        # between passes 2 and 3 (the dict's order is the order the passes run in)
        if bundles:
            out["bundle"] = self.program({"compute_shader": "shadow_bundle.comp"}, {
                **common, "SHADOW_BUNDLE_SIZE": BUNDLE_TILE, "SHADOW_BUNDLE_COARSE": BUNDLE_COARSE})
        out["pass3"] = pass3
        return out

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
