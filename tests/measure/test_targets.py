"""app/measure/bench/targets.py and `mandelbulb bench --check DIR`: every target read from a synthetic
results folder, met, missed by how far, or not measured; the expected verdicts are computed from
the synthetic numbers, not written out."""

import json

import pytest


from app.measure.bench import targets
from app.measure.bench.targets import TARGETS, check
from app.cli import main
from app.model.look import DEFAULT_LOOK

SCENES = ("front", "broccolis", "cave", "back")


def table_row(scene, method, ms, de, look=DEFAULT_LOOK, shadows=True, **kw):
    return {"scene": scene, "look": look, "shadows": shadows, "method": method, "passes": "compute", "de": "auto",
            "shadow_rays": targets.shipped_rays(3840, 2160), "total_ms": {"median": ms, "n": 10 if ms else 0}, "de_per_pixel": {"total": de},
            **kw}


def write(folder, name, data):
    (folder / f"{name}.json").write_text(json.dumps(data))


def target(metric, measurement, bound=None):
    return next(t for t in TARGETS if t.metric == metric and t.measurement == measurement
                and (bound is None or t.bound == bound))


def line_of(text, t):
    """(measured, verdict) of the target's row of the check's table."""
    row = next(line for line in text.splitlines() if line.startswith(f"| {t.text} |"))
    cells = [c.strip() for c in row.strip("|").split("|")]
    return cells[-2], cells[-1]


@pytest.fixture
def folder(tmp_path):
    ms_4k = {"front": 1.5, "broccolis": 0.9, "cave": 3.0, "back": None}       # back: no trusted GPU time
    write(tmp_path, "4k", {"configurations": [table_row(s, "accel3", ms, 10.0) for s, ms in ms_4k.items()]
                           + [table_row("cave", "accel3", 0.1, 10.0, look="thesis"),     # another look: not read
                              table_row("cave", "accel3", 0.1, 10.0, shadow_rays="other"),  # not the shipped rays
                              table_row("cave", "classic", 0.2, 10.0)]})
    write(tmp_path, "ceiling", {"ceiling": {"auto": {"saturated_iterations": 200e9},
                                            "trig": {"saturated_iterations": 900e9}}})
    write(tmp_path, "poster", {"rows": [{"scene": "front", "rc": 0, "seconds": 45.0, "max_rss_mib": 3072.0}]})
    write(tmp_path, "animate", {"rows": [{"flight": "long", "output": "png", "frames": 400, "fps": 100.0, "rc": 0},
                                         {"output": "png", "frames": 100, "fps": 300.0, "rc": 0},
                                         {"output": "video", "frames": 50, "fps": 60.0, "rc": 0}]})
    table = []
    for s, (c_ms, a_ms, c_de, a_de) in {"front": (1.0, 0.5, 20.0, 6.0), "cave": (2.0, 1.0, 50.0, 30.0)}.items():
        for shadows in (False, True):
            table += [table_row(s, "classic", c_ms, c_de, look="thesis", shadows=shadows,
                                speedup_vs_classic_gpu_pct=0.0),
                      table_row(s, "accel3", a_ms, a_de, look="thesis", shadows=shadows,
                                speedup_vs_classic_gpu_pct=100.0 * (c_ms / a_ms - 1.0))]
    write(tmp_path, "table-960", {"configurations": table})
    flips = dict(zip(SCENES, (0.004, 0.02, 0.009, 0.001)))
    write(tmp_path, "defaults-960", {"configurations": [
        table_row(s, "accel3", 1.0, 5.0, error_vs_classic={"flip": f}) for s, f in flips.items()]})
    (tmp_path / "manifest.json").write_text(json.dumps({"suite": "gpu", "gpu": "Test GPU", "commit": "abc123"}))
    return tmp_path


def test_each_target_is_met_missed_by_how_far_or_not_measured(folder):
    text = check(folder)
    assert "suite gpu" in text and "Test GPU" in text and "commit abc123" in text
    assert len([line for line in text.splitlines() if line.startswith("| ") and "---" not in line]) == len(TARGETS) + 1
    # 4K, <= 2 ms and <= 1 ms in every scene: the worst of the three trusted rows is cave's 3.0 ms
    for bound in (2.0, 1.0):
        measured, verdict = line_of(text, target("gpu_ms", "4k", bound))
        assert measured == "worst: 3.000 ms (cave), 3 of 4 measured"
        assert verdict == f"missed by {3.0 / bound:.2f}x"
    # the ceiling: 200 G/s against 2.5 x 163 G/s
    measured, verdict = line_of(text, target("ceiling_iterations", "ceiling"))
    assert measured == "200.0 G iterations/s" and verdict == f"missed by {2.5 * 163e9 / 200e9:.2f}x"
    # the poster: its time met, its memory 3 GiB against 2
    assert line_of(text, target("seconds", "poster")) == ("45.0 s", "met")
    assert line_of(text, target("rss_gib", "poster")) == ("3.00 GiB", f"missed by {3.0 / 2.0:.2f}x")
    assert line_of(text, target("fps", "animate", 240.0)) == ("300.0 fps", "met")
    assert line_of(text, target("fps", "animate", 120.0))[1] == f"missed by {120 / 60:.2f}x"
    # FLIP of accel3 against classic: broccolis' 0.02 is the worst of four
    assert line_of(text, target("flip_vs_classic", "defaults-960")) == ("worst: 0.0200 FLIP (broccolis)",
                                                                         f"missed by {0.02 / 0.01:.2f}x")
    # 960 x 960: accel3 2x (front) and 2x (cave) as fast as classic: met with shadows (>= 2), missed without (>= 2.5)
    with_shadows = next(t for t in TARGETS if t.metric == "speedup_vs_classic" and dict(t.where)["shadows"] is True)
    without = next(t for t in TARGETS if t.metric == "speedup_vs_classic" and dict(t.where)["shadows"] is False)
    assert line_of(text, with_shadows)[1] == "met"
    assert line_of(text, without)[1] == f"missed by {2.5 / 2.0:.2f}x"
    # DE/px against classic: cave's 30 / 50 is the worst, read from the classic row of the same configuration
    de_without = next(t for t in TARGETS if t.metric == "de_vs_classic" and dict(t.where)["shadows"] is False)
    assert line_of(text, de_without) == ("worst: 0.60 x classic's DE/px (cave), 2 of 4 measured",
                                         f"missed by {0.6 / 0.4:.2f}x")
    # no file: not measured
    for t in TARGETS:
        if t.measurement in ("deep-zoom", "counts-960", "de-accuracy"):
            assert line_of(text, t) == ("-", "not measured")


def test_a_stopped_command_is_a_lower_bound(folder):
    """A poster stopped by its cap took at least its seconds: past the bound that is a miss by at
    least so much; short of it, nothing is known."""
    write(folder, "poster", {"complete": False, "rows": [{"scene": "front", "rc": -15, "stopped": True,
                                                          "seconds": 75.0, "max_rss_mib": 1024.0}]})
    text = check(folder)
    assert line_of(text, target("seconds", "poster")) == ("at least 75.0 s (an incomplete run)",
                                                          f"missed by at least {75 / 60:.2f}x")
    assert line_of(text, target("rss_gib", "poster")) == ("-", "not measured")   # at least 1 GiB: under 2 says nothing
    write(folder, "poster", {"rows": [{"scene": "front", "rc": 1, "seconds": 3.0, "max_rss_mib": 100.0}]})
    assert line_of(check(folder), target("seconds", "poster")) == ("-", "not measured")   # a failed render


def test_check_on_the_command_line(folder, capsys):
    assert main(["bench", "--check", str(folder)]) == 0
    out = capsys.readouterr().out
    assert out.count("| ") > len(TARGETS) and "not measured" in out
    assert main(["bench", "--check", str(folder / "none")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "no results folder" in err


def test_targets_name_their_suite_measurement_and_metric():
    """Every target is checkable: its suite declares its measurement, its metric exists, its rows'
    fields are ones the files carry."""
    from app.measure.bench.suites import SUITES
    for t in TARGETS:
        assert t.measurement in {m.name for m in SUITES[t.suite].measurements}, t
        assert t.metric in targets.METRICS and t.comparison in ("<=", ">=") and t.bound > 0, t


def test_the_shadow_reuse_floor_is_read_at_half_a_footprint_and_the_frame_sizes(tmp_path):
    """The flight target reads floor k=0.5 of the rows at the three frame sizes, never the sample's own
    size (whose larger footprint is no frame's), and reports the worst."""
    floors = {"front": 0.01, "broccolis": 0.002, "cave": 0.0, "back": 0.05}
    rows = [{"scene": s, "look": DEFAULT_LOOK, "method": "accel3", "footprint": size,
             "floor": {"0.25": 0.0, "0.5": f * (2.0 if size == "960x960" else 1.0), "1": 0.9}}
            for s, f in floors.items() for size in ("960x960", "1920x1080", "3840x2160")]
    rows += [{"scene": s, "look": DEFAULT_LOOK, "method": "accel3", "footprint": "192x108",
              "floor": {"0.25": 0.5, "0.5": 0.6, "1": 0.7}} for s in floors]
    write(tmp_path, "shadow-reuse", {"rows": rows})
    t = target("reuse_floor", "shadow-reuse")
    assert line_of(check(tmp_path), t) == ("worst: 0.100 x plain shadow rays' DE (floor) (back, 960x960)", "met")
    rows[3 * 3]["floor"]["0.5"] = 0.5          # back at 960 x 960 over the bound
    write(tmp_path, "shadow-reuse", {"rows": rows})
    assert line_of(check(tmp_path), t)[1] == f"missed by {0.5 / 0.2:.2f}x"
