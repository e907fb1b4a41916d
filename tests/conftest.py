"""Shared fixtures: one headless EGL context for the suite (Mesa llvmpipe is enough),
with the GL error flag checked before and after every test that uses it."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
SHARED = REPO.parent / "shared"
EXTERNAL = SHARED / "external"

# Tests marked ``external`` read ../shared/external and skip when it is absent. CI has it
# beside the clone, so .ci/run sets SIMPLUGIN_REQUIRE_EXTERNAL=1 and such a skip fails
# the run instead of passing unseen; the summary always says how many ran (issue 17).
REQUIRE_EXTERNAL = os.environ.get("SIMPLUGIN_REQUIRE_EXTERNAL") == "1"
_external = {"ran": 0, "skipped": []}


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    outcome = yield
    rep = outcome.get_result()
    if item.get_closest_marker("external") is None:
        return
    if rep.skipped:
        _external["skipped"].append(item.nodeid)
        if REQUIRE_EXTERNAL:
            reason = rep.longrepr[2] if isinstance(rep.longrepr, tuple) else rep.longrepr
            rep.outcome = "failed"
            rep.longrepr = (
                f"{item.nodeid} skipped ({reason}), but SIMPLUGIN_REQUIRE_EXTERNAL=1: "
                f"the real data must be at {EXTERNAL}"
            )
    elif rep.when == "call":
        _external["ran"] += 1


def pytest_terminal_summary(terminalreporter):
    skipped = _external["skipped"]
    terminalreporter.write_line(
        f"external data ({EXTERNAL}, {'present' if EXTERNAL.is_dir() else 'ABSENT'}): "
        f"{_external['ran']} tests ran on it, {len(skipped)} skipped"
    )
    for nodeid in skipped:
        terminalreporter.write_line(f"  skipped for want of external data: {nodeid}")


@pytest.fixture(scope="session")
def gl_handle():
    from simplugin.render.context import create_egl

    handle = create_egl()
    yield handle
    handle.release()


@pytest.fixture
def ctx(gl_handle):
    ctx = gl_handle.ctx
    # make the shared context current again: a test that ran a command in this process
    # (main(["render", ...])) made its own EGL context current and released it, and GL
    # calls then go nowhere (glGetError reads GL_INVALID_OPERATION)
    ctx.__enter__()
    assert ctx.error == "GL_NO_ERROR", "GL error flag set before the test"
    yield ctx
    err = ctx.error
    assert err == "GL_NO_ERROR", f"GL error after the test: {err}"
