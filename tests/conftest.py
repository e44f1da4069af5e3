"""Shared fixtures."""

import os

import pytest


@pytest.fixture(scope="session")
def gl() -> None:
    """Skip a render test when no OpenGL context can be made, unless OMNISNAKE_REQUIRE_GL=1 (CI sets it):
    then it fails, so CI really renders."""
    from snake import video

    if not video.gl_available():
        if os.environ.get("OMNISNAKE_REQUIRE_GL") == "1":
            pytest.fail(f"OMNISNAKE_REQUIRE_GL=1 but no OpenGL context can be made: {video.GL_FIX_HINT}")
        pytest.skip("no OpenGL context (OMNISNAKE_REQUIRE_GL=1 turns this skip into a failure)")
