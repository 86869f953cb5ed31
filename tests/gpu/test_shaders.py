"""Shader loading: includes nest, cycles are errors, compile errors name shaders/FILE:LINE."""


import numpy as np

import pytest

from app.gpu.renderer import Renderer
from app.gpu.shaders import ShaderError, load
from helpers import small_scene


def test_includes_nest_and_record_files():
    src = load("accel_pass1.comp", {"ACCELERATION_BLOCK_SIZE": 3, "WORK_GROUP_X": 8, "WORK_GROUP_Y": 16,
                                    "RIDING_THETA_SAFETY": 1.001})
    names = [p.name for p in src.files]
    assert names[0] == "accel_pass1.comp"
    assert {"camera.glsl", "fractal.glsl", "mandelbulb.glsl", "march.glsl", "riding.glsl", "accel_data.glsl"} <= set(names)
    assert src.text.splitlines()[0] == "#version 430"
    assert "#define ACCELERATION_BLOCK_SIZE 3" in src.text
    assert "#include" not in "\n".join(l for l in src.text.splitlines() if not l.lstrip().startswith("//"))


def test_include_cycle_is_an_error(shader_copy):
    (shader_copy / "a.glsl").write_text('#include "b.glsl"\n')
    (shader_copy / "b.glsl").write_text('#include "a.glsl"\n')
    (shader_copy / "top.frag").write_text('#version 430\n#include "a.glsl"\nvoid main() {}\n')
    with pytest.raises(ShaderError, match="include cycle"):
        load("top.frag", shader_dir=shader_copy)


def test_missing_include_names_the_includer(shader_copy):
    (shader_copy / "top.frag").write_text('#version 430\n#include "nope.glsl"\nvoid main() {}\n')
    with pytest.raises(ShaderError, match=r"shaders/top.frag: cannot read included file shaders/nope.glsl"):
        load("top.frag", shader_dir=shader_copy)


@pytest.mark.parametrize("file,line_no,passes", [
    ("fractals/mandelbulb_de.glsl", 13, "compute"), ("fractals/bulb_power.glsl", 54, "compute"), ("shade.glsl", 12, "compute"),
    ("march_pixel.glsl", 12, "compute"), ("march_pass.comp", 20, "compute"), ("march_pass.frag", 19, "fragment")])
def test_compile_error_reports_file_and_line(ctx, shader_copy, file, line_no, passes):
    """A syntax error on a known line of an included file is reported as shaders/FILE:LINE."""
    path = shader_copy / file
    lines = path.read_text().split("\n")
    lines[line_no - 1] = "    this is not glsl;"
    path.write_text("\n".join(lines))
    renderer = Renderer(ctx, 8, 8, shader_dir=shader_copy, passes=passes)
    with pytest.raises(ShaderError) as e:
        renderer.render(small_scene("front", (8, 8), method="classic"))
    assert f"shaders/{file}:{line_no}:" in str(e.value)
    renderer.release()


def test_defines_compile_features_out():
    plain = load("shade_pass.frag", {"SHADOWS": False}).text
    shadowed = load("shade_pass.frag", {"SHADOWS": True}).text
    assert "#define SHADOWS" in shadowed and "#define SHADOWS" not in plain


def _touch_later(path):
    """Make sure the mtime changes even on coarse clocks."""
    import os
    st = path.stat()
    os.utime(path, ns=(st.st_atime_ns, st.st_mtime_ns + 10_000_000))


def test_reload_keeps_last_good_program_and_resumes(ctx, shader_copy):
    """Breaking an included file: reload reports FILE:LINE and the old program keeps rendering;
    fixing it: reload succeeds and the change is used."""
    scene = small_scene("front", (16, 16), method="accel", shadows=False)
    renderer = Renderer(ctx, 16, 16, shader_dir=shader_copy)
    renderer.render(scene)
    before = renderer.read().color
    shade = shader_copy / "shade.glsl"
    good = shade.read_text()
    shade.write_text(good.replace("vec3 background(vec3 dir) {", "vec3 background(vec3 dir) {\n    oops;"))
    _touch_later(shade)
    errors = renderer.reload_changed()
    assert len(errors) == 1 and "shaders/shade.glsl:" in errors[0]
    line = int(errors[0].split("shaders/shade.glsl:")[1].split(":")[0])
    assert shade.read_text().split("\n")[line - 1].strip() == "oops;"
    renderer.render(scene)
    np.testing.assert_array_equal(renderer.read().color, before)      # last good program still runs
    assert renderer.reload_changed() == []                             # not retried until it changes
    shade.write_text(good.replace("return mix(vec3(0.02, 0.02, 0.03), vec3(0.10, 0.13, 0.20), 0.5 + 0.5 * dir.y);",
                                  "return vec3(1.0, 0.0, 0.0);"))
    _touch_later(shade)
    assert renderer.reload_changed() == []
    renderer.render(scene)
    after = renderer.read()
    assert (after.color[~after.hit][:, :3] == [1.0, 0.0, 0.0]).all()   # the new background is used
    renderer.release()
