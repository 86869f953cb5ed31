"""The paths through the renderer draw the same image: compute passes 2 and 3 against the thesis'
fragment passes (bit for bit), and the trig-free DE for integer powers against the trig DE (both
judged against an independent float64 march on the CPU, app/precision.march_float64, whose DE is
app/reference/de.py's trigonometric float64 formula and shares no code with shaders/fractals/bulb_power.glsl)."""

import numpy as np
import pytest

from app.reference.de import de as de_float64
from app.gpu.de_probe import gpu_de
from app.model.params import RenderParams
from app.reference.precision import march_float64
from app.gpu.renderer import de_defines
from helpers import render, small_scene


@pytest.mark.parametrize("scene,method,shadows", [("front", "classic", True), ("broccolis", "accel", True),
                                                   ("cave", "accel", False)])
@pytest.mark.parametrize("de", ["trig", "auto"])
def test_compute_passes_draw_the_fragment_image(ctx, scene, method, shadows, de):
    s = small_scene(scene, (45, 37), method=method, shadows=shadows)   # odd size: partial work groups
    fragment = render(ctx, s, passes="fragment", de=de)
    compute = render(ctx, s, passes="compute", de=de)
    assert fragment.hit.any()
    np.testing.assert_array_equal(compute.color, fragment.color)
    np.testing.assert_array_equal(compute.depth, fragment.depth)
    np.testing.assert_array_equal(compute.steps, fragment.steps)


@pytest.mark.parametrize("power", [2.0, 3.0, 5.0, 7.0, 8.0, 16.0])
def test_trig_free_de_is_at_least_as_close_to_float64_as_the_trig_de(ctx, rng, power):
    """At random points around the bulb the trig-free DE's error against the float64 DE is float32
    rounding (relative 1e-5 at the 99th percentile), and no larger than the trig DE's."""
    params = RenderParams(power=power)
    points = rng.uniform(-1.3, 1.3, (4000, 3)).astype("f4")
    reference = de_float64(points.astype(np.float64), power=power)
    trig = gpu_de(ctx, points, params)
    free = gpu_de(ctx, points, params, defines={"POWER_INTEGER": int(power)})
    scale = np.maximum(np.abs(reference), 1e-3)
    err_free, err_trig = np.abs(free - reference) / scale, np.abs(trig - reference) / scale
    assert np.percentile(err_free, 99) < 1e-4
    assert np.percentile(err_free, 50) <= np.percentile(err_trig, 50) * 1.01
    assert np.percentile(err_free, 99) <= np.percentile(err_trig, 99) * 1.01


@pytest.mark.parametrize("scene", ["front", "cave"])
def test_trig_free_render_matches_float64_march_as_well_as_trig(ctx, scene):
    """Hit masks and depths of classic renders against the float64 march of the same rays: the
    trig-free DE disagrees on no more pixels than the trig DE (plus 0.3 % of pixels for float32
    noise at the silhouette), and its median relative depth error is float32 noise."""
    s = small_scene(scene, (40, 40), method="classic", shadows=False)
    ref_depth, _ = march_float64(s)
    ref_hit = np.isfinite(ref_depth)
    rows = {}
    for de in ("trig", "auto"):
        f = render(ctx, s, passes="compute", de=de)
        both = f.hit & ref_hit
        rows[de] = ((f.hit != ref_hit).mean(),
                    float(np.median(np.abs(f.depth[both] - ref_depth[both]) / ref_depth[both])))
    assert rows["auto"][0] <= rows["trig"][0] + 0.003
    assert rows["auto"][1] < 1e-3


def test_specialisation_is_compiled_in_only_where_it_applies():
    assert de_defines(small_scene(power=8.0)) == {"POWER_INTEGER": 8, "ITERATIONS": 10}
    assert de_defines(small_scene(power=8.5)) == {"ITERATIONS": 10}
    assert de_defines(small_scene(power=8.0), "trig", fixed_iterations=False) == {}


def test_fixed_iterations_draw_the_uniform_image(ctx):
    s = small_scene("broccolis", (32, 32), method="accel", iterations=7)
    np.testing.assert_array_equal(render(ctx, s, fixed_iterations=True).color,
                                  render(ctx, s, fixed_iterations=False).color)


def test_auto_passes_measure_once_and_cache_per_gpu(ctx, tmp_path, monkeypatch):
    from app.gpu import pass_choice
    calls = []
    real = pass_choice.measure
    monkeypatch.setattr(pass_choice, "measure", lambda c: calls.append(1) or real(c, size=24, frames=1))
    path = tmp_path / "cache" / "passes.json"
    first = pass_choice.choose(ctx, path)
    assert first in ("fragment", "compute") and len(calls) == 1
    assert pass_choice.choose(ctx, path) == first and len(calls) == 1      # cached
    import json
    entry = json.loads(path.read_text())[pass_choice.gpu_key(ctx)]
    assert entry["choice"] == min(entry["probe_ms"], key=entry["probe_ms"].get)
    path.write_text("not json")                                          # a broken cache is measured anew
    assert pass_choice.choose(ctx, path) in ("fragment", "compute") and len(calls) == 2
