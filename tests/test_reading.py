"""Reading inputs: prim choice, time, frames and units, polygons, UV layouts, textures."""

import os
import zipfile

import numpy as np
import pytest
from pxr import Usd, UsdGeom, UsdUtils

import usdmorph
from builders import analytic, analytic_image, disc_mesh_pair, grid_mesh, similarity, write_mesh_layer, write_texture
from fidelity import bilinear, interior_points, psnr
from usdmorph import image_io, usd_read


class _Mesh:
    """A mesh schema object that keeps its stage alive (faults.md R9)."""

    def __init__(self, path):
        self.stage = Usd.Stage.Open(path)
        self.mesh = UsdGeom.Mesh(next(p for p in self.stage.Traverse() if p.IsA(UsdGeom.Mesh)))

    def __getattr__(self, name):
        return getattr(self.mesh, name)


def _mesh_points(path):
    return _Mesh(path)


def _points(path, time=None):
    holder = _Mesh(path)
    attr = holder.mesh.GetPointsAttr()
    return np.asarray(attr.Get() if time is None else attr.Get(time))


@pytest.mark.parametrize("up,mpu", [("Z", 1.0), ("Y", 0.01), ("Z", 0.01)])
def test_target_points_are_converted_into_the_source_frame(tmp_path, up, mpu):
    s, t, *_ = disc_mesh_pair(str(tmp_path / "pair"), 0, 90, tgt_up=up, tgt_mpu=mpu)
    _s2, t_same, *_ = disc_mesh_pair(str(tmp_path / "ref"), 0, 90)
    result = usdmorph.morph(s, t, str(tmp_path / "m.usdc"))
    expected = _points(t_same)
    got = _points(str(tmp_path / "m.usdc"), 48)
    assert np.allclose(got, expected, atol=1e-5)
    assert result.report["target"]["frame_conversion"] != "none"


def test_y_up_target_into_z_up_source(tmp_path):
    p, c, i, uv = grid_mesh(2, 2)
    p = p + np.array([0.0, 0.0, 0.25]) * p[:, :1]
    tex = write_texture(str(tmp_path / "t.exr"), analytic_image(16))
    zsrc = np.stack([p[:, 0], -p[:, 2], p[:, 1]], axis=1)
    a = write_mesh_layer(str(tmp_path / "a.usda"), zsrc, c, i, uv, None, "vertex", tex, up_axis="Z")
    b = write_mesh_layer(str(tmp_path / "b.usda"), p, c, i, uv, None, "vertex", tex, up_axis="Y")
    usdmorph.morph(a, b, str(tmp_path / "m.usda"))
    got = _points(str(tmp_path / "m.usda"), 48)
    assert np.allclose(got, zsrc, atol=1e-6)  # the same shape: nothing tips over


def test_points_at_time(tmp_path):
    p, c, i, uv = grid_mesh(2, 2)
    tex = write_texture(str(tmp_path / "t.exr"), analytic_image(16))
    samples = {5.0: p, 10.0: p * 2.0}
    a = write_mesh_layer(str(tmp_path / "a.usda"), None, c, i, uv, None, "vertex", tex, time_samples=samples)
    b = write_mesh_layer(str(tmp_path / "b.usda"), p * 3.0, c, i, uv, None, "vertex", tex)
    r = usdmorph.morph(a, b, str(tmp_path / "first.usda"))
    assert r.report["source"]["time"].startswith("5")  # no default value: the first sample
    assert np.allclose(_points(str(tmp_path / "first.usda"), 1), p)
    r = usdmorph.morph(a, b, str(tmp_path / "at10.usda"), time=10.0)
    assert np.allclose(_points(str(tmp_path / "at10.usda"), 1), p * 2.0)


def test_quads_and_ngons_keep_their_authored_topology(tmp_path):
    # a pentagon and a triangle sharing the edge 0-4
    p = np.array([[0, 0, 0], [1, 0, 0], [1.5, 0.5, 0], [1, 1, 0], [0, 1, 0], [-0.5, 0.5, 0]], float)
    c = np.array([5, 3])
    i = np.array([0, 1, 2, 3, 4, 0, 4, 5])
    uv = (p[:, :2] + 0.5) / 2.0
    tex = write_texture(str(tmp_path / "t.exr"), analytic_image(32))
    a = write_mesh_layer(str(tmp_path / "a.usda"), p, c, i, uv, None, "vertex", tex)
    b = write_mesh_layer(str(tmp_path / "b.usda"), p * 2, c, i, similarity(uv, 90), None, "vertex", tex)
    r = usdmorph.morph(a, b, str(tmp_path / "m.usda"))
    mesh = _mesh_points(str(tmp_path / "m.usda"))
    assert list(mesh.GetFaceVertexCountsAttr().Get()) == [5, 3]
    assert list(mesh.GetFaceVertexIndicesAttr().Get()) == i.tolist()
    assert r.report["triangles"] == 4
    assert r.shared_uv.rotation_degrees == pytest.approx(90.0, abs=1e-4)


@pytest.mark.parametrize("interp", ["vertex", "faceVarying"])
def test_vertex_and_face_varying_uvs(tmp_path, interp):
    s, t, *_ = disc_mesh_pair(str(tmp_path / "pair"), 10, 100, uv_interp=interp)
    r = usdmorph.morph(s, t, str(tmp_path / "m.usdc"))
    holder = _mesh_points(str(tmp_path / "m.usdc"))
    pv = UsdGeom.PrimvarsAPI(holder.mesh).GetPrimvar("st")
    assert pv.GetInterpolation() == interp
    assert r.report["source"]["uv_interpolation"] == interp
    assert r.shared_uv.rotation_degrees == pytest.approx(90.0, abs=1e-4)


def test_indexed_vertex_uvs(tmp_path):
    p, c, i, uv = grid_mesh(3, 3)
    tex = write_texture(str(tmp_path / "t.exr"), analytic_image(32))
    order = np.random.default_rng(0).permutation(len(uv))
    vals = uv[order]
    idx = np.argsort(order)  # vals[idx[k]] == uv[k]
    a = write_mesh_layer(str(tmp_path / "a.usda"), p, c, i, vals, idx, "vertex", tex)
    stage = Usd.Stage.Open(a)
    m = usd_read.read_mesh(stage, a, usd_read.find_mesh(stage, a, None, "source"), "source")
    assert np.allclose(m.uv.corners(), uv[i])


def test_one_file_may_hold_both_meshes(tmp_path):
    p, c, i, uv = grid_mesh(2, 2)
    tex = write_texture(str(tmp_path / "t.exr"), analytic_image(16))
    a = write_mesh_layer(str(tmp_path / "a.usda"), p, c, i, uv, None, "vertex", tex, extra_meshes=("Other",))
    stage = Usd.Stage.Open(a)
    other = UsdGeom.Mesh(stage.GetPrimAtPath("/World/Other"))
    other.CreateFaceVertexCountsAttr([int(x) for x in c])
    other.CreateFaceVertexIndicesAttr([int(x) for x in i])
    UsdGeom.PrimvarsAPI(other).CreatePrimvar("st", usdmorph_type(), "vertex").Set([tuple(x) for x in similarity(uv, 45)])
    stage.GetRootLayer().Save()
    r = usdmorph.morph(a, a, str(tmp_path / "m.usda"), source_prim="/World/Mesh", target_prim="/World/Other",
                       target_texture=tex)
    assert r.shared_uv.rotation_degrees == pytest.approx(45.0, abs=1e-4)


def usdmorph_type():
    from pxr import Sdf

    return Sdf.ValueTypeNames.TexCoord2fArray


def test_usdz_input(tmp_path, samples):
    src = os.path.join(samples, "box_to_sphere", "box.usda")
    usdz = str(tmp_path / "box.usdz")
    assert UsdUtils.CreateNewUsdzPackage(src, usdz)
    r = usdmorph.morph(usdz, os.path.join(samples, "box_to_sphere", "sphere.usda"), str(tmp_path / "m.usdc"))
    assert r.report["source"]["texture"]["file"].endswith("box.usdz[box.png]")
    stage = Usd.Stage.Open(str(tmp_path / "m.usdc"))
    mesh = next(p for p in stage.Traverse() if p.IsA(UsdGeom.Mesh))
    assert mesh.GetAttribute("usdmorph:source:texture").Get().endswith("box.usdz[box.png]")
    assert zipfile.is_zipfile(usdz)


def test_non_ascii_and_spaces_in_paths(tmp_path):
    s, t, *_ = disc_mesh_pair(str(tmp_path / "ünï cødé"), 0, 30)
    out = tmp_path / "tëxtüre out" / "m.usdc"
    usdmorph.morph(s, t, str(out))
    assert out.is_file()


def test_8bit_textures_are_linearised_and_float_ones_are_not(tmp_path):
    img = analytic_image(32)
    png = write_texture(str(tmp_path / "t.png"), img)  # write_png encodes linear -> sRGB
    exr = write_texture(str(tmp_path / "t.exr"), img)
    a = image_io.read_texture(png)
    b = image_io.read_texture(exr)
    assert a.source_color_space == "sRGB" and b.source_color_space == "linear"
    assert np.abs(a.pixels - img).max() < 0.01  # 8-bit sRGB quantisation, decoded back to linear
    assert np.abs(b.pixels - img).max() < 1e-6
    raw = image_io.read_texture(png, color_space="raw")
    assert np.abs(raw.pixels - image_io.linear_to_srgb(img)).max() < 0.003


def test_greyscale_texture_becomes_rgb(tmp_path):
    import OpenImageIO as oiio

    path = str(tmp_path / "g.png")
    grey = (np.linspace(0, 255, 64).reshape(8, 8, 1)).astype(np.uint8)
    out = oiio.ImageOutput.create(path)
    out.open(path, oiio.ImageSpec(8, 8, 1, "uint8"))
    out.write_image(grey)
    out.close()
    img = image_io.read_texture(path)
    assert img.pixels.shape == (8, 8, 3) and np.allclose(img.pixels[..., 0], img.pixels[..., 2])


def test_end_to_end_fidelity_through_the_written_exrs(tmp_path):
    """Through the whole pipeline (EXR written as half and read back): the warped source
    sampled at the shared st of interior points equals the analytic source at its st."""
    size = 256
    s, t, base, su, tu = disc_mesh_pair(str(tmp_path / "pair"), 20, 160, size=size, n=12)
    r = usdmorph.morph(s, t, str(tmp_path / "m.usdc"))
    tris = r.shared_uv.corners()  # per corner
    from usdmorph.mesh import triangulate

    _p, counts, indices, _b = grid_mesh(12, 12)
    tri = triangulate(counts)
    u_tri = tris[tri.corners]
    for uv, path, phase in ((su, r.textures[0], 0.0), (tu, r.textures[1], 0.37)):
        warped = image_io.read_texture(path).pixels
        at_shared, at_input = interior_points(u_tri, uv[indices][tri.corners], 20000, seed=3)
        db = psnr(bilinear(warped, at_shared), analytic(at_input, phase))
        print(f"end-to-end PSNR (phase {phase}): {db:.1f} dB")
        assert db > 80.0, db  # the default bicubic filter (bilinear: 76-78 dB)
