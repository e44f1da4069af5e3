"""Shared fixtures."""

import os

import pytest

import snake  # noqa: F401  (first: sets the MUJOCO_GL default before any test module imports mujoco)


@pytest.fixture(scope="session")
def gl() -> None:
    """Skip a render test when no OpenGL context can be made, unless OMNISNAKE_REQUIRE_GL=1 (CI sets it):
    then it fails, so CI really renders."""
    from snake.render import video

    reason = video.gl_unavailable_reason()
    if reason is not None:
        if os.environ.get("OMNISNAKE_REQUIRE_GL") == "1":
            pytest.fail(f"OMNISNAKE_REQUIRE_GL=1 but {reason}")
        pytest.skip(f"{reason} (OMNISNAKE_REQUIRE_GL=1 turns this skip into a failure)")
