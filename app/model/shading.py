"""The shading choices of a scene: three that the acceleration must not show through (issue 12, section 2),
the ambient-occlusion term, what an exhausted view ray (out of its max steps) shows, and where a hit is;
and how light 1's shadow rays march.

    ao          steps  Eq. 5.1's 1 - steps / max steps, the thesis look. A pixel's step count depends
                       on where its march started, so accel's blocks show in it.
                de     five DE samples along the normal (after Quilez), at distances proportional to
                       the hit's distance from the eye: a function of the hit point, not of the march
                       that found it; 5 DE evaluations per hit pixel.
                none   no occlusion term (AO = 1).
    exhausted   miss   a ray out of steps is a miss (the thesis' look).
                best   it shows a hit at the point of its march with the smallest DE / t, the best
                       candidate of Keinert et al., "Enhanced Sphere Tracing" (2014). The default.
    refine_hits False  a hit is where the march first found DE < alpha t (Eq. 5.4).
                True   the march goes on to DE < alpha t / 256 (at most 64 more DE evaluations), so
                       that accel and classic shade nearly the same point (shaders/hit_refine.glsl).
    shadow_rays plain  every shadow ray marches on its own.
                shared the leader of each 3 x 3 group of pixels marches its ray first and records the
                       parts its DE balls prove clear for rays near it; the others skip them
                       (shaders/shadow_groups.comp; float builds: double ones march shadow bundles).
                auto   shared in frames of SHARED_FROM_PIXELS or more, plain in smaller ones. The
                       default.

All are compiled in (`shading_defines`) and are part of every program's cache key. docs/ao.md
derives them and gives the measurements that chose the defaults.
"""

from __future__ import annotations

import argparse

from app.model.parameters import ParameterError, short_repr

AO_MODES = ("steps", "de", "none")
#: how shadow rays can march; "auto" picks one of them by the frame's size
SHADOW_RAY_KINDS = ("plain", "shared")
SHADOW_RAYS = ("auto",) + SHADOW_RAY_KINDS
DEFAULT_SHADOW_RAYS = "auto"
#: auto's threshold: the frame size from which shared rays were measured to shorten the slowest scene's
#: frame; in smaller frames the leaders' pass has too few rays to fill the GPU (docs/rendering/shadows.md,
#: "Shared shadow rays"; the shadow-rays-by-size suite measures it)
SHARED_FROM_PIXELS = 3840 * 2160
EXHAUSTED_RULES = ("miss", "best")
#: steps: the DE term costs ~5 more DE evaluations per pixel and leaves accel-vs-classic FLIP as it is
#: (docs/ao.md)
DEFAULT_AO = "steps"
#: best: it removes 92 % of the accel-vs-classic mask disagreement and 91 % of the mask error
#: against the reference, for 0.6 more DE evaluations per pixel (docs/ao.md)
DEFAULT_EXHAUSTED = "best"
#: shader define per AO mode (shaders/ao_*.glsl)
AO_DEFINES = {"steps": "AO_STEPS", "de": "AO_DE", "none": "AO_NONE"}


def check_ao(value) -> str:
    if value not in AO_MODES:
        raise ParameterError(f"ao must be one of {', '.join(AO_MODES)}, got {short_repr(value)}")
    return value


def check_exhausted(value) -> str:
    if value not in EXHAUSTED_RULES:
        raise ParameterError(f"exhausted must be one of {', '.join(EXHAUSTED_RULES)}, got {short_repr(value)}")
    return value


def check_refine_hits(value) -> bool:
    if not isinstance(value, bool):
        raise ParameterError(f"refine_hits must be true or false, got {short_repr(value)}")
    return value


def check_shadow_rays(value) -> str:
    if value not in SHADOW_RAYS:
        raise ParameterError(f"shadow_rays must be one of {', '.join(SHADOW_RAYS)}, got {short_repr(value)}")
    return value


def shadow_rays_of(scene) -> str:
    """The shadow rays a scene's frames march: its shadow_rays, with auto resolved by its size."""
    if scene.shadow_rays != "auto":
        return scene.shadow_rays
    return "shared" if scene.width * scene.height >= SHARED_FROM_PIXELS else "plain"


def shading_defines(scene) -> dict:
    """The defines of the scene's AO mode (pass 3), exhausted-ray rule (passes 1 and 2) and hit
    refinement (pass 2)."""
    return {AO_DEFINES[scene.ao]: True, "EXHAUSTED_BEST": scene.exhausted == "best",
            "HIT_REFINE": scene.refine_hits}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """--ao, --exhausted, --refine-hits (render, view, bench): override the scene's."""
    parser.add_argument("--ao", choices=AO_MODES, default=None,
                        help="ambient occlusion: steps (Eq. 5.1, the thesis look), de (DE samples along the "
                             "normal, the same for every method), none (scene's default: steps)")
    parser.add_argument("--exhausted", choices=EXHAUSTED_RULES, default=None,
                        help="what a view ray out of steps shows: miss (the thesis), best (a hit at its "
                             "smallest DE/t; scene's default: best)")
    parser.add_argument("--refine-hits", action=argparse.BooleanOptionalAction, default=None,
                        help="march on from a hit to DE < alpha t / 256 (at most 64 more DE evaluations), so that "
                             "accel and classic shade the same point (scene's default: off)")


def add_shadow_rays_argument(parser: argparse.ArgumentParser) -> None:
    """--shadow-rays (render, view, animate; bench takes a list of kinds to run side by side)."""
    parser.add_argument("--shadow-rays", choices=SHADOW_RAYS, default=None,
                        help="how light 1's shadow rays march: plain (each on its own), shared (a leader per "
                             "3 x 3 pixels whose march the others reuse; faster in large frames where shadows "
                             "are deep, as in cave) or auto (shared from 3840 x 2160 up; the scene's default)")


def overrides(args) -> dict:
    """The Scene fields that --ao / --exhausted / --refine-hits set (only those given)."""
    out = {}
    if getattr(args, "ao", None) is not None:
        out["ao"] = args.ao
    if getattr(args, "exhausted", None) is not None:
        out["exhausted"] = args.exhausted
    if getattr(args, "refine_hits", None) is not None:
        out["refine_hits"] = args.refine_hits
    if getattr(args, "shadow_rays", None) is not None:
        out["shadow_rays"] = args.shadow_rays
    return out


#: issue 12's target for the acceleration's own artefact: accel against classic at the same settings
TARGET_FLIP = 0.01
TARGET_MASK_AGREEMENT_PCT = 99.9


def meets_target(error_vs_classic: dict | None) -> bool | None:
    """Whether an accel-vs-classic comparison (app.measure.metrics.compare) meets FLIP <= TARGET_FLIP and
    hit-mask agreement >= TARGET_MASK_AGREEMENT_PCT; None where there is none (classic itself) or
    FLIP was not computed (the mask alone is then not the whole target)."""
    if not error_vs_classic or error_vs_classic.get("flip") is None:
        return None
    agreement = 100.0 - error_vs_classic["hit_mask_disagreement_pct"]
    return error_vs_classic["flip"] <= TARGET_FLIP and agreement >= TARGET_MASK_AGREEMENT_PCT


TARGET_NOTE = (f"Target (issue 12): accel against classic at the same settings, FLIP <= {TARGET_FLIP} and hit "
               f"masks agree on >= {TARGET_MASK_AGREEMENT_PCT} % of pixels (mask % <= "
               f"{100.0 - TARGET_MASK_AGREEMENT_PCT:.1f}).")
