"""Scenes and scene files. A scene (`Scene`) is a camera, three lights, the render parameters
(app/model/parameters.py, whose names are also importable from here) and how to draw them; scene
files are JSON and store only what differs from these defaults.
"""

from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from app.model.parameters import BLOCK_SIZES, METHODS, PARAMETERS, PIXEL_WORK_GROUP, WORK_GROUP, \
    Parameter, ParameterError, RenderParams, bound_radius, parameter_table_markdown, short_repr  # noqa: F401 (importable here)

from app.model.fractals import FRACTALS
from app.model.look import look_from_json
from app.model.shading import (DEFAULT_AO, DEFAULT_EXHAUSTED, DEFAULT_SHADOW_RAYS, check_ao, check_exhausted,
                                check_refine_hits, check_shadow_rays)

SCENE_DIR = Path(__file__).parent / "scenes"



@dataclass
class Light:
    position: tuple[float, float, float]
    color: tuple[float, float, float]


def _default_lights():
    return [Light((2.0, -3.0, 4.0), (1.0, 0.93, 0.8)),      # light1: casts the shadow
            Light((-4.0, -2.0, 1.0), (0.20, 0.25, 0.35)),  # light2: weak fill
            Light((0.0, 3.0, -4.0), (0.15, 0.12, 0.09))]  # light3: weak rim


@dataclass
class Camera:
    eye: tuple[float, float, float] = (0.0, 0.0, 3.0)
    target: tuple[float, float, float] = (0.0, 0.0, 0.0)
    up: tuple[float, float, float] = (0.0, 1.0, 0.0)
    fov: float = 45.0   # vertical field of view, degrees

    def __post_init__(self):
        for name in ("eye", "target", "up"):
            setattr(self, name, parse_vector(getattr(self, name), name))
        try:
            if isinstance(self.fov, bool):
                raise TypeError
            self.fov = float(self.fov)
        except (TypeError, ValueError, OverflowError):
            raise ParameterError(f"fov must be a number of degrees in (0, 179], got {short_repr(self.fov)}")
        if not (0.0 < self.fov <= 179.0):
            raise ParameterError(f"fov must be in (0, 179] degrees, got {self.fov}")
        f = np.subtract(self.target, self.eye)
        if np.linalg.norm(f) == 0.0:
            raise ParameterError("eye and target must differ")
        if np.linalg.norm(np.cross(f, self.up)) <= 1e-9 * np.linalg.norm(f) * np.linalg.norm(self.up):
            raise ParameterError("up must not be parallel to the view direction (target - eye)")


@dataclass
class Scene:
    name: str = "custom"
    description: str = ""
    camera: Camera = field(default_factory=Camera)
    lights: list[Light] = field(default_factory=_default_lights)
    params: RenderParams = field(default_factory=RenderParams)
    method: str = "accel"
    shadows: bool = True
    width: int = 960
    height: int = 960
    fractal: str = "mandelbulb"     # shaders/fractals/NAME.glsl (app/model/fractals.py)
    ao: str = DEFAULT_AO                  # app/model/shading.py: AO_MODES
    exhausted: str = DEFAULT_EXHAUSTED    # app/model/shading.py: EXHAUSTED_RULES
    refine_hits: bool = False             # app/model/shading.py
    shadow_rays: str = DEFAULT_SHADOW_RAYS   # app/model/shading.py: SHADOW_RAYS
    look: object = None   # app/model/look.py's Look (shading features, antialiasing); None: the thesis look

    def __post_init__(self):
        check_ao(self.ao)
        check_exhausted(self.exhausted)
        check_refine_hits(self.refine_hits)
        check_shadow_rays(self.shadow_rays)
        if self.fractal not in FRACTALS:
            raise ParameterError(f"fractal must be one of {', '.join(FRACTALS)}, got {short_repr(self.fractal)}")
        if self.method not in METHODS:
            raise ParameterError(f"method must be one of {', '.join(METHODS)}, got {self.method!r}")
        if not isinstance(self.shadows, bool):      # "false" from a scene file would be truthy
            raise ParameterError(f"shadows must be true or false, got {self.shadows!r}")
        for name in ("width", "height"):
            v = getattr(self, name)
            if not isinstance(v, int) or isinstance(v, bool) or not (1 <= v <= 16384):
                raise ParameterError(f"{name} must be an integer in [1, 16384], got {v!r}")
        if len(self.lights) != 3:
            raise ParameterError("a scene has exactly 3 lights (light 1 casts the shadow)")

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), indent=2) + "\n"


def parse_vector(value, name: str) -> tuple[float, float, float]:
    """'x,y,z' or a 3-sequence -> tuple of 3 finite floats, else ParameterError naming `name`."""
    parts = value.split(",") if isinstance(value, str) else value
    try:
        if any(isinstance(x, bool) for x in parts):
            raise TypeError
        v = tuple(float(x) for x in parts)
    except (TypeError, ValueError, OverflowError):
        v = ()
    if len(v) != 3 or not all(math.isfinite(x) for x in v):
        raise ParameterError(f"{name} must be three finite numbers 'x,y,z', got {short_repr(value)}")
    return v


SCENE_KEYS = ("name", "description", "camera", "lights", "params", "method", "shadows", "width", "height", "fractal",
              "look", "ao", "exhausted", "refine_hits", "shadow_rays")
CAMERA_KEYS = ("eye", "target", "up", "fov")
LIGHT_KEYS = ("position", "color")


def _number(value, what: str):
    """A JSON number (not true/false, not a string), else ParameterError."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ParameterError(f"{what} must be a number, got {short_repr(value)}")
    return value


def _vector(value, what: str) -> tuple[float, float, float]:
    """A JSON array of three finite numbers, else ParameterError."""
    if not isinstance(value, (list, tuple)) or len(value) != 3:
        raise ParameterError(f"{what} must be an array of three numbers, got {short_repr(value)}")
    for x in value:
        _number(x, what)
    return parse_vector(value, what)


def _object(value, what: str, known: tuple[str, ...]) -> dict:
    """A JSON object with no keys but `known`, else ParameterError."""
    if not isinstance(value, dict):
        raise ParameterError(f"{what} must be a JSON object, got {short_repr(value)}")
    unknown = sorted(set(value) - set(known))
    if unknown:
        raise ParameterError(f"unknown key {short_repr(unknown[0])} in {what} (known: {', '.join(known)})")
    return value


def _light(value, what: str) -> Light:
    d = _object(value, what, LIGHT_KEYS)
    missing = [key for key in LIGHT_KEYS if key not in d]
    if missing:
        raise ParameterError(f"{what} needs {' and '.join(missing)} (three numbers each)")
    color = _vector(d["color"], f"{what} color")
    if min(color) < 0.0:
        raise ParameterError(f"{what} color must not be negative, got {short_repr(d['color'])}")
    return Light(_vector(d["position"], f"{what} position"), color)


def scene_from_dict(d: dict, name: str = "custom") -> Scene:
    """A Scene from a scene file's JSON object. Every key and value is checked; a wrong one is one
    ParameterError sentence that names it (never a Python message)."""
    try:
        return _scene_from_dict(d, name)
    except ParameterError as e:
        raise ParameterError(f"scene {short_repr(name)}: {e}") from None


def _scene_from_dict(d, name: str) -> Scene:
    d = _object(d, "the file", SCENE_KEYS)
    kw = {}
    for key in ("name", "description", "method", "fractal", "ao", "exhausted", "shadow_rays"):
        if key in d:
            if not isinstance(d[key], str):
                raise ParameterError(f"{key} must be a string, got {short_repr(d[key])}")
            kw[key] = d[key]
    if "name" in kw and (kw["name"] in ("", ".", "..") or any(c in kw["name"] for c in "/\\\0")):
        raise ParameterError(f"name {short_repr(kw['name'])} cannot name a file (the default output is NAME.png)")
    if "camera" in d:
        c = _object(d["camera"], "camera", CAMERA_KEYS)
        values = {k: _vector(c[k], f"camera {k}") for k in ("eye", "target", "up") if k in c}
        if "fov" in c:
            values["fov"] = _number(c["fov"], "camera fov")
        kw["camera"] = Camera(**values)
    if "lights" in d:
        lights = d["lights"]
        if not isinstance(lights, (list, tuple)) or len(lights) != 3:
            raise ParameterError(f"lights must be an array of exactly 3 lights (light 1 casts the shadow), "
                                 f"got {short_repr(lights)}")
        kw["lights"] = [_light(light, f"light {k + 1}") for k, light in enumerate(lights)]
    if "params" in d:
        params = _object(d["params"], "params", tuple(PARAMETERS))
        kw["params"] = RenderParams(**{k: _number(v, k) for k, v in params.items()})
    for key in ("shadows", "width", "height", "refine_hits"):
        if key in d:
            kw[key] = d[key]
    if "look" in d:
        kw["look"] = look_from_json(d["look"])
    return Scene(name=kw.pop("name", name), **kw)


def builtin_scenes() -> list[str]:
    return sorted(p.stem for p in SCENE_DIR.glob("*.json"))


#: a scene file is a few hundred bytes; a bigger one is not one (and is not read into memory)
MAX_SCENE_FILE_BYTES = 1 << 20


def load_scene(name_or_path: str) -> Scene:
    """A built-in scene by name (front, broccolis, cave, back) or a scene file by path."""
    shown = short_repr(str(name_or_path))
    try:
        path = Path(name_or_path)
        if not path.suffix and not path.exists():
            path = SCENE_DIR / f"{name_or_path}.json"
            if not path.exists():
                raise ParameterError(f"unknown scene {shown}: built-in scenes are "
                                     f"{', '.join(builtin_scenes())}, or give a path to a .json scene file")
        if path.is_dir():
            raise ParameterError(f"scene file {shown} is a folder")
        if path.exists() and not path.is_file():
            raise ParameterError(f"scene file {shown} is not a regular file")
        with open(path, "rb") as f:
            data = f.read(MAX_SCENE_FILE_BYTES + 1)
        if len(data) > MAX_SCENE_FILE_BYTES:
            raise ParameterError(f"scene file {shown} is larger than {MAX_SCENE_FILE_BYTES >> 20} MiB: "
                                 f"not a scene file")
        d = json.loads(data.decode("utf-8"))
    except ParameterError:
        raise
    except FileNotFoundError:
        raise ParameterError(f"scene file {shown} does not exist") from None
    except UnicodeDecodeError as e:
        raise ParameterError(f"scene file {shown} is not UTF-8 text (byte {e.start}): not a scene file") from None
    except json.JSONDecodeError as e:
        raise ParameterError(f"scene file {shown} is not readable JSON: {e}") from None
    except RecursionError:
        raise ParameterError(f"scene file {shown} is not readable JSON: nested too deeply") from None
    except OSError as e:
        raise ParameterError(f"scene file {shown} cannot be read: {e.strerror or e}") from None
    except ValueError as e:               # a NUL character in the path
        raise ParameterError(f"scene file {shown} cannot be read: {e}") from None
    return scene_from_dict(d, name=path.stem)

