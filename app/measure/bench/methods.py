"""bench's methods (classic, accel3, accel5; riding-factor and build variants), the scenes configured
for them (in a look), and the reference render's parameters."""

from __future__ import annotations

import dataclasses
import itertools
from dataclasses import dataclass

from app.errors import UserError
from app.model import shading
from app.model.look import LOOKS, THESIS, Look, look_name, look_of
from app.model.params import BLOCK_SIZES, METHODS, PARAMETERS, ParameterError, RenderParams, Scene


REFERENCE_STEPS = 1000


REFERENCE_MIN_ITERATIONS = 20


REFERENCE_ALPHA_DIVISOR = 10.0


@dataclass(frozen=True)
class Method:
    """A rendering method as benchmarked: `label` in tables, `method` and `block` for the Scene;
    `riding_factor` (labels like accel3@0.75) overrides the parameter for accel variants; `passes`
    and `de` pick the renderer's build (renderer.PASS_TYPES, renderer.DE_KINDS), `shadow_rays` how
    light 1's shadow rays march (SHADOW_RAYS)."""
    label: str
    method: str
    block: int
    riding_factor: float | None = None
    passes: str = "compute"
    de: str = "auto"
    shadow_rays: str = shading.DEFAULT_SHADOW_RAYS

    @property
    def build(self) -> tuple[str, str, str]:
        return self.passes, self.de, self.shadow_rays


#: how light 1's shadow rays can march in a bench row (the scene's shadow_rays, app/model/shading.py): each
#: ray on its own (plain; double builds march shadow bundles, app/gpu/pass_programs.py marches_bundles),
#: shared by a group of pixels' leader (shaders/shadow_groups.comp), or auto (one of them by frame size;
#: a row records the one it ran)
SHADOW_RAYS = shading.SHADOW_RAYS

#: the shadow rays that scenes march by default
SHIPPED_SHADOW_RAYS = shading.DEFAULT_SHADOW_RAYS


def with_builds(methods: list[Method], passes: list[str], des: list[str],
                shadow_rays: list[str] = (shading.DEFAULT_SHADOW_RAYS,)) -> list[Method]:
    """Every method once per pass type, DE kind and shadow-ray kind; labels gain
    /PASSES/DE/SHADOW_RAYS where there is a choice."""
    out = []
    for p, d, sr in itertools.product(passes, des, shadow_rays):
        for m in methods:
            tag = "".join(f"/{v}" for v, many in ((p, len(passes) > 1), (d, len(des) > 1),
                                                  (sr, len(shadow_rays) > 1)) if many)
            out.append(dataclasses.replace(m, label=m.label + tag, passes=p, de=d, shadow_rays=sr))
    return out


def method_variants() -> list[Method]:
    """Every method of params.METHODS; `accel` once per block size."""
    out = []
    for m in METHODS:
        if m == "accel":
            out += [Method(f"accel{b}", m, b) for b in BLOCK_SIZES]
        else:
            out.append(Method(m, m, PARAMETERS["block"].default))
    return out


def parse_methods(text: str) -> list[Method]:
    """Comma-separated labels; an accel label may carry a riding factor: accel3@0.75."""
    known = {m.label: m for m in method_variants()}
    out = []
    for label in split_list(text):
        base, _, factor = label.partition("@")
        if base not in known or (factor and known[base].method != "accel"):
            raise UserError(f"unknown method {label!r}: choose from {', '.join(known)} "
                              f"(accel ones may add @RIDING_FACTOR, e.g. accel3@0.75)")
        m = known[base]
        if factor:
            try:
                k = PARAMETERS["riding_factor"].check(factor)
            except ParameterError as e:
                raise UserError(f"method {label!r}: {e}")
            m = Method(label, m.method, m.block, k)
        out.append(m)
    if not out:
        raise UserError("--methods needs at least one method")
    return out


def split_list(text: str) -> list[str]:
    return [x.strip() for x in str(text).split(",") if x.strip()]


def sweep_values(text: str, name: str, kind) -> list:
    spec = PARAMETERS[name]
    try:
        return [spec.check(kind(x)) for x in split_list(text)]
    except (ValueError, ParameterError) as e:
        raise UserError(f"--sweep-{name}: {e}")


def configure(scene: Scene, method: Method, shadows: bool, width: int, height: int, **params) -> Scene:
    if method.riding_factor is not None:
        params = {**params, "riding_factor": method.riding_factor}
    p = dataclasses.replace(scene.params, block=method.block, **params)
    return dataclasses.replace(scene, method=method.method, shadows=shadows, width=width, height=height,
                               params=p, shadow_rays=method.shadow_rays)


#: the look's shading features a bench look may add to a preset (PRESET+FEATURE, app/model/look.py)
LOOK_FEATURES = ("orbit_trap", "soft_shadows", "srgb")


def parse_look(spec: str) -> Look:
    """A bench look: a preset of LOOKS, optionally with features of LOOK_FEATURES turned on
    (`thesis+orbit_trap`: the thesis look with the trap's colour), to time one feature at a time."""
    name, *features = spec.split("+")
    bad = [f for f in features if f not in LOOK_FEATURES]
    if name not in LOOKS or bad:
        raise UserError(f"unknown look {spec!r}: a preset ({', '.join(LOOKS)}) with any of "
                        f"+{', +'.join(LOOK_FEATURES)}, e.g. thesis+soft_shadows")
    return dataclasses.replace(LOOKS[name], **{f: True for f in features})


def with_looks(scenes: list[Scene], looks: list[str] | None) -> list[Scene]:
    """Each scene once per look (parse_look), scene by scene; None: each scene in its own look (its
    file's, else the thesis look)."""
    if looks is None:
        return list(scenes)
    parsed = [parse_look(spec) for spec in looks]
    return [dataclasses.replace(s, look=look) for s in scenes for look in parsed]


def look_label(scene: Scene) -> str:
    """A row's `look`: the preset of the scene's shading (thesis, artist), else the thesis look plus
    its features (thesis+srgb), as parse_look reads it; "custom" for a penumbra of its own."""
    look = look_of(scene)
    name = look_name(look)
    if name != "custom" or look.penumbra != THESIS.penumbra:
        return name
    return "+".join(["thesis", *(f for f in LOOK_FEATURES if getattr(look, f))])


def reference_params(params: RenderParams, *, alpha: float | None = None,
                     iterations: int | None = None) -> RenderParams:
    """The reference's parameters: alpha / 10, shadow alpha / 10, 1000 steps, max(20, 2 x iterations)
    iterations (at most 64). `alpha`/`iterations` (a sweep's smallest alpha, largest iterations)
    replace the scene's values before that, so one reference serves every swept setting."""
    a = params.alpha if alpha is None else alpha
    it = params.iterations if iterations is None else iterations
    return dataclasses.replace(
        params, alpha=max(a / REFERENCE_ALPHA_DIVISOR, PARAMETERS["alpha"].low),
        shadow_alpha=max(params.shadow_alpha / REFERENCE_ALPHA_DIVISOR, PARAMETERS["shadow_alpha"].low),
        steps=REFERENCE_STEPS, iterations=min(64, max(REFERENCE_MIN_ITERATIONS, 2 * it)))


def reference_scene(scene: Scene, **kw) -> Scene:
    return dataclasses.replace(scene, method="classic", params=reference_params(scene.params, **kw))


def describe_reference(p: RenderParams) -> str:
    return (f"classic, same camera, lights, shadows and size; alpha {p.alpha:g}, shadow alpha "
            f"{p.shadow_alpha:g}, {p.steps} steps, {p.iterations} iterations, power {p.power:g}, "
            f"bailout {p.bailout:g}")
