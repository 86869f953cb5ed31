"""The flight's scale controller (app/view/flight.py) without GL: slow frames lower the render scale, fast
ones raise it, and a view of steady cost settles on one scale within the target."""

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from app.view.flight import (GARBAGE_TIMER_MS, MIN_SCALE, RAISE_BELOW, SETTLE_FRAMES, ScaleController,
                        frame_time_ms, ladder_scale, reduced_size)


def fly(controller, cost, frames):
    """Feed `frames` frames whose time is cost(scale); returns the scales used, frame by frame."""
    scales = []
    for _ in range(frames):
        scales.append(controller.scale)
        controller.update(cost(controller.scale))
    return scales


def steps(scales):
    """Ladder indices k (scale 2^(-k/8)) of the distinct scales, in order."""
    out = []
    for s in scales:
        k = round(-8 * math.log2(s))
        if not out or out[-1] != k:
            out.append(k)
    return out


def test_slow_frames_lower_the_scale_to_meet_the_target():
    """40 ms at full size with a 16 ms target: the next frame is drawn at 2^(-7/8) = 0.545 of the width,
    the ladder step below sqrt(0.85 x 16 / 40) = 0.583, where the time is 40 x 0.545^2 = 11.9 ms."""
    c = ScaleController(16.0)
    assert c.scale == 1.0
    assert c.update(40.0) == pytest.approx(ladder_scale(7)) == pytest.approx(0.5453, abs=1e-4)
    assert fly(c, lambda s: 40.0 * s * s, 20) == [ladder_scale(7)] * 20     # on target: kept


def test_after_a_change_the_next_measurements_are_not_acted_on():
    """A renderer may report an earlier frame's timings (a timer ring): the SETTLE_FRAMES measurements
    after a change may still be of the old size, and a slow one of them does not step down again."""
    c = ScaleController(16.0)
    c.update(40.0)
    for _ in range(SETTLE_FRAMES):
        assert c.update(40.0) == ladder_scale(7)          # stale: the full-size frame's time
    assert c.update(40.0) == ladder_scale(14)             # a real slow frame at 0.545: down again


def test_a_frame_just_over_the_target_steps_down_and_fast_frames_climb_back_a_few_steps_at_a_time():
    c = ScaleController(16.0)
    c.update(16.1)
    assert c.scale == ladder_scale(1)
    fly(c, lambda s: 1000.0, 40)
    assert c.scale == MIN_SCALE                                    # never below the ladder's end
    scales = fly(c, lambda s: 0.5, 5 * (SETTLE_FRAMES + 1))        # a trivial view: 0.5 ms
    assert steps(scales) == [32, 29, 26, 23, 20, 17]               # 3 steps per measurement acted on
    fly(c, lambda s: 0.5, 30)
    assert c.scale == 1.0                                          # and never above full size


def test_frames_inside_the_band_keep_the_scale():
    """Between RAISE_BELOW x target and the target nothing changes (the hysteresis)."""
    c = ScaleController(20.0)
    c.update(30.0)
    fly(c, lambda s: 15.0, SETTLE_FRAMES)
    s = c.scale
    for ms in (RAISE_BELOW * 20.0 + 0.01, 15.0, 19.99, 20.0):
        assert c.update(ms) == s


def test_time_is_the_gpu_sum_or_the_wall_time_where_a_timer_is_garbage():
    assert frame_time_ms({"pass1": 1.0, "pass2": 2.5, "pass3": 0.5}, 9.0) == 4.0
    assert frame_time_ms({"pass1": 1.0, "pass2": GARBAGE_TIMER_MS + 0.97}, 9.0) == 9.0
    assert frame_time_ms({}, 9.0) is None                          # no timings yet: nothing known
    c = ScaleController(16.0)
    assert c.update(None) == 1.0


def test_reduced_size_rounds_and_keeps_a_pixel():
    assert reduced_size(3840, 2160, 0.5) == (1920, 1080)
    assert reduced_size(3840, 2160, ladder_scale(3)) == (2961, 1666)
    assert reduced_size(3, 1, MIN_SCALE) == (1, 1)


@settings(max_examples=300, deadline=None)
@given(per_pixel_ms=st.floats(0.5, 400.0), fixed_ms=st.floats(0.0, 5.0), target=st.floats(8.0, 50.0),
       noise=st.lists(st.floats(-0.05, 0.05), min_size=90, max_size=90))
def test_a_view_of_steady_cost_settles_without_flipping_between_scales(per_pixel_ms, fixed_ms, target, noise):
    """A frame costs fixed + per_pixel x scale^2 ms (fixed + per_pixel at full size), measured with up to
    5 % noise. After 40 frames the scale never goes up again (no flipping between two sizes), no more
    than SETTLE_FRAMES + 1 frames in a row are over the target at one scale (above the smallest), and
    the scale it ends on is within the target without noise (unless even the smallest scale is not)."""
    c = ScaleController(target)
    times = []

    def cost(s):
        times.append((fixed_ms + per_pixel_ms * s * s) * (1 + noise[len(times)]))
        return times[-1]

    scales = fly(c, cost, 90)
    late = scales[40:]
    assert all(a >= b for a, b in zip(late, late[1:]))
    run = 0
    for i in range(len(scales)):
        slow = times[i] > target and scales[i] > MIN_SCALE
        run = run + 1 if slow and i and scales[i] == scales[i - 1] else int(slow)
        assert run <= SETTLE_FRAMES + 1
    s = scales[-1]
    assert s == MIN_SCALE or fixed_ms + per_pixel_ms * s * s <= target
