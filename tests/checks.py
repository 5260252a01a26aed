"""The one way a test compares a framebuffer with the float64 reference.

Every reference comparison of the suite goes through ``compare_with_reference``:

- the frame is rendered with the non-finite flag (``nonfinite=True``), so a NaN
  or Inf is seen before the clamp or ``min`` hides it;
- the mask is not empty, and the rasteriser and the ray cast agree on coverage
  (at most ``COVERAGE_TOL`` of the frame differs);
- pixels where they hit different facets (a silhouette, an edge through a pixel
  centre) are excluded by rule, using the renderer's facet index, and counted:
  at most ``FACET_TOL`` of the covered pixels;
- on the rest, both the 99th percentile and the RMSE of the absolute error are
  under their bounds.

The bounds sit at about twice the worst error measured over every reference
case of the suite on EGL and OSMesa (``SHADEVIEW_RECORD_ERRORS=file.jsonl``
appends each case's figures; ``python tests/checks.py file.jsonl`` prints the
worst). Measured on Mesa 22.3 llvmpipe (EGL and OSMesa), 2026-12-14; the figures
are next to each bound below.
"""

from __future__ import annotations

import dataclasses
import json
import os

import numpy as np

from reference import error_stats, render_reference

# Worst over the suite's 220 cases, clamped: p99 0.00095/255 and RMSE 0.00035/255 (a
# closed sphere seen from inside at a 70° field of view, Phong); max 0.0094/255.
P99_TOL = 0.0019 / 255
RMSE_TOL = 0.0007 / 255
# Unclamped cases, relative to max(1, the largest reference value): p99 0.00040/255, RMSE 0.00006/255.
P99_TOL_HDR = 0.0008 / 255
RMSE_TOL_HDR = 0.00012 / 255
# Measured worst: 0.011 % of pixels change coverage; 0.14 % of covered pixels show another facet.
COVERAGE_TOL = 0.005
FACET_TOL = 0.003


# Textured cases: the GL weighs texels in reduced precision, the reference in float64: measured
# worst over the textured cases on EGL and OSMesa, p99 0.30/255 and RMSE 0.077/255.
TEX_P99 = 0.6 / 255
TEX_RMSE = 0.15 / 255


def render_checked(renderer, scene, shading=None, *, clamp=True, **buffers):
    """``render_frame`` with the non-finite flag on, failing on any NaN or Inf before the clamp."""
    frame = renderer.render_frame(scene, shading, clamp=clamp, mask=True, nonfinite=True, **buffers)
    bad = int(frame.nonfinite.sum())
    assert bad == 0, f"{bad} pixels had a NaN or Inf intensity before the output clamp"
    assert np.isfinite(frame.color).all()
    if clamp:
        assert frame.color.min() >= 0.0 and frame.color.max() <= 1.0
    return frame


def compare_with_reference(renderer, scene, shading, *, clamp=True, p99=None, rmse=None, min_covered=1, model=None):
    """Render ``scene`` and the reference; assert and return the figures (see the module docstring).

    ``model`` is the shading model the reference evaluates, when ``shading`` names a technique of its own."""
    frame = render_checked(renderer, scene, shading, clamp=clamp, face=True)
    ref, covered, ref_face, _ = render_reference(scene, model or shading, clamp=clamp)
    assert covered.sum() >= min_covered, "the reference covers too few pixels: the case tests nothing"
    assert frame.mask.any(), "nothing was drawn"
    differ = float((frame.mask != covered).mean())
    assert differ <= COVERAGE_TOL, f"{differ:.2%} of pixels differ in coverage"
    both = frame.mask & covered
    other_facet = both & (frame.face != ref_face)
    facet_share = float(other_facet.sum() / max(both.sum(), 1))
    assert facet_share <= FACET_TOL, f"{facet_share:.2%} of covered pixels show another facet than the ray cast"
    judged = both & ~other_facet
    stats = error_stats(frame.color, ref, judged)
    scale = 1.0 if clamp else max(1.0, float(np.abs(ref[covered]).max()))
    stats.update(coverage_differ=differ, other_facet=int(other_facet.sum()), scale=scale, clamp=clamp,
                 shading=shading, backend=renderer.backend)
    _record(stats)
    p99_tol = p99 if p99 is not None else (P99_TOL if clamp else P99_TOL_HDR)
    rmse_tol = rmse if rmse is not None else (RMSE_TOL if clamp else RMSE_TOL_HDR)
    assert stats["p99"] <= p99_tol * scale, stats
    assert stats["rmse"] <= rmse_tol * scale, stats
    return stats, frame, ref


# Cast shadows (tests/test_shadows.py): a pixel whose colour is more than this off the reference is one where
# the renderer and the shadow rays disagree about a light's visibility (a light's whole diffuse and specular
# term: above this wherever N·L passes 10⁻⁴, and twice the worst error of any unshadowed case, 0.0094/255);
# those pixels are counted and must lie near a boundary of the shadow.
SHADOW_DISAGREE = 0.02 / 255


def compare_shadowed(renderer, scene, shading, *, min_covered=1):
    """Render a scene whose lights cast shadows, and its reference (shadow rays); return the figures.

    Coverage and facets as ``compare_with_reference``; the pixels that disagree about visibility are
    returned (``disagree``) with the reference's shadowed pixels (``shadowed``: where its shadows change
    the picture), for the caller's bounds; on the other pixels the usual p99 and RMSE bounds hold."""
    frame = render_checked(renderer, scene, shading, face=True)
    ref, covered, ref_face, _ = render_reference(scene, shading)
    lit = scene.replace(lights=tuple(dataclasses.replace(light, shadows=False) if light.type != "ambient" else light
                                     for light in scene.lights))
    unshadowed, *_ = render_reference(lit, shading)
    assert covered.sum() >= min_covered, "the reference covers too few pixels: the case tests nothing"
    differ = float((frame.mask != covered).mean())
    assert differ <= COVERAGE_TOL, f"{differ:.2%} of pixels differ in coverage"
    both = frame.mask & covered
    other_facet = both & (frame.face != ref_face)
    assert float(other_facet.sum() / max(both.sum(), 1)) <= FACET_TOL
    both &= ~other_facet
    disagree = both & (np.abs(frame.color - ref).max(axis=-1) > SHADOW_DISAGREE)
    if shading != "phong":  # a vertex's or a centroid's visibility colours whole facets: those facets disagree
        disagree = both & np.isin(frame.face, np.unique(frame.face[disagree]))
    shadowed = both & (np.abs(ref - unshadowed).max(axis=-1) > 1e-9)
    stats = error_stats(frame.color, ref, both & ~disagree)
    stats.update(disagree=int(disagree.sum()), shadowed=int(shadowed.sum()), judged=int(both.sum()), clamp=True,
                 scale=1.0, coverage_differ=differ, other_facet=int(other_facet.sum()), shading=shading,
                 backend=renderer.backend)
    _record(stats)
    assert stats["p99"] <= P99_TOL, stats
    assert stats["rmse"] <= RMSE_TOL, stats
    return stats, frame, ref, disagree, shadowed, both


def dilate(mask, square=False):
    """The mask grown by one pixel: its 4-neighbours, or its 8 (``square``)."""
    out = mask.copy()
    out[1:] |= mask[:-1]
    out[:-1] |= mask[1:]
    out[:, 1:] |= mask[:, :-1]
    out[:, :-1] |= mask[:, 1:]
    if square:
        out[1:, 1:] |= mask[:-1, :-1]
        out[:-1, :-1] |= mask[1:, 1:]
        out[1:, :-1] |= mask[:-1, 1:]
        out[:-1, 1:] |= mask[1:, :-1]
    return out


def distance_to(target, points, limit=64, square=False):
    """How many pixels (4- or 8-connected steps) the farthest of ``points`` lies from ``target``; limit if more."""
    grown, steps = target.copy(), 0
    while (points & ~grown).any() and steps < limit:
        grown, steps = dilate(grown, square), steps + 1
    return steps


def _record(stats):
    path = os.environ.get("SHADEVIEW_RECORD_ERRORS")
    if path:
        test = os.environ.get("PYTEST_CURRENT_TEST", "").split(" ")[0]
        with open(path, "a") as fh:
            fh.write(json.dumps({**stats, "test": test}) + "\n")


if __name__ == "__main__":  # python tests/checks.py errors.jsonl: the worst figures, for the bounds above
    import sys

    rows = [json.loads(line) for line in open(sys.argv[1])]
    for clamp in (True, False):
        sel = [r for r in rows if r["clamp"] == clamp]
        if not sel:
            continue
        for key in ("p99", "rmse", "max"):
            worst = max(sel, key=lambda r: r[key] / r["scale"])
            print(f"clamp={clamp} {key}: {worst[key] / worst['scale'] * 255:.5f}/255  ({worst['test']}, "
                  f"{worst['shading']}, {worst['backend']})")
        print(f"clamp={clamp} coverage differ: {max(r['coverage_differ'] for r in sel):.4%}")
        print(f"clamp={clamp} other facet: {max(r['other_facet'] / max(r['pixels'], 1) for r in sel):.4%}")
    print(f"{len(rows)} cases")
