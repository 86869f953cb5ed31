"""Antialiasing: stratified, jittered subpixel samples, each a full render, averaged on the GPU.

Pattern: the pixel's square is cut into an m x n grid of strata (m the largest divisor of N up to
sqrt(N), so a square N gets a square grid), one uniformly jittered point per stratum, from a fixed
seed: the same N gives the same offsets, so a poster's tiles and an untiled render agree.

Filter: the points are warped through the reconstruction filter's inverse CDF, one axis at a time
(filter importance sampling, Ernst et al. 2006), so every sample has weight 1/N and the image is the
plain mean; the warp is monotone, so the strata stay strata. `blackman-harris` (the default) is the
4-term Blackman-Harris window, 3 px wide (radius 1.5 px, standard deviation 0.42 px): a fractal has
detail at every scale, and a box (width 1 px, sd 0.29 px) passes the detail above the pixel's
Nyquist limit as jaggies and moire, where the window's sidelobes are below -90 dB; its cost is a
slightly softer image. `box` averages over the pixel's own square.

Each sample is the whole image rendered with every ray moved by the sample's offset
(`Renderer.render(jitter=...)`, uJitter in shaders/camera.glsl): all passes run unchanged, so the
acceleration, the shadows and the poster tiling hold for every sample. The sum is kept in an
RGBA32F texture (shaders/accumulate.comp; linear light where the look is sRGB) and resolved by
shaders/resolve.comp. One sample is the pixel centre, the image the renderer always drew.
"""

from __future__ import annotations

import contextlib
import math

import moderngl
import numpy as np

from ..model.look import FILTERS, look_of

#: seed of the sample pattern (fixed: the same image every time)
PATTERN_SEED = 20061
BLACKMAN_HARRIS = (0.35875, 0.48829, 0.14128, 0.01168)
#: filter widths in pixels
FILTER_WIDTH = {"box": 1.0, "blackman-harris": 3.0}
LOCAL_SIZE = 8


def strata(n: int) -> tuple[int, int]:
    """(columns, rows) of the stratified grid of n samples: rows the largest divisor <= sqrt(n)."""
    rows = max(d for d in range(1, math.isqrt(n) + 1) if n % d == 0)
    return n // rows, rows


def _inverse_cdf(filter_name: str, u: np.ndarray) -> np.ndarray:
    """Offsets in pixels whose distribution is the filter's (one axis), from u uniform in [0, 1)."""
    width = FILTER_WIDTH[filter_name]
    if filter_name == "box":
        return (u - 0.5) * width
    x = np.linspace(0.0, 1.0, 4097)
    a0, a1, a2, a3 = BLACKMAN_HARRIS
    w = a0 - a1 * np.cos(2 * np.pi * x) + a2 * np.cos(4 * np.pi * x) - a3 * np.cos(6 * np.pi * x)
    cdf = np.concatenate([[0.0], np.cumsum((w[1:] + w[:-1]) / 2.0)])
    cdf /= cdf[-1]
    return (np.interp(u, cdf, x) - 0.5) * width


def sample_offsets(n: int, filter_name: str = "blackman-harris", seed: int = PATTERN_SEED) -> np.ndarray:
    """(n, 2) subpixel offsets in pixels (x right, y down); n = 1 is the pixel centre (0, 0)."""
    if filter_name not in FILTERS:
        raise ValueError(f"filter must be one of {FILTERS}, got {filter_name!r}")
    if n == 1:
        return np.zeros((1, 2))
    cols, rows = strata(n)
    rng = np.random.default_rng(seed)
    i, j = np.meshgrid(np.arange(cols), np.arange(rows), indexing="xy")
    u = (i.ravel() + rng.random(n)) / cols
    v = (j.ravel() + rng.random(n)) / rows
    # strata in a shuffled order, so that every prefix (the viewer's refinement so far) is spread
    # over the pixel rather than one row of strata
    order = rng.permutation(n)
    return np.stack([_inverse_cdf(filter_name, u[order]), _inverse_cdf(filter_name, v[order])], axis=1)


def texture_image(texture: moderngl.Texture, width: int, height: int) -> np.ndarray:
    """An RGBA32F texture as (H, W, 4) float32, row 0 at the top."""
    a = np.frombuffer(texture.read(), dtype="f4").reshape(height, width, 4)
    return np.ascontiguousarray(a[::-1])


class Accumulator:
    """The running sum of samples of one size on the GPU, and its resolved image (`color_texture`,
    laid out as the renderer's: framebuffer rows bottom-up)."""

    def __init__(self, renderer, width: int, height: int, srgb: bool):
        self.renderer, self.ctx = renderer, renderer.ctx
        self.width, self.height, self.srgb = width, height, srgb
        self.count = 0
        self.sum_texture = self.ctx.texture((width, height), 4, dtype="f4")
        self.color_texture = self.ctx.texture((width, height), 4, dtype="f4")
        for t in (self.sum_texture, self.color_texture):
            t.filter = (moderngl.NEAREST, moderngl.NEAREST)
        defines = {"SRGB_OUTPUT": srgb}
        self._add = renderer.program({"compute_shader": "accumulate.comp"}, defines)
        self._resolve = renderer.program({"compute_shader": "resolve.comp"}, defines)

    def _groups(self):
        return math.ceil(self.width / LOCAL_SIZE), math.ceil(self.height / LOCAL_SIZE)

    def add(self, sample: moderngl.Texture) -> None:
        """Add one sample (the renderer's colour texture after a render)."""
        glo = self._add.glo
        sample.bind_to_image(0, read=True, write=False)
        self.sum_texture.bind_to_image(1, read=True, write=True)
        glo["uSize"].value = (self.width, self.height)
        glo["uFirst"].value = self.count == 0
        glo.run(*self._groups())
        self.ctx.memory_barrier()
        self.count += 1

    def resolve(self) -> moderngl.Texture:
        """The mean of the samples so far into color_texture (returned)."""
        glo = self._resolve.glo
        self.sum_texture.bind_to_image(1, read=True, write=False)
        self.color_texture.bind_to_image(2, read=False, write=True)
        glo["uSize"].value = (self.width, self.height)
        glo["uCount"].value = float(max(self.count, 1))
        glo.run(*self._groups())
        self.ctx.memory_barrier()
        return self.color_texture

    def reset(self) -> None:
        self.count = 0

    def read(self) -> np.ndarray:
        """The resolved image, (H, W, 4) float32, row 0 at the top."""
        return texture_image(self.color_texture, self.width, self.height)

    def release(self) -> None:
        for t in (self.sum_texture, self.color_texture):
            t.release()


@contextlib.contextmanager
def drawn(renderer, scene, origin=None, progress=None, at_nearest=None):
    """Draw the scene's image with its look's samples on the GPU; yields the texture that holds its
    colour (the renderer's colour texture for 1 sample, else the samples' resolved mean; rows
    bottom-up), valid inside the block. at_nearest() is called while the renderer's march texture
    holds the sample nearest the pixel centre, whose depth and steps the image keeps. progress(fraction)
    after each sample (or each tile of a single render). The block reads the image back: synchronously
    (render_image) or into a ring of buffers (app/gpu/readback.py)."""
    look = look_of(scene)
    if look.samples == 1:
        renderer.render(scene, progress=progress, origin=origin)
        if at_nearest is not None:
            at_nearest()
        yield renderer.color_texture
        return
    offsets = sample_offsets(look.samples, look.filter)
    nearest = int(np.argmin(np.hypot(offsets[:, 0], offsets[:, 1])))
    acc = Accumulator(renderer, renderer.width, renderer.height, look.srgb)
    try:
        for k, (dx, dy) in enumerate(offsets):
            renderer.render(scene, origin=origin, jitter=(float(dx), float(dy)))
            acc.add(renderer.color_texture)
            if k == nearest and at_nearest is not None:
                at_nearest()
            if progress is not None:
                renderer.ctx.finish()
                progress((k + 1) / len(offsets))
        yield acc.resolve()
    finally:
        acc.release()


def render_image(renderer, scene, origin=None, progress=None):
    """The scene's image as a Frame, with its look's samples: one render for 1 sample, else N
    jittered renders averaged (colour), with depth and steps of the sample nearest the pixel centre.
    progress(fraction) after each sample (or each tile of a single render)."""
    nearest = []
    with drawn(renderer, scene, origin, progress, at_nearest=lambda: nearest.append(renderer.read())) as colour:
        frame = nearest[0]
        if colour is not renderer.color_texture:
            frame.color = texture_image(colour, renderer.width, renderer.height)
    return frame
