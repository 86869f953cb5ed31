"""The viewer in double precision (issue 13): the title names zoom depth, DE and precision, and Eq. 5.3
flies on to a DE of about 1e-12 and back."""

import imgui_bundle  # noqa: F401  (before glfw: the window and the panel share imgui-bundle's libglfw)
import glfw
import numpy as np
import pytest

from app.view import deep_zoom as vdz
from app.gpu.renderer import Renderer

from test_viewer import SIZE, display, hold, open_viewer, window_gl  # noqa: F401  (fixtures)


def test_deep_view_title_and_flight_to_1e12(open_viewer):
    viewer = open_viewer("--scene", "zoom-9", precision="auto")
    assert viewer.renderer.precision == "double"
    assert viewer.panel is not None and viewer.panel.visible    # its double line was drawn (app/view/panel.py)
    assert " double" in viewer.title and "zoom " in viewer.title and "DE " in viewer.title
    reference = Renderer(viewer.ctx, SIZE, SIZE, precision="double")
    try:
        reference.render(viewer.current_scene())
        assert np.array_equal(reference.read().color, viewer.renderer.read().color)
    finally:
        reference.release()
    viewer.nav.speed = 100.0
    for _ in range(60):
        hold(viewer, glfw.KEY_W, 1.0)
    d = viewer.camera_de()
    assert vdz.DOUBLE_MIN_DE <= d < 10 * vdz.DOUBLE_MIN_DE
    viewer.frame()
    assert f"DE {d:.4g}" in viewer.title and " double" in viewer.title
    assert not np.isnan(viewer.renderer.read().depth).any()
    hold(viewer, glfw.KEY_S, 1.0)
    assert viewer.camera_de() > d


@pytest.mark.parametrize("scene,precision", [("zoom-9", "float"), ("front", "auto")])
def test_the_title_names_float_where_float_renders(open_viewer, scene, precision):
    viewer = open_viewer("--scene", scene, precision=precision)
    assert viewer.renderer.precision == "float" and " float" in viewer.title
