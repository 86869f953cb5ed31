"""`mandelbulb bench`: the error metrics, the Pareto front, the timing statistics, and a tiny run
of the table and the sweep end to end on llvmpipe (results and JSON checked, not the speed)."""

import json
from collections import deque
import math
import sys

import numpy as np
import time

import pytest

from app.measure.bench import measure, methods, plot, sweep
from app.gpu import frame_timing
from app.measure import metrics
from app.cli import main
from app.gpu.renderer import Frame


def frame(depth, color=None, steps=None):
    depth = np.asarray(depth, np.float32)
    h, w = depth.shape
    c = np.zeros((h, w, 4), np.float32) if color is None else color
    s = np.zeros((h, w), np.float32) if steps is None else steps
    return Frame(color=c, depth=depth, steps=s)


def test_hit_mask_and_depth_error():
    ref = np.array([[1.0, 2.0], [np.inf, 4.0]])
    test = np.array([[1.1, np.inf], [np.inf, 4.0]])
    assert metrics.hit_mask_disagreement(test, ref) == 25.0
    e = metrics.relative_depth_error(test, ref)
    assert e["pixels"] == 2 and e["median"] == pytest.approx(0.05) and e["p99"] == pytest.approx(0.099, rel=1e-2)
    assert metrics.relative_depth_error(np.full((2, 2), np.inf), ref)["median"] is None


def test_psnr_and_flip(rng):
    a = rng.random((40, 40, 3))
    assert metrics.psnr(a, a) == math.inf
    assert metrics.psnr(np.zeros((4, 4, 3)), np.full((4, 4, 3), 0.1)) == pytest.approx(20.0)
    assert metrics.flip(a, a) == 0.0
    noisy = np.clip(a + rng.normal(0, 0.1, a.shape), 0, 1)
    assert 0.02 < metrics.flip(noisy, a) < 0.5


def test_lighting_image_divides_the_ao_out():
    steps = np.array([[10.0, 0.0]], np.float32)
    color = np.zeros((1, 2, 4), np.float32)
    color[0, 0, :3] = 0.4 * 0.8    # AO = 1 - 10/50 = 0.8
    color[0, 1, :3] = 0.3          # a miss: kept
    f = frame([[1.0, np.inf]], color, steps)
    light = metrics.lighting_image(f, 50)
    assert np.allclose(light[0, 0], 0.4) and np.allclose(light[0, 1], 0.3)


def test_flip_missing_is_one_sentence(monkeypatch):
    monkeypatch.setitem(sys.modules, "flip_evaluator", None)
    assert not metrics.flip_available()
    with pytest.raises(metrics.MetricUnavailable, match="flip-evaluator"):
        metrics.flip(np.zeros((2, 2, 3)), np.zeros((2, 2, 3)))


def test_pareto_front_and_the_defaults_verdict():
    d = {"alpha": 0.001, "steps": 50, "iterations": 10, "method": "accel3"}
    pts = [dict(d, cost=1.0, error=0.5), dict(d, alpha=0.01, cost=0.5, error=0.9),
           dict(d, alpha=0.0003, cost=2.0, error=0.2), dict(d, method="classic", cost=1.5, error=0.6)]
    sweep.mark_pareto(pts)
    assert [p["pareto"] for p in pts] == [True, True, True, False]
    assert sweep.defaults_verdict(pts)["on_front"] is True
    pts.append(dict(d, steps=30, cost=0.9, error=0.4))
    sweep.mark_pareto(pts)
    v = sweep.defaults_verdict(pts)
    assert v["on_front"] is False and "NOT" in v["text"] and v["dominated_by"] == [dict(d, steps=30)]


def test_time_frames_drops_garbage_timer_reads():
    class Timer:
        def __init__(self):
            self.completed = []

        def wait(self):
            return self.completed[-1] if self.completed else {}

    class Fake:
        def __init__(self, garbage):
            self.garbage, self.n, self.timer = garbage, 0, Timer()

        def render(self, scene):
            self.n += 1
            time.sleep(1e-4)     # a wall time well above the fake GPU time / UNTRUSTED_TIMER_RATIO
            self.timer.completed.append({"pass2": 4294.967295 if self.garbage else 2.0 + self.n % 3, "pass3": 1.0})

    class Ctx:
        def finish(self):
            pass

    ok = frame_timing.time_frames(Ctx(), Fake(False), None, frames=9, warmup=3)
    assert ok["ms_source"] == "gpu" and ok["total_ms"]["n"] == 9 and ok["ms"]["median"] == pytest.approx(4.0)
    assert ok["total_ms"]["min"] == 3.0 and ok["total_ms"]["max"] == 5.0
    bad = frame_timing.time_frames(Ctx(), Fake(True), None, frames=4, warmup=3)
    assert bad["ms_source"] == "wall" and bad["frames_with_garbage_timer"] == 4 and "pass2" not in bad["passes_ms"]
    # a timer that keeps only its newest frames (PassTimer's `keep`), filled by the warm-up: the
    # timed frames are still the ones read
    full = Fake(False)
    full.timer.completed = deque(maxlen=16)
    kept = frame_timing.time_frames(Ctx(), full, None, frames=9, warmup=40)
    assert kept["ms_source"] == "gpu" and kept["total_ms"]["n"] == 9


def test_reference_is_what_the_readme_says():
    from app.model.params import RenderParams
    r = methods.reference_params(RenderParams())
    assert (r.alpha, r.shadow_alpha, r.steps, r.iterations) == (1e-4, 0.005, 1000, 20)
    assert methods.reference_params(RenderParams(iterations=40)).iterations == 64
    assert [m.label for m in methods.method_variants()] == ["classic", "accel3", "accel5"]


def test_bench_table_end_to_end(tmp_path, capsys):
    """A 24 x 24 run of one scene: the table, the JSON with every number, the skips measured with
    and without (each saves DE evaluations and changes no pixel)."""
    out = tmp_path / "r.json"
    assert main(["bench", "--scenes", "front", "--width", "24", "--height", "24", "--frames", "3",
                 "--passes", "compute", "--no-ceiling", "--out", str(out)]) == 0
    text = capsys.readouterr()
    assert "| front | yes | accel3 |" in text.out and "### Skips" in text.out and "bench [" in text.err
    data = json.loads(out.read_text())
    assert data["resolution"] == [24, 24] and "llvmpipe" in data["gpu"]["renderer"] and data["driver"]
    cfg = data["configurations"]
    assert {(c["method"], c["shadows"]) for c in cfg} == {(m, s) for m in ("classic", "accel3", "accel5")
                                                          for s in (True, False)}
    for c in cfg:
        assert c["finite"] and c["counting_build_identical"]
        assert c["de_per_pixel"]["total"] > 1 and c["ms"]["n"] == 3
        assert c["error_vs_reference"]["flip"] is not None
        assert (c["error_vs_classic"] is None) == (c["method"] == "classic")
    skips = {s["skip"]: s for s in data["skips"]}
    assert set(skips) == {"bounding_sphere", "shadow_back_facing", "shadow_missed_pixels", "black_pixels",
                          "counters_compiled_out"}
    for name in ("bounding_sphere", "shadow_missed_pixels", "shadow_back_facing"):
        assert skips[name]["without_de_per_pixel"]["total"] > skips[name]["with_de_per_pixel"]["total"], name
    for name in ("bounding_sphere", "shadow_missed_pixels", "shadow_back_facing", "black_pixels"):
        assert skips[name]["same_image"], name
    # never overwritten silently
    assert main(["bench", "--scenes", "front", "--width", "8", "--height", "8", "--out", str(out)]) == 2
    assert "--replace" in capsys.readouterr().err


def test_bench_sweep_end_to_end(tmp_path, capsys):
    out = tmp_path / "s.json"
    assert main(["bench", "--sweep", "--scenes", "front", "--width", "16", "--height", "16", "--frames", "1",
                 "--sweep-alpha", "0.001,0.01", "--sweep-steps", "50", "--sweep-iterations", "10",
                 "--methods", "classic,accel3", "--cost", "de", "--error", "depth_median", "--no-plot",
                 "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "Pareto" in text and "shipped defaults" in text
    data = json.loads(out.read_text())
    pts = data["sweep"]["points"]
    assert len(pts) == 4 and any(p["pareto"] for p in pts)
    assert data["sweep"]["defaults"]["swept"] is True


def test_sweep_plot_without_matplotlib_is_one_sentence(tmp_path, monkeypatch):
    from app.errors import UserError
    monkeypatch.setitem(sys.modules, "matplotlib", None)
    with pytest.raises(UserError, match="matplotlib"):
        plot.write_plot([], tmp_path / "x.png", cost="time", error="flip", title="t")


def test_bad_arguments_are_user_errors(capsys):
    assert main(["bench", "--methods", "fast"]) == 2
    assert "unknown method" in capsys.readouterr().err
    assert main(["bench", "--sweep", "--sweep-alpha", "1"]) == 2
    assert "alpha" in capsys.readouterr().err


def test_methods_may_carry_a_riding_factor():
    from app.measure.bench.methods import configure, parse_methods
    from app.errors import UserError
    from app.model.params import PARAMETERS, load_scene

    ms = parse_methods("classic,accel3@0.75,accel5")
    assert [m.label for m in ms] == ["classic", "accel3@0.75", "accel5"]
    s = configure(load_scene("front"), ms[1], True, 8, 8)
    assert s.method == "accel" and s.params.block == 3 and s.params.riding_factor == 0.75
    assert configure(load_scene("front"), ms[2], True, 8, 8).params.riding_factor == PARAMETERS["riding_factor"].default
    for bad in ("classic@0.5", "accel3@2", "accel4"):
        with pytest.raises(UserError):
            parse_methods(bad)


def test_an_interrupted_sweep_keeps_what_it_measured(tmp_path, capsys, monkeypatch):
    """Ctrl-C (or `timeout`'s SIGTERM) in the middle of a sweep: exit 130, the JSON is written from
    the settings measured so far, marked incomplete; a setting measured on only some of the scenes is
    no point (its mean would be over other scenes than the rest's)."""
    real_measure, calls = measure.Bench.measure, []

    def interrupt_on_third(self, scene, define=None, build=("compute", "auto")):
        calls.append(scene)
        if len(calls) == 4:
            raise KeyboardInterrupt
        return real_measure(self, scene, define, build)

    monkeypatch.setattr(measure.Bench, "measure", interrupt_on_third)
    out = tmp_path / "s.json"
    assert main(["bench", "--sweep", "--scenes", "front,cave", "--width", "16", "--height", "16", "--frames", "1",
                 "--sweep-alpha", "0.001,0.01", "--sweep-steps", "50", "--sweep-iterations", "10",
                 "--methods", "classic,accel3", "--error", "depth_median", "--no-plot", "--out", str(out)]) == 130
    text = capsys.readouterr()
    assert "interrupted after 5 of 10 steps" in text.err and "**Incomplete**" in text.out
    data = json.loads(out.read_text())
    assert data["complete"] is False and len(data["configurations"]) == 3
    measured = [p for p in data["sweep"]["points"] if p["cost"] is not None]
    assert [(p["method"], p["alpha"]) for p in measured] == [("classic", 0.001)]   # accel3 got one scene
    assert not any(p["pareto"] for p in data["sweep"]["points"] if p["cost"] is None)


def test_a_table_interrupted_in_the_ceiling_writes_an_incomplete_file(tmp_path, capsys, monkeypatch):
    """A stop while the ceiling probe runs, before any row: exit 130 and an empty table marked
    incomplete, no traceback."""
    from app.measure.bench import plan_run

    def interrupt(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(plan_run, "measure_ceiling", interrupt)
    out = tmp_path / "t.json"
    assert main(["bench", "--scenes", "front", "--width", "16", "--height", "16", "--frames", "1",
                 "--methods", "classic", "--passes", "compute", "--shadows", "on", "--no-flip", "--no-skips",
                 "--out", str(out)]) == 130
    text = capsys.readouterr()
    assert "interrupted after 0 of" in text.err and "**Incomplete**" in text.out
    data = json.loads(out.read_text())
    assert data["complete"] is False and data["configurations"] == []


def test_builds_multiply_methods_and_label_the_choice():
    built = methods.with_builds(methods.parse_methods("classic,accel3"), ["fragment", "compute"], ["trig"])
    assert [m.label for m in built] == ["classic/fragment", "accel3/fragment", "classic/compute", "accel3/compute"]
    assert {m.build for m in built} == {("fragment", "trig", "auto"), ("compute", "trig", "auto")}   # the default
    both = methods.with_builds(methods.parse_methods("accel3"), ["compute"], ["auto"], ["plain", "shared"])
    assert [m.label for m in both] == ["accel3/plain", "accel3/shared"]
    assert main(["bench", "--passes", "vertex", "--out", "x.json"]) == 2
    for bad in (["--shadow-rays", "bundles"], ["--looks", "fancy"]):
        assert main(["bench", *bad, "--out", "x.json"]) == 2
    assert main(["bench", "--relaxation", "ban", "--out", "x.json"]) == 2      # no such option any more


def test_looks_run_side_by_side_each_against_its_own_reference(tmp_path, capsys):
    """--looks artist,thesis: every scene once per look, each row naming its look, its speed-up and
    error against classic in the same look; the artist look's orbit trap costs DE evaluations in
    pass 3 that the thesis look does not."""
    out = tmp_path / "looks.json"
    assert main(["bench", "--scenes", "front", "--width", "16", "--height", "16", "--frames", "1",
                 "--methods", "classic,accel3", "--shadows", "on", "--passes", "compute", "--looks", "artist,thesis",
                 "--no-skips", "--no-flip", "--no-ceiling", "--out", str(out)]) == 0
    data = json.loads(out.read_text())
    rows = {(r["look"], r["method"]): r for r in data["configurations"]}
    assert set(rows) == {(look, m) for look in ("artist", "thesis") for m in ("classic", "accel3")}
    assert [r["look"] for r in data["references"]] == ["artist", "thesis"]
    for look in ("artist", "thesis"):
        assert rows[(look, "classic")]["speedup_vs_classic_pct"] == 0.0
        assert rows[(look, "accel3")]["error_vs_classic"]["hit_mask_disagreement_pct"] is not None
    for m in ("classic", "accel3"):
        assert rows[("artist", m)]["de_per_pixel"]["pass3"] > rows[("thesis", m)]["de_per_pixel"]["pass3"]
    assert "| front (artist) | yes | accel3 |" in capsys.readouterr().out


def _probe_points(invocations: int, samples: int) -> np.ndarray:
    """shaders/de_throughput.comp's divergent points, its integer hash redone in numpy (uint32 wraps)."""
    n = (np.arange(invocations, dtype=np.uint32)[:, None] * np.uint32(samples)
         + np.arange(samples, dtype=np.uint32)[None, :]).ravel()
    a, c = np.uint32(1664525), np.uint32(1013904223)
    x, y, z = n.copy(), n * a + c, n ^ np.uint32(0x9E3779B9)
    x, y, z = x * a + c, y * a + c, z * a + c
    for _ in range(2):
        x = x + y * z
        y = y + z * x
        z = z + x * y
        if _ == 0:
            x, y, z = x ^ (x >> np.uint32(16)), y ^ (y >> np.uint32(16)), z ^ (z >> np.uint32(16))
    v = np.stack([x, y, z], axis=-1) & np.uint32(0xFFFFFF)
    return (v.astype(np.float64) / float(1 << 24) * 2.0 - 1.0) * 1.3


def _iterations(points: np.ndarray, power: float, iterations: int, escape: float, far: float) -> np.ndarray:
    """Iterations of z -> z^p + c (Eq. 2.3, trig form, float64) before |z| passes the escape radius;
    none beyond the far radius (where the DE is |p| - R)."""
    count = np.zeros(len(points), np.int64)
    zz = points.copy()
    alive = np.linalg.norm(points, axis=1) <= far
    for _ in range(iterations):
        r = np.linalg.norm(zz, axis=1)
        alive &= r <= escape
        count += alive
        theta = np.arccos(np.clip(zz[:, 2] / np.maximum(r, 1e-300), -1, 1)) * power
        phi = np.arctan2(zz[:, 1], zz[:, 0]) * power
        zz = np.where(alive[:, None], r[:, None] ** power * np.stack(
            [np.sin(theta) * np.cos(phi), np.sin(phi) * np.sin(theta), np.cos(theta)], axis=1) + points, zz)
    return count


def test_ceiling_probe_counts_evaluations_and_iterations_per_second(gl_context):
    """The probe's rates, and its iterations per evaluation against a float64 count of the same
    points' orbits that shares no code with the shader (within 0.3 %: orbits at the escape radius)."""
    from app.measure.ceiling import de_throughput
    from app.reference.de import radii
    from app.model.params import load_scene
    scene = load_scene("front")
    p = scene.params
    rates = de_throughput(gl_context, scene, invocations=1 << 12, samples=2, repeats=1)
    assert set(rates) == {f"{k}{s}" for k in ("coherent", "divergent", "saturated")
                          for s in ("", "_wall", "_iterations", "_iterations_per_evaluation", "_sm_clock_mhz")} | {
                              "ceiling_kind", "ceiling_iterations", "sm_clock_max_mhz"}
    assert all(v > 0 for k, v in rates.items() if k != "ceiling_kind" and v is not None)
    assert all(rates[k + "_wall"] > 0 for k in ("coherent", "divergent", "saturated"))
    # the saturated points' orbits never escape: every evaluation runs all its iterations
    assert rates["saturated_iterations_per_evaluation"] == p.iterations
    timed = [rates[k + "_iterations"] for k in ("coherent", "divergent", "saturated") if rates[k] is not None]
    assert rates["ceiling_iterations"] == (max(timed) if timed else None)   # llvmpipe: compute reads ~0 ns
    r = radii(p.power, p.bailout)
    expected = _iterations(_probe_points(1 << 12, 2), p.power, p.iterations, r["uEscapeRadius"], r["uFarRadius"])
    assert rates["divergent_iterations_per_evaluation"] == pytest.approx(expected.mean(), rel=0.003)
    assert 0 < rates["coherent_iterations_per_evaluation"] <= p.iterations


def test_the_probe_dispatches_for_its_warm_up_time_before_it_times(monkeypatch):
    """An idle GPU's clock is low and rises only under load: the probe keeps dispatching for
    warmup_s before its timed dispatches, however short one dispatch is."""
    from app.measure import ceiling

    class Clocked:
        runs = 0
        now = 0.0

        def run(self, *grid):
            Clocked.runs += 1
            Clocked.now += 1 / 64        # each dispatch takes 1/64 s of the fake clock (exact in binary)

    class Timer:
        def begin_frame(self): pass
        def begin(self, name): pass
        def end(self): pass
        def end_frame(self): pass
        def wait(self): return {"probe": 5.0}

    class Ctx:
        def finish(self): pass

    monkeypatch.setattr(ceiling.time, "perf_counter", lambda: Clocked.now)
    readings = ceiling._timed_runs(Ctx(), Timer(), Clocked(), (1, 1), repeats=2, warmup_s=0.25)
    assert len(readings) == 2
    assert Clocked.runs == 16 + 2


def test_ceiling_probe_in_double_runs_the_double_build(gl_context, monkeypatch):
    """The double render's ceiling: the probe's DE in double iterates as the float one does (the same
    orbits, all iterations on the saturated points, the divergent points' count within 0.3 % of the
    float64 count above), and the bench keys it apart from float's."""
    from app.measure.bench.table import ceiling_key
    from app.measure.ceiling import de_throughput
    from app.model.params import ParameterError
    from app.reference.de import radii
    from app.model.params import load_scene
    scene = load_scene("front")
    p = scene.params
    import app.measure.ceiling as ceiling
    built = []
    compiled = ceiling._compiled
    monkeypatch.setattr(ceiling, "_compiled", lambda ctx, s, name, defines, shader_dir:
                        built.append(defines) or compiled(ctx, s, name, defines, shader_dir))
    rates = de_throughput(gl_context, scene, precision="double", invocations=1 << 12, samples=2, repeats=1)
    assert built and all(d["PRECISION_DOUBLE"] for d in built)
    assert rates["saturated_iterations_per_evaluation"] == p.iterations
    r = radii(p.power, p.bailout)
    expected = _iterations(_probe_points(1 << 12, 2), p.power, p.iterations, r["uEscapeRadius"], r["uFarRadius"])
    assert rates["divergent_iterations_per_evaluation"] == pytest.approx(expected.mean(), rel=0.003)
    assert ceiling_key("auto", "double") != ceiling_key("auto", "float") == "auto"
    # the trig DE has no double build (measure_ceiling leaves it out)
    with pytest.raises(ParameterError):
        de_throughput(gl_context, scene, de_kind="trig", precision="double", invocations=64, samples=1, repeats=1)


def test_latency_probe_chains_full_and_escaping_evaluations(gl_context):
    """The latency probe's two chains: every saturated evaluation runs all its iterations, the
    escaping points take as many as a float64 count of their orbits (no shared code) says, and the
    fit gives time = per evaluation + per iteration x iterations for both chains."""
    from app.measure.ceiling import de_latency
    from app.reference.de import radii
    from app.model.params import load_scene
    scene = load_scene("front")
    p = scene.params
    lat = de_latency(gl_context, scene, chain=64, repeats=1, clock="wall")
    assert lat["saturated_iterations"] == p.iterations
    r = radii(p.power, p.bailout)
    points = np.stack([np.full(32, 1.1), 1e-3 * np.arange(32), np.zeros(32)], axis=1)
    expected = _iterations(points, p.power, p.iterations, r["uEscapeRadius"], r["uFarRadius"])
    assert lat["escaping_iterations"] == expected.max()
    for kind in ("saturated", "escaping"):
        assert lat[kind + "_s"] > 0
        fit = lat["per_evaluation_s"] + lat["per_iteration_s"] * lat[kind + "_iterations"]
        assert fit == pytest.approx(lat[kind + "_s"], rel=1e-9)
    gpu = de_latency(gl_context, scene, chain=64, repeats=1)
    assert gpu is None or gpu["saturated_s"] > 0     # None where the timer reads nothing (llvmpipe)


def test_frames_are_compared_with_the_fastest_point_set_of_the_probe():
    """The `iterations/s of ceiling` column divides by the most iterations per second of the three
    point sets, whichever it is, and the table says which one that was."""
    from app.measure.bench.markdown import ceiling_markdown
    from app.measure.bench.table import add_ceiling_fractions
    probe = {"coherent": 4e9, "coherent_iterations": 8e9, "coherent_iterations_per_evaluation": 2.0,
             "divergent": 1e9, "divergent_iterations": 2e9, "divergent_iterations_per_evaluation": 2.0,
             "saturated": 2e9, "saturated_iterations": 20e9, "saturated_iterations_per_evaluation": 10.0,
             "ceiling_kind": "saturated", "ceiling_iterations": 20e9}
    row = {"ms": {"median": 1.0}, "ms_source": "gpu", "de_per_pixel": {"total": 10.0}, "pixels": 100_000,
           "iterations_per_pixel": {"total": 40.0}, "de": "auto"}
    wall_only = {**row, "ms_source": "wall"}
    result = {"ceiling": {"auto": probe}, "configurations": [row, wall_only]}
    add_ceiling_fractions(result)
    assert row["iterations_per_second"] == pytest.approx(4e9)
    assert row["ceiling_fraction"]["ceiling"] == pytest.approx(0.2)
    assert row["ceiling_fraction"]["divergent"] == pytest.approx(2.0)
    assert "ceiling_fraction" not in wall_only        # never a wall time against the GPU's probe
    text = ceiling_markdown(result["ceiling"])
    assert "saturated 20.0 G" in text and "ceiling: saturated" in text


def test_a_sweep_renders_each_method_with_its_own_build(tmp_path, monkeypatch):
    """--passes/--de in a sweep change what is rendered, not only the labels: every measured
    configuration is rendered by a renderer of its method's build."""
    from app.measure.bench.measure import Bench
    builds = []
    original = Bench.measure

    def recording(self, scene, define=None, build=("compute", "auto")):
        builds.append(tuple(build))
        return original(self, scene, define, build)

    monkeypatch.setattr(Bench, "measure", recording)
    out = tmp_path / "s.json"
    assert main(["bench", "--sweep", "--scenes", "front", "--width", "8", "--height", "8", "--frames", "1",
                 "--sweep-alpha", "0.01", "--sweep-steps", "30", "--sweep-iterations", "6", "--methods", "classic",
                 "--passes", "fragment,compute", "--de", "auto,trig", "--cost", "de", "--error", "depth_median",
                 "--no-plot", "--out", str(out)]) == 0
    assert {b[:2] for b in builds} == {("fragment", "auto"), ("compute", "auto"), ("fragment", "trig"), ("compute", "trig")}
    rows = json.loads(out.read_text())["configurations"]
    assert {(r["passes"], r["de"]) for r in rows} == {b[:2] for b in builds}


def test_a_frame_counts_the_iterations_of_its_evaluations(gl_context):
    """The counting build's iterations per pass: at least one per evaluation that iterates, at most
    `iterations` per evaluation, and the counting build still draws the same image."""
    import dataclasses
    from app.gpu.renderer import Renderer
    from app.model.params import load_scene
    s = dataclasses.replace(load_scene("front"), width=24, height=24, method="accel")
    counting = Renderer(gl_context, 24, 24, count_de_evaluations=True)
    plain = Renderer(gl_context, 24, 24)
    counting.render(s)
    plain.render(s)
    f, g = counting.read(), plain.read()
    assert set(f.de_iterations) == set(f.de_evaluations) == {"pass1", "pass2", "pass3"}
    for k, n in f.de_evaluations.items():
        assert 0 < f.de_iterations[k] <= n * s.params.iterations
    assert f.de_iterations["pass2"] > f.de_evaluations["pass2"] / 4    # most evaluations near the bulb iterate
    assert np.array_equal(f.color, g.color) and np.array_equal(f.depth, g.depth)
    counting.release()
    plain.release()


def test_the_de_accuracy_measurement_charges_the_de_its_own_error_only(gl_context):
    """The de-accuracy points are float32 numbers and their reference is the float64 DE at them, so
    the shipped trig-free DE is measured by its arithmetic: within 2e-4 at p99 under llvmpipe's
    correctly rounded float (a GPU's approximate square roots and divisions may not be; the H100
    measured 2.6e-4). The positions' own rounding is reported beside it, about as large."""
    from app.measure.bench.probes import accuracy_points, measure_accuracy
    from app.measure.bench.suites import DE_ACCURACY
    from app.model.params import load_scene

    pts, _ = accuracy_points(load_scene("front").params, n=2000)
    assert (pts.astype(np.float32).astype(np.float64) == pts).all()
    out = {}
    measure_accuracy(gl_context, DE_ACCURACY, out)
    shipped = [r for r in out["rows"] if r["shipped"]]
    assert len(shipped) == 1 and shipped[0]["p99"] <= 2e-4, out["rows"]
    assert out["position_rounding"]["p99"] > 0.5 * shipped[0]["p99"]
