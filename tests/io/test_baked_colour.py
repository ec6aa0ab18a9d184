"""A colour no texture holds, baked into one (issue 25): a material's constant diffuseColor, or
a primvar (displayColor) read through a UsdPrimvarReader_float3, of every interpolation, over
the mesh's own UV map. Exact answers by construction: a colour linear in the UVs comes back at
every texel centre inside the map; per-face colours fill their faces."""

from __future__ import annotations

import numpy as np
import pytest
from builders import grid_mesh
from pxr import Sdf, Usd, UsdGeom, UsdShade, Vt

from usdmorph.raster import pixel_to_uv
from usdmorph.read import image_read
from usdmorph.read.image_bake import BAKE_SIZE
from usdmorph.read.usd_mesh import read_inputs


def _layer(path, interpolation: str | None, constant=None):
    """A planar 8 x 8 grid (st = its xy) whose material's diffuseColor is ``constant`` (no
    reader) or displayColor of ``interpolation`` through a UsdPrimvarReader_float3."""
    points, counts, indices, xy = grid_mesh(8, 8)
    stage = Usd.Stage.CreateNew(str(path))
    root = UsdGeom.Xform.Define(stage, "/World")
    stage.SetDefaultPrim(root.GetPrim())
    mesh = UsdGeom.Mesh.Define(stage, "/World/Mesh")
    mesh.CreatePointsAttr(Vt.Vec3fArray.FromNumpy(points.astype(np.float32)))
    mesh.CreateFaceVertexCountsAttr(Vt.IntArray([int(c) for c in counts]))
    mesh.CreateFaceVertexIndicesAttr(Vt.IntArray([int(i) for i in indices]))
    api = UsdGeom.PrimvarsAPI(mesh)
    api.CreatePrimvar("st", Sdf.ValueTypeNames.TexCoord2fArray, "vertex").Set(Vt.Vec2fArray.FromNumpy(xy.astype(np.float32)))
    material = UsdShade.Material.Define(stage, "/World/Looks/M")
    surface = UsdShade.Shader.Define(stage, "/World/Looks/M/Surface")
    surface.CreateIdAttr("UsdPreviewSurface")
    material.CreateSurfaceOutput().ConnectToSource(surface.ConnectableAPI(), "surface")
    diffuse = surface.CreateInput("diffuseColor", Sdf.ValueTypeNames.Color3f)
    expected = None
    if constant is not None:
        diffuse.Set(tuple(constant))
    else:
        reader = UsdShade.Shader.Define(stage, "/World/Looks/M/Reader")
        reader.CreateIdAttr("UsdPrimvarReader_float3")
        reader.CreateInput("varname", Sdf.ValueTypeNames.Token).Set("displayColor")
        diffuse.ConnectToSource(reader.ConnectableAPI(), "result")
        if interpolation == "vertex":  # linear in st: exact under barycentric interpolation
            values = np.column_stack([xy, np.full(len(xy), 0.5)])
        elif interpolation == "faceVarying":
            values = np.column_stack([xy[indices], np.full(len(indices), 0.25)])
        elif interpolation == "uniform":
            values = np.random.default_rng(0).random((len(counts), 3))
        else:
            values = np.array([[0.1, 0.6, 0.3]])
        expected = values
        pv = UsdGeom.PrimvarsAPI(mesh).CreatePrimvar("displayColor", Sdf.ValueTypeNames.Color3fArray, interpolation)
        pv.Set(Vt.Vec3fArray.FromNumpy(values.astype(np.float32)))
    UsdShade.MaterialBindingAPI.Apply(mesh.GetPrim()).Bind(material)
    stage.GetRootLayer().Save()
    return str(path), (points, counts, indices, xy), expected


def _baked(tmp_path, interpolation, constant=None):
    path, geometry, expected = _layer(tmp_path / "m.usda", interpolation, constant)
    scratch = tmp_path / "scratch"
    scratch.mkdir()
    src, _tgt, _notes = read_inputs(path, path, None, None, None, "st", None, None, None, None, str(scratch))
    return src, image_read.read_texture(src.texture.resolved).pixels, geometry, expected


def _inside_texels(size, xy_min=0.0, xy_max=1.0, margin=1.5):
    """(rows, columns, st) of the texels whose centres lie inside [xy_min, xy_max]² by more than
    ``margin`` texels (the rasteriser's cover, not its ring)."""
    y, x = np.nonzero(np.ones((size, size), bool))
    st = pixel_to_uv(np.column_stack([x, y]).astype(np.float64), size, size)
    keep = np.all((st > xy_min + margin / size) & (st < xy_max - margin / size), axis=1)
    return y[keep], x[keep], st[keep]


@pytest.mark.parametrize("interpolation, blue", [("vertex", 0.5), ("faceVarying", 0.25)])
def test_a_colour_linear_in_the_uvs_comes_back_at_every_texel(tmp_path, interpolation, blue):
    src, pixels, (_p, _c, _i, xy), _e = _baked(tmp_path, interpolation)
    assert pixels.shape == (BAKE_SIZE, BAKE_SIZE, 3) and "baked" in src.texture.origin
    lo, hi = xy.min(), xy.max()
    y, x, st = _inside_texels(BAKE_SIZE, lo, hi)
    want = np.column_stack([st, np.full(len(st), blue)])
    np.testing.assert_allclose(pixels[y, x], want, atol=2e-6)
    assert np.all(np.isfinite(pixels)) and pixels.min() >= 0.0  # the gutter holds the border's colour, not black


def test_per_face_colours_fill_their_faces(tmp_path):
    src, pixels, (_p, counts, indices, xy), values = _baked(tmp_path, "uniform")
    starts = np.r_[0, np.cumsum(counts)[:-1]]
    for f in (0, 17, len(counts) - 1):
        corners = xy[indices[starts[f]:starts[f] + counts[f]]]
        centre = corners.mean(axis=0)
        x = int(centre[0] * BAKE_SIZE)
        y = int((1.0 - centre[1]) * BAKE_SIZE)
        np.testing.assert_allclose(pixels[y, x], values[f], atol=1e-6)


@pytest.mark.parametrize("interpolation, constant, want", [
    ("constant", None, (0.1, 0.6, 0.3)),  # a constant displayColor
    (None, (0.7, 0.2, 0.05), (0.7, 0.2, 0.05)),  # an authored diffuseColor, no reader
])
def test_a_constant_colour_is_a_small_texture_of_that_colour(tmp_path, interpolation, constant, want):
    src, pixels, _g, _e = _baked(tmp_path, interpolation, constant)
    assert pixels.shape == (4, 4, 3)
    np.testing.assert_allclose(pixels.reshape(-1, 3), np.broadcast_to(want, (16, 3)), atol=1e-7)
    assert src.texture.identifier.endswith("m.usda")  # the record names the layer the colour came from
