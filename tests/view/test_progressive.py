"""Progressive refinement in the viewer (app/view/progressive.py): while nothing moves, jittered frames
accumulate up to --refine samples and the title counts them; any change starts again; once done the
window idles, and the refined image is the still `render --samples N` draws.

What a correct image looks like: the first frame is the plain render; the refined one the same view
with smooth silhouettes and bud edges."""

import dataclasses
import time

import glfw
import numpy as np

from app.gpu.antialias import render_image
from app.model.look import LOOKS, THESIS
from app.gpu.renderer import Renderer
from test_viewer import (POLL_INTERVAL_S, SIZE, FrozenClock, display, hold, open_viewer, press,  # noqa: F401
                         window_gl)

N = 6


def refine_until_done(viewer, limit_s=20.0):
    started = time.monotonic()
    while viewer.refiner.pending():
        assert time.monotonic() - started < limit_s, "refinement did not finish"
        viewer.step()


def test_frames_accumulate_while_still_and_the_title_counts(open_viewer):
    viewer = open_viewer(refine=N)
    assert viewer.frames_rendered == 1 and viewer.refiner.count == 0
    assert f"samples 1/{N}" in viewer.title
    viewer.step()
    assert viewer.refiner.count == 1 and f"samples 1/{N}" in viewer.title
    viewer.step()
    assert viewer.refiner.count == 2 and f"samples 2/{N}" in viewer.title
    refine_until_done(viewer)
    assert viewer.frames_rendered == 1 + N and f"samples {N}/{N}" in viewer.title
    # refined: the still of `render --samples N` of the same view, as the window shows it
    scene = dataclasses.replace(viewer.current_scene(), look=dataclasses.replace(viewer.look, samples=N))
    r = Renderer(viewer.ctx, SIZE, SIZE)
    try:
        still = render_image(r, scene).color
    finally:
        r.release()
    assert np.array_equal(viewer.refiner.acc.read(), still)
    if viewer.panel:
        viewer.panel.visible = False              # the image alone
    shown = viewer.window_pixels().astype(np.int32)
    expected = np.clip(still[..., :3] * 255 + 0.5, 0, 255).astype(np.int32)
    assert np.abs(shown - expected).max() <= 1
    # and then the window idles: no render for a second of the loop
    rendered, started = viewer.frames_rendered, time.monotonic()
    while time.monotonic() - started < 1.0:
        assert not viewer.step()
    assert viewer.frames_rendered == rendered


def test_any_change_starts_the_refinement_again(open_viewer):
    viewer = open_viewer(refine=N)
    for _ in range(3):
        viewer.step()
    assert viewer.refiner.count == 3
    press(viewer, glfw.KEY_H)                   # shadows off: a new view
    assert viewer.frame() and viewer.refiner.count == 0 and f"samples 1/{N}" in viewer.title
    viewer.step()
    assert viewer.refiner.count == 1
    hold(viewer, glfw.KEY_W, 0.05)              # a move: again
    assert viewer.frame() and viewer.refiner.count == 0
    viewer.step()
    assert viewer.refiner.count == 1 and "look artist" in viewer.title
    press(viewer, glfw.KEY_G)                   # the thesis look: again
    assert viewer.look == THESIS and "look thesis" in viewer.title
    assert viewer.frame() and viewer.refiner.count == 0
    press(viewer, glfw.KEY_G)
    assert viewer.look == LOOKS["artist"]


def test_refine_1_is_off(open_viewer):
    viewer = open_viewer(refine=1)
    assert not viewer.refiner.pending() and "samples" not in viewer.title
    assert not viewer.step()


def test_bad_refine_is_one_line(capsys):
    from app.cli import main
    assert main(["view", "--refine", "0"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("mandelbulb: error:") and "--refine" in err[0]


def test_saving_the_scene_files_look_applies_it(open_viewer, tmp_path):
    """A `look` saved into the scene file while the window is open is drawn (and refines again)."""
    import json
    from app.model.params import load_scene
    path = tmp_path / "mine.json"
    d = load_scene("front").to_dict()
    d.pop("look")
    path.write_text(json.dumps(d))
    viewer = open_viewer("--scene", str(path), scene_file=path, refine=N)
    assert viewer.look == LOOKS["artist"]
    d["look"] = "thesis"
    path.write_text(json.dumps(d))
    started = time.monotonic()
    while viewer.look != THESIS:
        assert time.monotonic() - started < 2.0
        viewer.step()
    assert "look thesis" in viewer.title and viewer.refiner.count == 0
