"""app/measure/bench/shadow_reuse.py on llvmpipe at 32 x 32: the float64 model counts the shadow DE
evaluations the renderer counts, each row's floor grows with delta, and the table has a row per view and
frame size and one per view checked against the renderer."""

import dataclasses

import pytest

from app.measure.bench.shadow_reuse import K, measure_shadow_reuse, shadow_reuse_markdown
from app.measure.bench.suites import SHADOW_REUSE


def test_the_model_counts_what_the_renderer_marches(gl_context):
    m = dataclasses.replace(SHADOW_REUSE, scenes=("front", "cave"), size=(32, 32), footprints=((960, 960),))
    out = {}
    measure_shadow_reuse(gl_context, m, out)
    rows = out["rows"]
    assert [(r["scene"], r["footprint"]) for r in rows] == [(s, f) for s in ("front", "cave")
                                                            for f in ("32x32", "960x960")]
    for r in rows:
        floors = [r["floor"][f"{k:g}"] for k in K]
        assert r["lit_facing"] > 20 and r["shadow_evaluations"] > 0
        assert floors == sorted(floors) and floors[-1] < 1.0
        assert 0.0 < r["near_field_share"] < 1.0
        if r["footprint"] == "32x32":
            # within 2 %: the GPU's float normal and DE against the model's float64 ones
            assert r["shadow_de_per_pixel"] == pytest.approx(r["gpu_shadow_de_per_pixel"], rel=0.02)
            assert floors[-1] > 0.0
        else:
            assert "gpu_shadow_de_per_pixel" not in r
    table = shadow_reuse_markdown(out)
    assert table.count("\n| front | artist | accel3 | ") == 3 and "| cave | artist | accel3 | 960x960 |" in table
