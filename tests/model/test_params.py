import dataclasses
import json
from pathlib import Path

import pytest

from app.model.params import PARAMETERS, SCENE_DIR, Camera, ParameterError, RenderParams, Scene, builtin_scenes, \
    load_scene, scene_from_dict
from helpers import ROOT


def test_thesis_defaults():
    """Section 5.5's defaults, under the thesis' names."""
    names = {p.thesis_name: p.default for p in PARAMETERS.values()}
    assert names["FRACTAL_MAX_RAY_STEPS"] == 50
    assert names["FRACTAL_MAX_ITERATIONS"] == 10
    assert names["FRACTAL_EPSILON_ALPHA"] == 0.001
    assert names["SHADOW_EPSILON_ALPHA"] == 0.05
    assert names["ACCELERATION_BLOCK_SIZE"] == 3
    p = RenderParams()
    assert all(getattr(p, n) == spec.default for n, spec in PARAMETERS.items())


@pytest.mark.parametrize("name,value", [("steps", 0), ("steps", 2.5), ("alpha", 1.0), ("power", "x"),
                                        ("iterations", 65), ("bailout", float("nan")), ("block", 4)])
def test_out_of_range_names_parameter_and_range(name, value):
    with pytest.raises(ParameterError) as e:
        RenderParams(**{name: value})
    assert name in str(e.value)
    assert "\n" not in str(e.value)


def test_builtin_scenes_load():
    assert set(builtin_scenes()) >= {"front", "broccolis", "cave", "back"}
    for name in builtin_scenes():
        s = load_scene(name)
        assert s.name == name and len(s.lights) == 3


def test_scene_round_trip():
    s = load_scene("cave")
    assert scene_from_dict(s.to_dict()) == s


def test_bad_scenes():
    with pytest.raises(ParameterError, match="unknown scene"):
        load_scene("nowhere")
    with pytest.raises(ParameterError, match="unknown key"):
        scene_from_dict({"camrea": {}})
    with pytest.raises(ParameterError, match="parallel"):
        Camera(eye=(0, 0, 3), target=(0, 0, 0), up=(0, 0, 1))
    with pytest.raises(ParameterError, match="width"):
        Scene(width=0)


# -- parameters declared once (issue 11) -----------------------------------------------------------
FULL_SCENES = ROOT / "tests" / "data" / "scenes-full"


def test_render_params_are_the_parameter_table():
    """RenderParams' fields, their order, types and defaults are PARAMETERS' own."""
    fields = dataclasses.fields(RenderParams)
    assert [f.name for f in fields] == list(PARAMETERS)
    for f in fields:
        spec = PARAMETERS[f.name]
        assert f.type is spec.kind and f.default == spec.default and type(f.default) is spec.kind
    with pytest.raises(ParameterError):
        RenderParams(steps=PARAMETERS["steps"].high + 1)


@pytest.mark.parametrize("name", sorted(p.stem for p in FULL_SCENES.glob("*.json")))
def test_builtin_scene_files_store_only_what_differs(name):
    """A built-in scene loads as the same Scene as its complete file of before issue 11
    (tests/data/scenes-full, every key written out), and its file repeats no default: a default
    changed in PARAMETERS reaches the built-in scenes."""
    full = json.loads((FULL_SCENES / f"{name}.json").read_text())
    assert load_scene(name) == scene_from_dict(full, name=name)
    stored = json.loads((SCENE_DIR / f"{name}.json").read_text())
    defaults = Scene().to_dict()
    for key, value in stored.get("params", {}).items():
        assert value != PARAMETERS[key].default, key
    for key, value in stored.get("camera", {}).items():
        assert tuple(value) != tuple(defaults["camera"][key]) if isinstance(value, list) else \
            value != defaults["camera"][key], key
    for key in ("method", "shadows", "width", "height", "lights"):
        if key in stored:
            assert stored[key] != defaults[key], key

