"""Shared fixtures: one headless GL context for the whole run (EGL, llvmpipe on CI), checked for
GL errors around every test that uses it; the --regen-golden flag; seeded randomness. Helpers that
tests import are in tests/helpers.py."""

from __future__ import annotations

import shutil

import numpy as np
import pytest

from app.gpu.context import headless_context
from app.gpu.shaders import SHADER_DIR


def pytest_addoption(parser):
    parser.addoption("--regen-golden", action="store_true",
                     help="rewrite the golden images in captures/golden/ instead of comparing")


@pytest.fixture(scope="session")
def gl_context():
    ctx = headless_context()
    yield ctx
    ctx.release()


@pytest.fixture
def ctx(gl_context):
    gl_context.error  # clear any stale error
    yield gl_context
    assert gl_context.error == "GL_NO_ERROR"


@pytest.fixture
def shader_copy(tmp_path):
    """A scratch copy of shaders/ to break, extend with probe files, or hot-reload."""
    root = tmp_path / "shaders"
    shutil.copytree(SHADER_DIR, root)
    return root


@pytest.fixture
def rng():
    return np.random.default_rng(12345)


@pytest.fixture(autouse=True)
def _raise_on_numpy_errors():
    with np.errstate(all="raise"):
        yield
