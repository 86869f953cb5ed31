"""Context checks: too old an OpenGL is one sentence naming what was found."""

import pytest

from app.gpu.context import GLError, check_version, describe


class FakeContext:
    version_code = 330
    info = {"GL_RENDERER": "Old GPU", "GL_VERSION": "3.3.0"}


def test_old_gl_is_one_clear_sentence():
    with pytest.raises(GLError) as e:
        check_version(FakeContext())
    message = str(e.value)
    assert "4.3 is required" in message and "3.3" in message and "Old GPU" in message
    assert "\n" not in message


def test_headless_context_is_43_and_named(ctx):
    check_version(ctx)
    assert ctx.version_code >= 430
    assert "OpenGL" in describe(ctx)
