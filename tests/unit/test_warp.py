"""Raster and warp invariants, and fidelity against exact answers from analytic textures."""

import os

import numpy as np
import pytest
from builders import analytic, analytic_image, grid_mesh, similarity
from conftest import SAMPLES
from fidelity import bilinear, interior_points, psnr
from hypothesis import given, settings
from hypothesis import strategies as st

from usdmorph.mesh import triangulate
from usdmorph.model import UVSet
from usdmorph.raster import rasterize, texel_centres
from usdmorph.uv.rotate import build_shared_uv
from usdmorph.warp.coverage import compute_coverage
from usdmorph.warp.resample import warp_texture

SQUARE = np.array([[[0, 0], [1, 0], [1, 1]], [[0, 0], [1, 1], [0, 1]]], dtype=float)


def test_every_texel_of_a_covered_square_belongs_to_one_triangle():
    tri_id, bary, inside = rasterize(SQUARE, 37, 23, ring=0)
    assert inside.all() and set(np.unique(tri_id)) == {0, 1}
    assert np.allclose(bary.sum(axis=-1), 1.0)
    assert bary.min() >= -1e-9
    # the barycentric point is the texel centre (thesis eq. 3.10)
    pts = np.einsum("hwk,hwkc->hwc", bary, SQUARE[tri_id])
    assert np.allclose(pts, texel_centres(37, 23))


def test_ring_texels_take_the_closest_boundary_point():
    tri = np.array([[[0.25, 0.25], [0.75, 0.25], [0.5, 0.75]]])
    tri_id, bary, inside = rasterize(tri, 64, 64, ring=2.0)
    ring = (tri_id >= 0) & ~inside
    assert ring.any()
    assert bary[ring].min() >= -1e-12 and np.allclose(bary[ring].sum(-1), 1.0)


@settings(max_examples=30, deadline=None, derandomize=True)
@given(st.integers(8, 96), st.integers(0, 10_000))
def test_identity_warp_returns_the_input(size, seed):
    img = np.random.default_rng(seed).random((size, size, 3), dtype=np.float32)
    cov = compute_coverage(SQUARE, (size, size))
    out = warp_texture(img, cov, SQUARE)
    assert np.abs(out - img).max() < 1e-5


@settings(max_examples=20, deadline=None, derandomize=True)
@given(st.floats(-180, 180), st.floats(0.2, 1.0), st.floats(0.0, 1.0))
def test_constant_texture_stays_constant_everywhere(angle, scale, value):
    _p, counts, indices, base = grid_mesh(4, 4)
    tris = triangulate(counts)
    s = UVSet("st", similarity(base, angle, scale), indices.copy(), "vertex")
    t = UVSet("st", similarity(base, -angle, 0.5), indices.copy(), "vertex")
    shared = build_shared_uv(s, t, tris)
    cov = compute_coverage(shared.corners()[tris.corners], (48, 48))
    img = np.full((16, 16, 3), value, dtype=np.float32)
    out = warp_texture(img, cov, s.corners()[tris.corners], wrap=("clamp", "clamp"))
    assert np.allclose(out, value, atol=1e-6)  # gutter included: no black texel anywhere


@pytest.mark.parametrize("mode,expected", [("repeat", 0.25), ("clamp", 0.75), ("mirror", 0.75), ("black", 0.0)])
def test_wrap_modes_outside_the_unit_square(mode, expected):
    # a texture whose left half is 0.25 and right half 0.75, read at s = 1.2 (past the right edge)
    img = np.zeros((4, 8, 1), dtype=np.float32)
    img[:, :4] = 0.25
    img[:, 4:] = 0.75
    cov = compute_coverage(SQUARE, (4, 4))
    src = SQUARE * 0.1 + np.array([1.2, 0.45])  # the whole output reads near s = 1.2..1.3
    out = warp_texture(img, cov, src, wrap=(mode, mode), filter="nearest")
    assert np.allclose(out, expected)


def _rotated_pair(size=256, n=16, src=(0.0, 0.8), tgt=(137.0, 0.6), mirror=False):
    _p, counts, indices, base = grid_mesh(n, n)
    tris = triangulate(counts)
    s = UVSet("st", similarity(base, *src), indices.copy(), "vertex")
    t = UVSet("st", similarity(base, tgt[0], tgt[1], mirror=mirror), indices.copy(), "vertex")
    return s, t, tris


@pytest.mark.parametrize("mirror", [False, True])
def test_warped_texture_matches_the_exact_answer_at_interior_points(mirror):
    """The warped source sampled at the shared st of a surface point equals the analytic
    source texture at that point's original st (and the same for the target)."""
    size = 256
    s, t, tris = _rotated_pair(size, mirror=mirror)
    shared = build_shared_uv(s, t, tris)
    u_tri = shared.corners()[tris.corners]
    cov = compute_coverage(u_tri, (size, size))
    for uv, phase in ((s, 0.0), (t, 0.37)):
        tri = uv.corners()[tris.corners]
        warped = warp_texture(analytic_image(size, phase), cov, tri, wrap=("clamp", "clamp"))
        at_shared, at_input = interior_points(u_tri, tri, 20000, seed=1)
        got = bilinear(warped, at_shared)
        exact = analytic(at_input, phase)
        db = psnr(got, exact)
        print(f"PSNR {'mirrored ' if mirror else ''}{phase}: {db:.1f} dB")
        assert db > (45.0 if mirror else 55.0), db


def test_bilinear_beats_the_thesis_nearest_copy():
    size = 128
    s, t, tris = _rotated_pair(size)
    shared = build_shared_uv(s, t, tris)
    u_tri = shared.corners()[tris.corners]
    cov = compute_coverage(u_tri, (size, size))
    tri = s.corners()[tris.corners]
    at_shared, at_input = interior_points(u_tri, tri, 20000, seed=2)
    exact = analytic(at_input)
    scores = {}
    for f in ("nearest", "bilinear"):
        warped = warp_texture(analytic_image(size), cov, tri, filter=f, wrap=("clamp", "clamp"))
        scores[f] = psnr(bilinear(warped, at_shared), exact)
    assert scores["bilinear"] > scores["nearest"] + 6.0, scores


def test_the_parallel_raster_equals_one_sequential_pass():
    """Bands run in parallel, each visiting triangles in index order: the result must not
    depend on the thread count (outputs are byte-identical across runs and machines)."""
    from builders import grid_mesh as _grid

    from usdmorph import _kernels
    from usdmorph.raster import rasterize as _rasterize

    _p, counts, indices, base = _grid(12, 12)
    tris = triangulate(counts)
    tri = similarity(base, 33.0, 0.9)[indices][tris.corners]
    with _kernels.threads(1):
        one = _rasterize(tri, 200, 150)
    with _kernels.threads(7):  # more threads than cores: bands interleave on them
        many = _rasterize(tri, 200, 150)
    for a, b in zip(one, many):
        assert np.array_equal(a, b)


# -- filters, minification, gutter ------------------------------------------------------------

def _turned_sheet(n=32, angle=33.0, scale=0.9):
    """A sheet whose shared map is its own map turned by ``angle`` and scaled: returns
    (shared triangles, input triangles)."""
    _p, counts, indices, base = grid_mesh(n, n)
    tris = triangulate(counts)
    src = base[indices][tris.corners] * 0.9 + 0.05
    shared = similarity(base, angle, scale)[indices][tris.corners]
    return shared, src


@pytest.mark.parametrize("f", ["bilinear", "bicubic", "lanczos3"])
def test_every_filter_keeps_a_constant_constant_even_when_shrinking(f):
    shared, src = _turned_sheet(scale=0.3)  # the texture is shrunk about 3x: supersampled
    cov = compute_coverage(shared, (96, 96))
    out = warp_texture(np.full((256, 256, 3), 0.7, np.float32), cov, src, filter=f)
    assert np.allclose(out, 0.7, atol=1e-5)


@pytest.mark.parametrize("f", ["bicubic", "lanczos3"])
def test_sharp_filters_return_the_input_under_the_identity(f):
    img = np.random.default_rng(3).random((40, 40, 3), dtype=np.float32)
    cov = compute_coverage(SQUARE, (40, 40))
    out = warp_texture(img, cov, SQUARE, filter=f)
    assert np.abs(out - img).max() < 1e-5


def test_bicubic_is_sharp_where_bilinear_blurs():
    """At equal resolution, on a pattern with detail every ~20 texels, measured at texel
    centres against the exact answer: bicubic (the default) >= 65 dB and far above bilinear."""
    from fidelity import at_texel_centres, sharp_pattern

    size = 512
    shared, src = _turned_sheet()
    cov = compute_coverage(shared, (size, size))
    tex = sharp_pattern(texel_centres(size, size), cycles=25).astype(np.float32)
    mask, st_in = at_texel_centres(cov, src)
    exact = sharp_pattern(st_in, cycles=25)
    db = {f: psnr(warp_texture(tex, cov, src, filter=f)[mask], exact) for f in ("nearest", "bilinear", "bicubic", "lanczos3")}
    print({k: round(v, 1) for k, v in db.items()})
    assert db["bicubic"] >= 65.0 and db["bicubic"] > db["bilinear"] + 15.0, db
    assert db["lanczos3"] > db["bilinear"] + 5.0 and db["bilinear"] > db["nearest"] + 6.0, db


def test_a_one_texel_checker_shrunk_four_times_does_not_alias():
    shared, src = _turned_sheet(angle=0.0, scale=0.25)  # 0.9 of the texture into 0.225 of the output
    size = 256
    cov = compute_coverage(shared, (size, size))
    x = np.arange(size)
    checker = ((x[:, None] + x[None, :]) % 2).astype(np.float32)[..., None].repeat(3, axis=2)
    inside = np.zeros((size, size), bool)
    inside[cov.inside] = True
    from scipy import ndimage

    inner = ndimage.binary_erosion(inside, iterations=3)
    good = warp_texture(checker, cov, src, filter="bicubic")
    assert np.abs(good[inner] - 0.5).max() < 0.02  # the average grey, everywhere
    plain = warp_texture(checker, cov, src, filter="bicubic", supersample=False)
    assert np.abs(plain[inner] - 0.5).max() > 0.2  # one lookup per texel aliases


def test_gutter_takes_the_islands_colours_at_every_mip_level():
    """Push-pull fill: a constant texture stays constant in the whole image, so box-filtered
    mip levels 0-4 of it stay constant too (no dark bleeding at island borders)."""
    shared, src = _turned_sheet(n=8, scale=0.4)
    cov = compute_coverage(shared, (128, 128))
    assert (cov.tri_id < 0).mean() > 0.5  # mostly gutter
    out = warp_texture(np.full((64, 64, 3), 0.3, np.float32), cov, src)
    level = out
    for _mip in range(5):
        assert np.allclose(level, 0.3, atol=1e-5)
        level = level.reshape(level.shape[0] // 2, 2, level.shape[1] // 2, 2, 3).mean(axis=(1, 3))


def test_the_gutter_takes_the_colour_of_the_nearest_island_texel():
    from scipy import ndimage

    from usdmorph.warp.gutter import dilate_gutter

    rng = np.random.default_rng(5)
    img = rng.random((96, 80, 3), dtype=np.float32)
    known = rng.random((96, 80)) > 0.97
    before = img.copy()
    dilate_gutter(img, known)
    assert np.array_equal(img[known], before[known])
    # the colour of a nearest known texel: the same distance as the exact transform's
    dist, (iy, ix) = ndimage.distance_transform_edt(~known, return_indices=True)
    y, x = np.mgrid[:96, :80]
    ky, kx = np.nonzero(known)
    lut = {tuple(before[a, b]): (a, b) for a, b in zip(ky, kx)}
    took = np.array([lut[tuple(v)] for v in img.reshape(-1, 3)]).reshape(96, 80, 2)
    ours = np.hypot(took[..., 0] - y, took[..., 1] - x)
    assert np.abs(ours - dist).max() < 0.5  # 8SSEDT: nearest, up to ties and sub-texel slack


def test_pixel_jacobians_and_supersamples_match_an_svd():
    from usdmorph.warp.resample import MAX_SUPERSAMPLES, SUPERSAMPLE_SLACK, pixel_jacobians

    rng = np.random.default_rng(11)
    shared = rng.random((500, 3, 2))
    src = rng.random((500, 3, 2))
    shared[0] = [[0.1, 0.1], [0.2, 0.2], [0.3, 0.3]]  # flat in the shared map
    jac, subs = pixel_jacobians(shared, src, (256, 128), (512, 1024))

    def px(tri, w, h):
        return np.stack([tri[..., 0] * w - 0.5, (1 - tri[..., 1]) * h - 0.5], -1)

    a, b = px(shared, 256, 128), px(src, 512, 1024)
    ea = np.stack([a[:, 1] - a[:, 0], a[:, 2] - a[:, 0]], -1)  # columns are edges
    eb = np.stack([b[:, 1] - b[:, 0], b[:, 2] - b[:, 0]], -1)
    ok = np.abs(np.linalg.det(ea)) > 1e-12
    want = np.einsum("tij,tjk->tik", eb[ok], np.linalg.inv(ea[ok]))
    np.testing.assert_allclose(jac[ok], want, rtol=1e-9, atol=1e-9)
    assert not ok[0] and np.all(jac[0] == 0) and subs[0] == 1
    sv = np.linalg.svd(want, compute_uv=False)[:, 0]
    np.testing.assert_array_equal(subs[ok], np.clip(np.ceil(sv - SUPERSAMPLE_SLACK), 1, MAX_SUPERSAMPLES))


def test_gutter_offsets_reach_an_exactly_nearest_known_texel():
    """The dilation's feature transform is exact: its offsets land on known texels at the
    Euclidean distance scipy's distance transform gives."""
    from scipy import ndimage

    from usdmorph.warp.gutter import nearest_known

    rng = np.random.default_rng(0)
    for _ in range(25):
        h, w = rng.integers(1, 70, 2)
        known = rng.random((h, w)) < rng.choice([0.005, 0.05, 0.5])
        known[rng.integers(h), rng.integers(w)] = True
        off = nearest_known(known)
        ys, xs = np.mgrid[:h, :w]
        assert known[ys + off[..., 0], xs + off[..., 1]].all()
        np.testing.assert_allclose(np.hypot(off[..., 0], off[..., 1]), ndimage.distance_transform_edt(~known))


def test_cross_fade_is_the_linear_blend():
    from usdmorph.warp.blend import cross_fade

    rng = np.random.default_rng(2)
    a, b = rng.random((2, 9, 7, 4), dtype=np.float32)
    for w in (0.0, 0.3, 1.0):
        np.testing.assert_allclose(cross_fade(a, b, w), (1 - w) * a + w * b, rtol=1e-6, atol=1e-7)
    buf = np.empty_like(a)
    assert cross_fade(a, b, 0.5, out=buf) is buf


def test_nothing_is_compiled_when_a_morph_runs(tmp_path):
    """Issue 24: the kernels are compiled when usdmorph is installed. A morph, in a fresh
    process with an empty, read-only home folder, loads no JIT compiler at all."""
    import subprocess
    import sys

    home = tmp_path / "home"
    home.mkdir(mode=0o555)
    code = ("import sys; from usdmorph.cli import main; "
            f"rc = main({[os.path.join(SAMPLES, 'box_to_sphere', n) for n in ('box.usda', 'sphere.usda')]!r} "
            f"+ ['-o', {str(tmp_path / 'm.usdc')!r}, '--no-progress', '-q']); "
            "print(rc, sorted({m.split('.')[0] for m in sys.modules} & {'numba', 'llvmlite', 'cython', 'pyximport'}))")
    env = {**os.environ, "HOME": str(home), "XDG_CACHE_HOME": str(home / "cache")}
    done = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=600)
    assert done.stdout.strip() == "0 []", done.stderr[-2000:]
    assert list(home.iterdir()) == []  # and wrote nothing there
