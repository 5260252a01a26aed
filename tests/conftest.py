"""Shared fixtures: one renderer per GL backend, the shared meshes, golden options."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
SHARED = ROOT.parent / "shared"
SHARED_MESHES = SHARED / "meshes"
ARTIFACTS = ROOT / "test-artifacts"


def pytest_addoption(parser):
    parser.addoption("--regen-golden", action="store_true", help="rewrite tests/golden/*.png from the current renderer")


@pytest.fixture(scope="session")
def regen_golden(request):
    return request.config.getoption("--regen-golden")


def shared_mesh(name: str) -> Path:
    path = SHARED_MESHES / name
    if not path.exists():
        pytest.skip(f"needs ../shared/meshes/{name}, which is not beside this checkout")
    return path


_renderers: dict[str, object] = {}


def _renderer(backend: str):
    from shadeview import BackendError, Renderer

    if backend not in _renderers:
        try:
            _renderers[backend] = Renderer(backend=backend)
        except BackendError as exc:
            _renderers[backend] = exc
    r = _renderers[backend]
    if isinstance(r, Exception):
        if backend == "osmesa" and os.environ.get("CI"):
            pytest.fail(f"OSMesa must work in CI (.ci/run installs libosmesa6): {r}")
        pytest.skip(f"{backend} backend unavailable here (osmesa needs libosmesa6): {r}")
    return r


@pytest.fixture(params=["egl", "osmesa"])
def renderer(request):
    """A renderer for each backend; OSMesa skips only where libosmesa6 is missing."""
    r = _renderer(request.param)
    with r.current():
        assert r.ctx.error == "GL_NO_ERROR", "GL error left by an earlier test"
    yield r
    with r.current():
        err = r.ctx.error
    assert err == "GL_NO_ERROR", f"GL error after the test: {err}"


@pytest.fixture
def egl_renderer():
    return _renderer("egl")


@pytest.fixture
def osmesa_renderer():
    return _renderer("osmesa")


def pytest_sessionfinish(session, exitstatus):
    for r in _renderers.values():
        if not isinstance(r, Exception):
            r.close()
