"""Antialiasing (app/gpu/antialias.py): the sample pattern, the accumulation in linear light, posters,
and the error against a 64-sample reference falling with the samples (FLIP, llvmpipe).

What a correct image looks like: the same bulb as without antialiasing, its silhouette and the
buds' edges graded instead of stepped; with 1 sample, the plain render exactly."""

import dataclasses

import numpy as np
import pytest

from app.gpu.antialias import Accumulator, render_image, sample_offsets, strata
from app.output.images import write_frame
from app.model.look import LOOKS, Look
from app.measure.metrics import flip, hit_mask_disagreement
from app.output.poster import render_poster
from app.gpu.renderer import Renderer
from helpers import linear_to_srgb, render, small_scene


def with_look(scene, **kw):
    return dataclasses.replace(scene, look=dataclasses.replace(scene.look or Look(), **kw))


def srgb_to_linear(c):
    c = np.clip(c, 0.0, 1.0)
    return np.where(c >= 0.04045, ((c + 0.055) / 1.055) ** 2.4, c / 12.92)


@pytest.mark.parametrize("n", [4, 9, 16, 12, 7])
def test_box_samples_are_stratified(n):
    """Box: every stratum of the m x n grid holds exactly one sample, inside the pixel."""
    cols, rows = strata(n)
    assert cols * rows == n and rows <= cols and (n != 16 or cols == rows == 4)
    o = sample_offsets(n, "box") + 0.5
    assert np.all((o >= 0) & (o < 1))
    cells = {(int(x * cols), int(y * rows)) for x, y in o}
    assert len(cells) == n


def test_one_sample_is_the_pixel_centre_and_patterns_repeat():
    assert np.array_equal(sample_offsets(1), np.zeros((1, 2)))
    assert np.array_equal(sample_offsets(16), sample_offsets(16))    # posters and tiles agree
    assert not np.array_equal(sample_offsets(16), sample_offsets(16, seed=1))


def test_blackman_harris_samples_follow_the_window():
    """Filter importance sampling: the warped samples' spread is the window's (3 px wide: standard
    deviation 0.1385 x 3 = 0.416 px, support +-1.5 px), each axis centred."""
    o = sample_offsets(4096, "blackman-harris")
    assert np.all(np.abs(o) <= 1.5)
    assert np.allclose(o.mean(axis=0), 0.0, atol=0.01)
    assert np.allclose(o.std(axis=0), 0.1385 * 3.0, atol=0.01)
    # the share inside the pixel's own square is the window's (integrated here), not a 3 px box's 1/9
    x = np.linspace(-1.5, 1.5, 30001)
    u = x / 3.0 + 0.5
    w = 0.35875 - 0.48829 * np.cos(2 * np.pi * u) + 0.14128 * np.cos(4 * np.pi * u) - 0.01168 * np.cos(6 * np.pi * u)
    inside = w[np.abs(x) < 0.5].sum() / w.sum()
    assert abs(np.mean(np.all(np.abs(o) < 0.5, axis=1)) - inside ** 2) < 0.02


def test_one_sample_is_the_plain_render(ctx):
    scene = small_scene("front", (48, 48))
    plain = render(ctx, scene)
    r = Renderer(ctx, 48, 48)
    try:
        frame = render_image(r, with_look(scene, samples=1))
    finally:
        r.release()
    assert np.array_equal(frame.color, plain.color) and np.array_equal(frame.depth, plain.depth)


def test_samples_are_averaged_in_linear_light(ctx):
    """sRGB look, 4 samples: the resolved image is encode(mean(decode(sample))) of the four jittered
    renders, computed here in float64 from each sample read back; alpha is the mean coverage."""
    # exhausted rays missing (the thesis' rule): they are this view's silhouette edges
    scene = dataclasses.replace(with_look(small_scene("broccolis", (40, 40)), srgb=True, samples=4, filter="box"),
                                exhausted="miss")
    r = Renderer(ctx, 40, 40)
    try:
        samples = []
        for dx, dy in sample_offsets(4, "box"):
            r.render(scene, jitter=(dx, dy))
            samples.append(r.read().color.astype(np.float64))
        frame = render_image(r, scene)
    finally:
        r.release()
    linear = np.mean([srgb_to_linear(s[..., :3]) for s in samples], axis=0)
    assert np.abs(frame.color[..., :3] - linear_to_srgb(linear)).max() < 2e-5
    assert np.abs(frame.color[..., 3] - np.mean([s[..., 3] for s in samples], axis=0)).max() < 1e-6
    naive = np.mean([s[..., :3] for s in samples], axis=0)        # averaging display values instead
    assert np.abs(naive - frame.color[..., :3]).max() > 1e-3
    assert np.any((frame.color[..., 3] > 0) & (frame.color[..., 3] < 1))   # edges are graded


def test_a_jittered_sample_keeps_the_acceleration_exact(ctx):
    """Every ray moves by the same offset, so pass 1's blocks keep their geometry: accel against
    classic at a jitter of (0.37, -0.41) px disagrees on no more hits than at the centre (+0.5 %)."""
    base = small_scene("broccolis", (60, 60))
    out = {}
    for jitter in ((0.0, 0.0), (0.37, -0.41)):
        depth = {}
        for method in ("classic", "accel"):
            r = Renderer(ctx, 60, 60)
            try:
                r.render(dataclasses.replace(base, method=method), jitter=jitter)
                depth[method] = r.read().depth
            finally:
                r.release()
        out[jitter] = hit_mask_disagreement(depth["accel"], depth["classic"])
    assert out[(0.37, -0.41)] <= out[(0.0, 0.0)] + 0.5


def test_an_antialiased_poster_equals_the_untiled_render(ctx, tmp_path):
    """90 x 60, 4 samples, in 30 x 30 tiles: the same PNG bytes as the untiled render."""
    scene = with_look(small_scene("front", (90, 60)), samples=4, srgb=True, orbit_trap=True)
    whole = Renderer(ctx, 90, 60)
    try:
        write_frame(render_image(whole, scene), tmp_path / "whole.png")
    finally:
        whole.release()
    tiles = Renderer(ctx, 30, 30)
    try:
        render_poster(tiles, scene, tmp_path / "tiled.png", (30, 30))
    finally:
        tiles.release()
    assert (tmp_path / "tiled.png").read_bytes() == (tmp_path / "whole.png").read_bytes()


def antialiasing_errors(ctx, scene, counts=(1, 4, 16), reference=64):
    """Mean LDR-FLIP of the scene at each sample count against its `reference`-sample render."""
    r = Renderer(ctx, scene.width, scene.height)
    try:
        ref = render_image(r, with_look(scene, samples=reference)).color[..., :3]
        return {n: flip(render_image(r, with_look(scene, samples=n)).color[..., :3], ref) for n in counts}
    finally:
        r.release()


@pytest.mark.parametrize("filter_name", ["blackman-harris", "box"])
def test_error_against_64_samples_falls_with_the_samples(ctx, filter_name):
    """FLIP against a 64-sample render of the same filter, broccolis (fine buds) at 64 x 64, the
    default look: each step 1 -> 4 -> 16 samples lowers it by more than 15 % (measured here:
    blackman-harris 0.106, 0.075, 0.032; box 0.101, 0.059, 0.028)."""
    scene = small_scene("broccolis", (64, 64))
    scene = dataclasses.replace(scene, look=dataclasses.replace(LOOKS["artist"], filter=filter_name))
    e = antialiasing_errors(ctx, scene)
    assert e[4] < 0.85 * e[1] and e[16] < 0.85 * e[4], e
    assert e[1] > 0.02        # one sample is visibly aliased against the reference


def test_accumulator_counts_and_resets(ctx):
    r = Renderer(ctx, 16, 16)
    acc = Accumulator(r, 16, 16, srgb=False)
    try:
        scene = small_scene("front", (16, 16))
        r.render(scene)
        for _ in range(3):
            acc.add(r.color_texture)
        acc.resolve()
        assert acc.count == 3 and np.allclose(acc.read(), r.read().color, atol=1e-6)
        acc.reset()
        assert acc.count == 0
    finally:
        acc.release()
        r.release()
