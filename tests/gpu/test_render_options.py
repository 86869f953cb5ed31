"""The renderer's build options are one frozen RenderOptions (app/gpu/options.py), part of every
program's cache key (app/gpu/pass_programs.py ProgramKey)."""

import dataclasses

import pytest

from app.gpu.options import OPTION_NAMES, RenderOptions
from app.gpu.pass_programs import ProgramKey, pass_builds
from app.gpu.renderer import Renderer
from helpers import small_scene


def test_options_are_values():
    a = RenderOptions(extra_defines={"DISABLE_MISS_SKIP": True, "DISABLE_BOUNDING_SKIP": True})
    b = RenderOptions(extra_defines={"DISABLE_BOUNDING_SKIP": True, "DISABLE_MISS_SKIP": True})
    assert a == b and hash(a) == hash(b)
    assert a.extra_defines == (("DISABLE_BOUNDING_SKIP", True), ("DISABLE_MISS_SKIP", True))
    assert RenderOptions(count_de_evaluations=True).defines() == {"COUNT_DE_EVALUATIONS": True}
    with pytest.raises(dataclasses.FrozenInstanceError):
        a.precision = "double"


@pytest.mark.parametrize("bad", [{"passes": "vertex"}, {"de": "fast"}, {"precision": "auto"},
                                 {"fixed_iterations": 1}, {"count_de_evaluations": "yes"}])
def test_bad_options_are_refused(bad):
    with pytest.raises(ValueError):
        RenderOptions(**bad)


@pytest.mark.parametrize("removed", ["relaxation", "accelerate_shadows", "shadow_omega", "shadow_bundles"])
def test_removed_options_are_no_keywords(gl_context, removed):
    """docs/what-we-tried.md: a caller that still asks for one is told at once."""
    assert removed not in OPTION_NAMES
    with pytest.raises(TypeError, match=removed):
        Renderer(gl_context, 8, 8, **{removed: True})


def test_the_keywords_are_the_options(gl_context):
    r = Renderer(gl_context, 8, 8, passes="fragment", precision="double", count_de_evaluations=True)
    assert r.options == RenderOptions(passes="fragment", precision="double", count_de_evaluations=True)
    r.release()
    with pytest.raises(TypeError):
        Renderer(gl_context, 8, 8, options=RenderOptions(), passes="fragment")


def test_programs_are_cached_by_options_files_and_defines(ctx):
    """A second frame compiles nothing; another precision compiles its own programs and keeps the first
    ones for when it comes back; a sibling of another size shares them."""
    scene = small_scene("front", (16, 16), method="accel", shadows=True)
    r = Renderer(ctx, 16, 16)
    try:
        first = r.programs_for(scene)
        assert r.programs_for(scene) == first and len(r._programs) == 3
        assert all(isinstance(k, ProgramKey) and k.options == r.options for k in r._programs)
        r.precision = "double"
        double = r.programs_for(scene)
        assert set(double) == {"pass1", "pass2", "bundle", "pass3"}
        assert all(p.defines["PRECISION_DOUBLE"] for p in double.values())
        assert len(r._programs) == 3 + 4
        r.precision = "float"
        assert r.programs_for(scene) == first and len(r._programs) == 7
        twin = r.sibling(32, 32)
        assert twin.options == r.options and twin.programs_for(scene) == first
        twin.release()
    finally:
        r.release()


def test_pass_builds_are_the_passes_a_frame_runs():
    """pass_builds needs no GL: which programs, in the order they run, and the options' defines apart."""
    classic, accel = (small_scene("front", method=m, shadows=True) for m in ("classic", "accel"))
    assert list(pass_builds(classic, RenderOptions())) == ["pass2", "pass3"]
    assert list(pass_builds(accel, RenderOptions())) == ["pass1", "pass2", "pass3"]
    assert list(pass_builds(accel, RenderOptions(precision="double"))) == ["pass1", "pass2", "bundle", "pass3"]
    # auto (the default) is plain below 3840 x 2160 and shared from there
    assert list(pass_builds(dataclasses.replace(accel, width=3840, height=2160), RenderOptions())) == \
        ["pass1", "pass2", "groups", "pass3"]
    shared = dataclasses.replace(accel, shadow_rays="shared")
    assert list(pass_builds(shared, RenderOptions())) == ["pass1", "pass2", "groups", "pass3"]
    assert list(pass_builds(shared, RenderOptions(precision="double"))) == ["pass1", "pass2", "bundle", "pass3"]
    assert list(pass_builds(dataclasses.replace(shared, shadows=False), RenderOptions())) == ["pass1", "pass2", "pass3"]
    counting = pass_builds(accel, RenderOptions(count_de_evaluations=True))
    assert all("COUNT_DE_EVALUATIONS" not in defines for _, defines in counting.values())
