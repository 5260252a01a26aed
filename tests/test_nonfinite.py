"""The non-finite flag: a NaN or Inf planted in a copy of the shaders is seen,
clamped and unclamped, where the colour alone hides it (llvmpipe's clamp turns
NaN into 0, and the unclamped path's ``min`` turns it into 3.4e38)."""

from __future__ import annotations

import shutil

import numpy as np
import pytest

from checks import render_checked
from conftest import ROOT
from scenes import SHADINGS, sphere_scene
from shadeview import AmbientLight, PointLight, Renderer



def _planted(tmp_path, old, new):
    root = tmp_path / "shaders"
    shutil.copytree(ROOT / "shaders", root)
    path = root / "illumination_pars.glsl"
    text = path.read_text()
    assert text.count(old) == 1, f"{old!r} is not in illumination_pars.glsl exactly once"
    path.write_text(text.replace(old, new))
    return root


@pytest.mark.parametrize("backend", ["egl", "osmesa"])
def test_a_planted_nan_and_inf_are_flagged_clamped_and_unclamped(tmp_path, backend, renderer_for):
    # sqrt of a negative number is NaN and kd * 1e30 * 1e30 overflows to Inf at
    # run time; both come from a uniform so the compiler cannot fold them away.
    end = "    return D + S;\n#endif\n}"
    root = _planted(tmp_path, end, end.replace("D + S;", "D + S + vec3(sqrt(u_kd.x - 2.0), u_kd.y * 1e30 * 1e30, 0.0);"))
    scene = sphere_scene("point")
    with renderer_for(backend, shader_root=root) as r:
        for shading in SHADINGS:
            for clamp in (True, False):
                frame = r.render_frame(scene, shading, clamp=clamp, mask=True, nonfinite=True)
                assert np.isfinite(frame.color).all(), "the colour hides the NaN: that is why the flag exists"
                assert frame.nonfinite[frame.mask].all(), (shading, clamp)
                assert not frame.nonfinite[~frame.mask].any()
                with pytest.raises(AssertionError, match="NaN or Inf"):
                    render_checked(r, scene, shading, clamp=clamp)


@pytest.mark.parametrize("backend", ["egl", "osmesa"])
def test_the_unfloored_attenuation_divide_is_flagged(tmp_path, backend, renderer_for):
    # The review's real bug: a light on a vertex with no constant term divides by zero.
    root = _planted(tmp_path, "return 1.0 / max(denom, 1e-30);", "return 1.0 / denom;")
    mesh_vertex = (0.0, 0.0, 0.0)  # the plane's centre vertex
    from test_stress_numeric import plane_scene

    scene = plane_scene([AmbientLight(0.5), PointLight(mesh_vertex, 1.0, attenuation=(0, 0, 1))])
    with renderer_for(backend, shader_root=root) as r:
        for clamp in (True, False):
            frame = r.render_frame(scene, "gouraud", clamp=clamp, mask=True, nonfinite=True)
            assert np.isfinite(frame.color).all()
            assert frame.nonfinite.sum() > 50, clamp  # the facets around that vertex
    with renderer_for(backend) as r:  # the shipped shader floors the divide
        render_checked(r, scene, "gouraud")
        render_checked(r, scene, "gouraud", clamp=False)


@pytest.fixture
def renderer_for(renderer_backend_required):
    def make(backend, **kw):
        renderer_backend_required(backend)
        return Renderer(backend=backend, quiet=True, **kw)
    return make


@pytest.fixture
def renderer_backend_required(request):
    def need(backend):
        request.getfixturevalue(f"{backend}_renderer")  # skips, or fails in CI, like the shared fixtures
    return need
