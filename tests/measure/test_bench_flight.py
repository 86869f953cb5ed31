"""The flight suite's viewer flight (app/measure/bench/flight.py) at a tiny size on llvmpipe: it
flies, keeps every frame and a summary, and the scale controller acts on slow frames."""

from app.measure.bench import flight
from app.measure.bench.flight import flight_markdown, measure_flight
from app.measure.bench.suites import FLIGHT
from app.view.flight import MIN_SCALE, SETTLE_FRAMES


def test_the_flight_measurement_keeps_each_frame_and_a_summary(gl_context):
    out = {}
    measure_flight(gl_context, FLIGHT.with_overrides(size=(64, 36), frames=40), out, target_ms=1.0)
    assert (out["width"], out["height"], out["target_ms"]) == (64, 36, 1.0)
    assert set(out["scenes"]) == set(FLIGHT.scenes)
    scene = out["scenes"]["front"]
    frames = scene["frames"]
    assert len(frames) == 40 and frames[0]["scale"] == 1.0 and frames[0]["size"] == [64, 36]
    assert all(set(f["passes_ms"]) == {"pass1", "pass2", "pass3"} and f["upscale_ms"] >= 0 for f in frames)
    assert all(0 < f["camera_de"] < frames[0]["camera_de"] for f in frames[1:])   # flying at the bulb
    assert min(f["scale"] for f in frames) < 0.5                   # llvmpipe is far from 1 ms a frame
    streak = 0                                                     # the controller acts on slow frames
    for before, frame in zip([None] + frames, frames):
        slow = frame["frame_ms"] is not None and frame["frame_ms"] > 1.0 and frame["scale"] > MIN_SCALE
        streak = streak + 1 if slow and before and before["scale"] == frame["scale"] else int(slow)
        assert streak <= SETTLE_FRAMES + 1
    assert all(f["wall_ms"] > 0 for f in frames)
    kept = 40 - flight.SETTLE_FRAMES              # the summary leaves out the frames the scale settles in
    assert scene["summary"]["frames"] == kept and scene["refined"]["wall_ms"] > 0
    assert f"| front | {kept} |" in flight_markdown(out)
