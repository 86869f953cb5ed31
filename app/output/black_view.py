"""Whether a rendered image came out black, and why, from the frame that was read back anyway: the hit
mask and the colour (`ViewCheck.add` per frame or poster tile, `ViewCheck.warning` at the end).

An image is black where no ray hits the fractal, or where every hit pixel's colour is below half a
step of an 8-bit file (it is written as 0). Shading (shaders/shade.glsl) is
AO x (light 1 x shadow + light 2 + light 3), each light the colour x max(N.L, 0) and no ambient term,
so a black hit pixel has AO 0 (with AO of steps: the view ray used all its steps), or every light
faces away from it, is black, or (light 1) is shadowed. The reason is found on a few of the hit
pixels: their points (eye + depth x ray), the normal from the float64 DE's gradient
(app/model/fractals.py cpu_de), each light's N.L there.
"""

from __future__ import annotations

import numpy as np

from app.model import camera as cam
from app.model.fractals import cpu_de, radii

#: a display value below this is 0 in an 8-bit file
BLACK = 0.5 / 255.0
#: hit pixels kept per frame (tile) for the reason, and in all
SAMPLES_PER_FRAME = 16
SAMPLES = 64
#: a light faces away from the view where it faces away from more than this fraction of the samples
AWAY = 0.9


class ViewCheck:
    """Counts over the frames (or poster tiles) of one image; `warning()` is None unless the whole
    image was seen and came out black."""

    def __init__(self, scene):
        self.scene = scene
        self.pixels = self.hits = self.lit = self.exhausted = 0
        self.points: list[np.ndarray] = []     # (i, j, depth) of some hit pixels, whole-image pixel coordinates

    def add(self, frame, origin: tuple[int, int] = (0, 0)) -> None:
        hit = frame.hit
        self.pixels += hit.size
        if self.lit:
            return                   # not black: nothing more to count
        self.hits += int(hit.sum())
        self.lit += int((frame.color[..., :3][hit] >= BLACK).any(axis=-1).sum())
        if self.lit:
            return
        self.exhausted += int((hit & (frame.steps >= self.scene.params.steps)).sum())
        j, i = np.nonzero(hit)
        pick = np.linspace(0, len(j) - 1, min(len(j), SAMPLES_PER_FRAME)).astype(int)
        self.points.append(np.stack([i[pick] + origin[0], j[pick] + origin[1], frame.depth[j[pick], i[pick]]], -1))

    def warning(self) -> str | None:
        s = self.scene
        if self.pixels < s.width * s.height or self.lit > 0:
            return None
        if self.hits == 0:
            return f"the image is black: no ray hits the fractal: {self._why_no_hit()}"
        return f"the image is black: {self._why_dark()}"

    def _why_no_hit(self) -> str:
        c, s = self.scene.camera, self.scene
        f, r, u = cam.basis(c.eye, c.target, c.up)
        eye = np.asarray(c.eye, np.float64)
        bound = radii(s.fractal, s.params)["uBoundRadius"]
        distance = float(np.linalg.norm(eye))
        if distance > bound:
            # the view's cone (to its corners) against the cone of directions to the ball that holds the set
            half = np.arctan(np.tan(np.radians(c.fov) / 2) * np.hypot(1.0, s.width / s.height))
            to_ball = np.arccos(np.clip(np.dot(f, -eye / distance), -1.0, 1.0))
            if to_ball - np.arcsin(bound / distance) > half:
                return "the camera looks away from it"
        return (f"it lies in view, but every ray misses it or runs out of its {s.params.steps} steps "
                f"(--steps, --alpha)")

    def _why_dark(self) -> str:
        s = self.scene
        if s.ao == "steps" and self.exhausted == self.hits:
            return (f"every hit pixel's ray used all its {s.params.steps} steps, where the ambient occlusion of "
                    f"steps is 0 (--steps, or --ao de)")
        points = np.concatenate(self.points)
        points = points[np.linspace(0, len(points) - 1, min(len(points), SAMPLES)).astype(int)]
        c = s.camera
        dirs = cam.pixel_directions(c.eye, c.target, c.up, c.fov, s.width, s.height, i=points[:, 0], j=points[:, 1])
        p = np.asarray(c.eye, np.float64) + points[:, 2:3] * dirs
        normal = self._normals(p, points[:, 2])
        reasons, unexplained = [], []
        for k, light in enumerate(s.lights):
            to_light = np.asarray(light.position, np.float64) - p
            facing = np.mean(np.einsum("ij,ij->i", normal, to_light) > 0.0)
            if max(light.color) <= 0.0:
                reasons.append((k, "is black"))
            elif facing <= 1.0 - AWAY:
                reasons.append((k, "faces away"))
            elif k == 0 and s.shadows:
                reasons.append((k, "shadows" if facing >= AWAY else "shadows or faces away from"))
            else:
                unexplained.append(k)
        if unexplained:
            return (f"light{'s' if len(unexplained) > 1 else ''} {_names(unexplained)} "
                    f"reach{'' if len(unexplained) > 1 else 'es'} the surface, but its ambient occlusion is 0")
        return _sentence(reasons)

    def _normals(self, p: np.ndarray, t: np.ndarray) -> np.ndarray:
        """The DE's float64 gradient at p, by central differences of a pixel's footprint at distance t (as
        the shader's normal, shaders/shade.glsl calculateNormal), floored at a few hundred ulps of |p|."""
        s = self.scene
        pixel = 2.0 * np.tan(np.radians(s.camera.fov) / 2.0) / s.height
        e = np.maximum(t * pixel, 256 * np.finfo(np.float64).eps * np.maximum(1.0, np.linalg.norm(p, axis=-1)))
        grad = np.stack([cpu_de(s.fractal, p + e[:, None] * axis, s.params) - cpu_de(s.fractal, p - e[:, None] * axis,
                                                                                   s.params)
                         for axis in np.eye(3)], axis=-1)
        length = np.linalg.norm(grad, axis=-1, keepdims=True)
        return grad / np.where(length > 0.0, length, 1.0)


def _names(lights: list[int]) -> str:
    return " and ".join(str(k + 1) for k in lights)


def _sentence(reasons: list[tuple[int, str]]) -> str:
    """'every hit pixel is in light 1's shadow and lights 2 and 3 face away' from (light, what) pairs."""
    parts, by_kind = [], {}
    for k, what in reasons:
        by_kind.setdefault(what, []).append(k)
    for what, lights in by_kind.items():
        several = len(lights) > 1
        if what == "shadows":
            parts.append("every hit pixel is in light 1's shadow")
        elif what == "shadows or faces away from":
            parts.append("light 1 faces away from part of the view and shadows the rest")
        elif what == "faces away":
            parts.append(f"light{'s' if several else ''} {_names(lights)} face{'' if several else 's'} away")
        else:
            parts.append(f"light{'s' if several else ''} {_names(lights)} {'are' if several else 'is'} black")
    return ", ".join(parts[:-1]) + (" and " if len(parts) > 1 else "") + parts[-1]


def black_view_warning(scene, frame) -> str | None:
    """The warning for one rendered frame of the whole image, or None."""
    check = ViewCheck(scene)
    check.add(frame)
    return check.warning()
