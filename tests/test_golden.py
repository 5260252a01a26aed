"""Golden-image regressions of the project's meshes and the shared models.

These guard against unintended change only; correctness is proven against the
float64 reference elsewhere. Tolerance: a pixel differs when any channel is
off by more than 3/255; a case fails when more than 0.5 % of pixels differ or
any pixel is off by more than 64/255. A failure writes actual, expected and a
10x amplified diff to test-artifacts/golden/. ``pytest --regen-golden``
rewrites the references.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from conftest import ARTIFACTS, ROOT, SHARED_MESHES
from shadeview import Scene, load_mesh
from shadeview.writers import to_uint8

GOLDEN = Path(__file__).parent / "golden"
PIXEL_TOL = 3
SHARE_TOL = 0.005
MAX_TOL = 64
SIZE = 96

PROJECT = ["icosphere-3.obj", "uvsphere-32x16.obj", "torus-48x24.obj", "cube.obj"]
SHARED = ["stanford-bunny.obj", "fandisk.obj", "spot.obj", "teapot.obj", "suzanne.obj", "cow.obj"]
CASES = [(m, s) for m in PROJECT + SHARED for s in ("flat", "gouraud", "phong")]


def _mesh_path(name):
    if name in PROJECT:
        return ROOT / "meshes" / name, "file"
    path = SHARED_MESHES / name
    if not path.exists():
        pytest.skip(f"needs ../shared/meshes/{name}, which is not beside this checkout")
    return path, "angle"


_loaded: dict = {}


@pytest.mark.parametrize("name, shading", CASES)
def test_golden(egl_renderer, regen_golden, name, shading):
    path, normals = _mesh_path(name)
    if name not in _loaded:
        _loaded[name] = Scene.from_mesh(load_mesh(path, normals=normals)).with_overrides(width=SIZE, height=SIZE)
    actual = to_uint8(egl_renderer.render(_loaded[name], shading))
    ref_path = GOLDEN / f"{Path(name).stem}-{shading}.png"
    if regen_golden:
        GOLDEN.mkdir(exist_ok=True)
        Image.fromarray(actual).save(ref_path)
        return
    assert ref_path.exists(), f"no golden image {ref_path.name}; run pytest --regen-golden"
    problem = compare_golden(actual, ref_path, ARTIFACTS / "golden")
    if problem:
        pytest.fail(problem)


def compare_golden(actual: np.ndarray, ref_path: Path, out: Path) -> str | None:
    """None when within tolerance; else a message, with the three pictures written to ``out``."""
    expected = np.asarray(Image.open(ref_path).convert("RGB"))
    if expected.shape != actual.shape:
        return f"{ref_path.stem}: size {actual.shape[:2]} != golden {expected.shape[:2]}"
    diff = np.abs(actual.astype(int) - expected.astype(int))
    share = float((diff.max(axis=-1) > PIXEL_TOL).mean())
    if share <= SHARE_TOL and diff.max() <= MAX_TOL:
        return None
    out.mkdir(parents=True, exist_ok=True)
    stem = ref_path.stem
    Image.fromarray(actual).save(out / f"{stem}-actual.png")
    Image.fromarray(expected).save(out / f"{stem}-expected.png")
    Image.fromarray(np.clip(diff * 10, 0, 255).astype(np.uint8)).save(out / f"{stem}-diff.png")
    return (f"{stem}: {share:.2%} of pixels differ by more than {PIXEL_TOL}/255 (max {diff.max()}); "
            f"see {out}/{stem}-{{actual,expected,diff}}.png")


def test_a_regression_is_caught_and_pictured(tmp_path):
    expected = np.asarray(Image.open(GOLDEN / "torus-48x24-phong.png").convert("RGB"))
    ref = tmp_path / "torus-phong.png"
    Image.fromarray(expected).save(ref)
    assert compare_golden(expected.copy(), ref, tmp_path / "out") is None
    nudged = expected.copy()
    nudged[:, :, 0] = np.clip(nudged[:, :, 0].astype(int) + 2, 0, 255)  # within the per-pixel tolerance
    assert compare_golden(nudged, ref, tmp_path / "out") is None
    broken = expected.copy()
    broken[10:30, 10:30] = 255
    message = compare_golden(broken, ref, tmp_path / "out")
    assert message and "differ" in message
    for kind in ("actual", "expected", "diff"):
        assert (tmp_path / "out" / f"torus-phong-{kind}.png").exists()
