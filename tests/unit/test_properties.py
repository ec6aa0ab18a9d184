"""Property tests over random valid meshes and one-field invalid mutations of them
(shared/faults.md §4.4): validation accepts every valid mesh, rejects every broken one with the
right error, and the rotate map never folds maps that differ by a similarity."""

import os
import tempfile

import numpy as np
from builders import analytic_image, similarity, write_mesh_layer, write_texture
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from usdmorph.correspond.match import resolve
from usdmorph.errors import InputError, TopologyMismatchError, UsdMorphError
from usdmorph.mesh import triangulate
from usdmorph.read import usd_mesh
from usdmorph.uv.rotate import build_shared_uv

SETTINGS = dict(max_examples=60, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
TEXTURE_DIR = tempfile.mkdtemp(prefix="usdmorph-props-")
TEXTURE = write_texture(os.path.join(TEXTURE_DIR, "t.exr"), analytic_image(16))


@st.composite
def meshes(draw):
    """A grid of nx x ny cells, each a quad, two triangles or (merged with its right neighbour)
    a hexagon; UVs vertex or faceVarying, indexed or not."""
    nx, ny = draw(st.integers(1, 5)), draw(st.integers(1, 5))
    xs, ys = np.meshgrid(np.linspace(0, 1, nx + 1), np.linspace(0, 1, ny + 1))
    points = np.stack([xs.ravel(), ys.ravel(), draw(st.floats(-1, 1)) * xs.ravel() * ys.ravel()], axis=1)
    faces = []
    for j in range(ny):
        i = 0
        while i < nx:
            a = j * (nx + 1) + i
            b, c, d = a + 1, a + nx + 2, a + nx + 1
            kind = draw(st.sampled_from(["quad", "tris", "hex"]))
            if kind == "hex" and i + 1 < nx:
                faces.append([a, b, b + 1, c + 1, c, d])
                i += 2
                continue
            faces += [[a, b, c, d]] if kind != "tris" else [[a, b, c], [a, c, d]]
            i += 1
    counts = np.array([len(f) for f in faces])
    indices = np.concatenate(faces)
    interpolation = draw(st.sampled_from(["vertex", "faceVarying"]))
    base = points[:, :2] * 0.8 + 0.1
    if interpolation == "vertex":
        values, idx = base, None
        if draw(st.booleans()):
            order = np.random.default_rng(0).permutation(len(base))
            values, idx = base[order], np.argsort(order)
    else:
        values, idx = base[indices], None
        if draw(st.booleans()):
            values, idx = base, indices.copy()
    return dict(points=points, counts=counts, indices=indices, uv_values=values, uv_indices=idx, interpolation=interpolation)


def _read(fields_a, fields_b):
    with tempfile.TemporaryDirectory() as d:
        a = write_mesh_layer(os.path.join(d, "a.usdc"), texture=TEXTURE, **fields_a)
        b = write_mesh_layer(os.path.join(d, "b.usdc"), texture=TEXTURE, **fields_b)
        return usd_mesh.read_inputs(a, b, None, None, None, "st", None, None, None, None, d)


@settings(**SETTINGS)
@given(meshes(), st.floats(-180, 180), st.floats(0.3, 1.0))
def test_every_valid_mesh_is_accepted_and_never_folds(fields, angle, scale):
    other = dict(fields, uv_values=similarity(fields["uv_values"], angle, scale), points=fields["points"] * 2.0)
    src, tgt, _notes = _read(fields, other)
    assert np.array_equal(src.face_counts, fields["counts"])
    tris = triangulate(src.face_counts)
    shared = build_shared_uv(src.uv, tgt.uv, tris)
    assert shared.flipped == 0
    assert abs((shared.rotation_degrees - angle + 180) % 360 - 180) < 1e-3


MUTATIONS = ["short face", "index out of range", "negative index", "nan point", "uv count", "uv index", "nan uv", "count sum", "extra point"]


@settings(**SETTINGS)
@given(meshes(), st.sampled_from(MUTATIONS), st.integers(0, 10_000))
def test_every_one_field_mutation_is_rejected_with_the_right_error(fields, mutation, k):
    bad = {key: (v.copy() if isinstance(v, np.ndarray) else v) for key, v in fields.items()}
    n = len(bad["points"])
    if mutation == "short face":
        bad["counts"][k % len(bad["counts"])] = 2
        expected = InputError
    elif mutation == "index out of range":
        bad["indices"][k % len(bad["indices"])] = n + k % 5
        expected = InputError
    elif mutation == "negative index":
        bad["indices"][k % len(bad["indices"])] = -1 - k % 3
        expected = InputError
    elif mutation == "nan point":
        bad["points"][k % n, k % 3] = np.nan
        expected = InputError
    elif mutation == "uv count":
        if bad["uv_indices"] is not None:
            bad["uv_indices"] = bad["uv_indices"][:-1]
        else:
            bad["uv_values"] = bad["uv_values"][:-1]
        expected = InputError
    elif mutation == "uv index":
        if bad["uv_indices"] is None:
            bad["uv_indices"] = np.arange(len(bad["uv_values"]))
        bad["uv_indices"][k % len(bad["uv_indices"])] = len(bad["uv_values"]) + k % 7
        expected = InputError
    elif mutation == "nan uv":
        bad["uv_values"][k % len(bad["uv_values"]), k % 2] = np.nan
        expected = InputError
    elif mutation == "count sum":
        bad["counts"] = np.concatenate([bad["counts"], [3]])
        expected = InputError
    else:  # a point the target does not have: topology differs
        bad["points"] = np.vstack([bad["points"], [[5.0, 5.0, 5.0]]])
        if bad["interpolation"] == "vertex":
            if bad["uv_indices"] is None:
                bad["uv_values"] = np.vstack([bad["uv_values"], [[0.5, 0.5]]])
            else:
                bad["uv_indices"] = np.concatenate([bad["uv_indices"], [0]])
        expected = TopologyMismatchError
    try:
        src, tgt, _notes = _read(bad, fields)
        resolve("index", None, src, tgt)  # the reader takes any two meshes; index pairs need one topology
    except UsdMorphError as exc:
        assert isinstance(exc, expected), (mutation, exc)
        assert int(exc.exit_code) == 65
        assert "a.usdc" in exc.message or mutation == "extra point"
        return
    raise AssertionError(f"{mutation} was accepted")


@settings(max_examples=200, deadline=None)
@given(st.lists(st.floats(-1e3, 1e3, allow_nan=False), min_size=4, max_size=4))
def test_closed_form_singular_values_are_numpys(entries):
    from usdmorph.triangles import singular_values_2x2

    m = np.array(entries, dtype=np.float64).reshape(1, 2, 2)
    expected = np.linalg.svd(m, compute_uv=False)
    np.testing.assert_allclose(singular_values_2x2(m), expected, rtol=1e-9, atol=1e-9 * max(1.0, float(np.abs(m).max())))


def test_the_srgb_table_is_the_formula_and_only_serves_values_on_the_levels():
    from usdmorph import channels

    for levels in (255, 65535):
        on = np.arange(levels + 1, dtype=np.float32) * np.float32(1.0 / levels)  # as a decoder scales
        np.testing.assert_allclose(channels.srgb_to_linear(on, levels), channels._srgb_formula(on), rtol=0, atol=3e-7)
    off = np.linspace(0, 1, 1001, dtype=np.float32)  # between the levels: the formula itself
    assert np.array_equal(channels.srgb_to_linear(off, 255), channels._srgb_formula(off))


def test_the_compiled_half_conversion_gives_numpys_bits():
    """Every float32 bit pattern was compared by hand (0 of 2^32 differ, NaNs aside); here the
    edges (zeros, subnormals and their ties, the least normal, rounding ties, 65504 / 65520,
    infinities) and a random sample of every exponent."""
    from usdmorph.write.half import to_half_planes

    edges = np.array([0.0, -0.0, 2.0**-25, 2.0**-25 * 1.0000001, 3 * 2.0**-25, 2.0**-24, 1.5 * 2.0**-24, 2.5 * 2.0**-24,
                      2.0**-14 * (1 - 2.0**-11), 2.0**-14, 1.0, 1.0 + 2.0**-11, 1.0 + 3 * 2.0**-11, 2048.0 + 1.0,
                      65504.0, 65519.99, 65520.0, 1e9, np.inf, -np.inf, 2.0**-149], dtype=np.float32)
    rng = np.random.default_rng(3)
    sample = rng.integers(0, 2**32, 200_000, dtype=np.uint64).astype(np.uint32).view(np.float32)
    values = np.concatenate([edges, -edges, sample])
    values = values[~np.isnan(values)]
    with np.errstate(all="ignore"):
        expected = values.astype(np.float16).view(np.uint16)
    got = to_half_planes(values.reshape(1, -1, 1))[0, 0].view(np.uint16)
    assert np.array_equal(got, expected)
    assert np.isnan(to_half_planes(np.full((1, 2, 1), np.nan, np.float32))).all()


def _half_bits_equal(got, expected):
    g, e = np.asarray(got).view(np.uint16), np.asarray(expected).view(np.uint16)
    return np.array_equal(g, e) or bool(np.all((g == e) | (np.isnan(np.asarray(got)) & np.isnan(np.asarray(expected)))))


def test_clamped_half_conversion_and_the_fused_blend_are_clip_then_convert():
    """An EXR's half pixels: +-65504 beyond half's range, infinities included (write_exr's
    clamp, now in the conversion); a fallback key's blend goes to half in the same pass
    (``blend_to_half_planes``) and gives the bits of cross_fade then clip then convert."""
    from usdmorph.warp.blend import cross_fade
    from usdmorph.write.half import blend_to_half_planes, to_half_planes

    rng = np.random.default_rng(5)
    edges = np.array([65504.0, 65504.004, 65519.99, 65520.0, 70000.0, 1e30, np.inf, 2.0**-25, 0.0], np.float32)
    sample = rng.integers(0, 2**32, 100_000, dtype=np.uint64).astype(np.uint32).view(np.float32)
    values = np.concatenate([edges, -edges, sample, [np.nan]]).astype(np.float32).reshape(1, -1, 1)
    with np.errstate(all="ignore"):
        clipped = np.clip(values, -65504.0, 65504.0).astype(np.float16)
        assert _half_bits_equal(to_half_planes(values, clamp=True)[0], clipped[..., 0])
        a = (rng.standard_normal((37, 29, 3)) * 40000).astype(np.float32)
        b = (rng.standard_normal((37, 29, 3)) * 40000).astype(np.float32)
        a[0, 0, 0], a[1, 1, 1], b[2, 2, 2] = np.inf, np.nan, -np.inf
        for w in (0.0, 0.25, 0.5, 1.0 / 3.0, 1.0):
            expected = np.moveaxis(np.clip(cross_fade(a, b, w), -65504.0, 65504.0).astype(np.float16), 2, 0)
            assert _half_bits_equal(blend_to_half_planes(a, b, w), expected), w


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**32 - 1), st.floats(-9, 4))
def test_the_compiled_triangle_tests_give_the_numpy_expressions_bits(seed, exponent):
    # signed areas and the degenerate test run compiled on (t, 3, 2) float64 triangles
    from usdmorph import triangles

    rng = np.random.default_rng(seed)
    tri = rng.standard_normal((300, 3, 2)) * 10.0**exponent
    tri[::4, 2] = tri[::4, 1] + rng.standard_normal((75, 2)) * 1e-12  # about degenerate
    tri[::9, 1] = tri[::9, 0]  # exactly
    assert np.array_equal(triangles.signed_areas(tri), triangles._signed_areas_numpy(tri))
    assert np.array_equal(triangles.degenerate_mask(tri), triangles._degenerate_numpy(tri))
    view = tri[:, :, ::-1]  # not contiguous: copied, same answer
    assert np.array_equal(triangles.signed_areas(view), triangles._signed_areas_numpy(view))
    f32 = tri.astype(np.float32)  # other dtypes keep numpy's arithmetic
    assert np.array_equal(triangles.signed_areas(f32), triangles._signed_areas_numpy(f32))


@settings(max_examples=80, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(1, 400), st.integers(1, 60))
def test_the_compiled_weld_is_the_sorting_weld(seed, corners, points):
    # corners of few points, st drawn from a few values (so many are equal), signed zeros among them
    from usdmorph import triangles
    from usdmorph.model import UVSet

    rng = np.random.default_rng(seed)
    pool = np.array([0.0, -0.0, 0.25, 0.5, 1.0, 1e-300, 0.3333333333333333])
    st_values = pool[rng.integers(0, len(pool), (corners, 2))]
    face_indices = rng.integers(0, points, corners)
    uv = UVSet("st", st_values, np.arange(corners), "faceVarying")
    got = triangles.weld(uv, face_indices)
    expected = triangles._weld_numpy(uv, st_values, face_indices)
    assert np.array_equal(got.values, expected.values) and np.array_equal(got.corner_index, expected.corner_index)
    assert np.array_equal(np.signbit(got.values), np.signbit(expected.values))  # the same corner's zero kept


def test_the_srgb_table_works_in_chunks_and_falls_back_whole(monkeypatch):
    # a few rows at a time (no image-sized temporaries); one value off the levels in a later
    # chunk sends the whole image to the formula
    from usdmorph import channels

    rng = np.random.default_rng(11)
    img = (rng.integers(0, 256, (37, 5, 4)) / np.float32(255)).astype(np.float32)[..., :3]  # a view, as decoded
    whole = channels._srgb_table(255)[np.rint(img * np.float32(255)).astype(np.uint8)]
    monkeypatch.setattr(channels, "SRGB_CHUNK", 16)
    assert np.array_equal(channels.srgb_to_linear(img, 255), whole)
    off = img.copy()
    off[30, 2, 1] = 0.5
    assert np.array_equal(channels.srgb_to_linear(off, 255), channels._srgb_formula(off))
