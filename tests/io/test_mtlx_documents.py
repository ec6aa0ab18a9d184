"""MaterialX documents referenced into USD (issue 25, item 2): usd-core composes none of them,
so the mesh's binding points at a material that does not exist; usdmorph reads the document
with MaterialX's library. Exact answers by construction: the bundled box bound to a document
whose standard_surface reads box.png morphs texel for texel as the box bound to its own
UsdPreviewSurface; a constant base_color bakes to that colour; a broken document and a missing
material are exit 65 naming the document and the choices, with nothing written."""

from __future__ import annotations

import os
import shutil

import numpy as np
import pytest
from builders import bind_box_to_document
from conftest import SAMPLES, run

import usdmorph
from usdmorph.errors import ExitCode
from usdmorph.read import image_read

DOCUMENT = """<?xml version="1.0"?>
<materialx version="1.39" colorspace="lin_rec709">
  <nodegraph name="NG_Box">
    <image name="colour" type="color3">
      <input name="file" type="filename" value="box.png" colorspace="srgb_texture" />
    </image>
    <image name="rough" type="float">
      <input name="file" type="filename" value="box.png" />
    </image>
    <output name="base_color_output" type="color3" nodename="colour" />
    <output name="roughness_output" type="float" nodename="rough" />
  </nodegraph>
  <standard_surface name="SS_Box" type="surfaceshader">
    <input name="base_color" type="color3" nodegraph="NG_Box" output="base_color_output" />
    <input name="specular_roughness" type="float" nodegraph="NG_Box" output="roughness_output" />
    <input name="metalness" type="float" value="0.25" />
  </standard_surface>
  <surfacematerial name="M_Box" type="material">
    <input name="surfaceshader" type="surfaceshader" nodename="SS_Box" />
  </surfacematerial>
  <standard_surface name="SS_Flat" type="surfaceshader">
    <input name="base_color" type="color3" value="0.25, 0.5, 0.75" />
  </standard_surface>
  <surfacematerial name="M_Flat" type="material">
    <input name="surfaceshader" type="surfaceshader" nodename="SS_Flat" />
  </surfacematerial>
</materialx>
"""


def _box_bound_to(folder, material: str, document: str = DOCUMENT) -> str:
    """The bundled box, its mesh bound to ``material`` of box_look.mtlx referenced under /Box/Mtlx."""
    shutil.copytree(os.path.join(SAMPLES, "box_to_sphere"), folder)
    return bind_box_to_document(str(folder / "box.usda"), material, document)


def test_a_document_material_morphs_as_the_same_texture_through_usd_would(tmp_path):
    box = _box_bound_to(tmp_path / "in", "M_Box")
    sphere = os.path.join(SAMPLES, "box_to_sphere", "sphere.usda")
    plain = usdmorph.morph(os.path.join(SAMPLES, "box_to_sphere", "box.usda"), sphere, str(tmp_path / "plain" / "m.usdc"))
    through = usdmorph.morph(box, sphere, str(tmp_path / "mtlx" / "m.usdc"))
    texture = through.report["source"]["texture"]
    assert texture["file"].endswith("box.png") and "box_look.mtlx" in texture["found_on"] and texture["decoded_as"] == "sRGB"
    np.testing.assert_array_equal(image_read.read_texture(through.textures[0]).pixels,
                                  image_read.read_texture(plain.textures[0]).pixels)
    # the document's other inputs: a textured roughness (the image's first channel) and a constant metalness
    inputs = through.report["material_inputs"]
    assert "roughness" in inputs and inputs["roughness"]["files"], inputs.keys()
    assert "metallic" in inputs, inputs.keys()


def test_a_constant_base_colour_bakes_to_that_colour(tmp_path):
    box = _box_bound_to(tmp_path / "in", "M_Flat")
    r = usdmorph.morph(box, os.path.join(SAMPLES, "box_to_sphere", "sphere.usda"), str(tmp_path / "m.usdc"))
    assert r.report["source"]["texture"]["size"] == [4, 4] and "constant" in r.report["source"]["texture"]["found_on"]
    warped = image_read.read_texture(r.textures[0]).pixels
    np.testing.assert_allclose(warped.reshape(-1, warped.shape[-1])[:, :3].mean(axis=0), (0.25, 0.5, 0.75), atol=2e-3)


@pytest.mark.parametrize("material, document, needles", [
    ("M_Gone", DOCUMENT, ["box_look.mtlx", "has no material 'M_Gone'", "M_Box, M_Flat"]),
    ("M_Box", DOCUMENT.replace("</nodegraph>", "</nodegrph>"), ["box_look.mtlx", "does not parse at line 12"]),
])
def test_a_broken_document_or_a_missing_material_is_one_line_and_nothing_written(tmp_path, capsys, material, document, needles):
    box = _box_bound_to(tmp_path / "in", material, document)
    out = tmp_path / "out" / "m.usdc"
    code, _o, err = run([box, os.path.join(SAMPLES, "box_to_sphere", "sphere.usda"), "-o", out], capsys)
    assert code == ExitCode.DATA, err
    line = err.strip().splitlines()[-1]
    assert line.startswith("usdmorph: error: ") and all(n in line for n in needles), line
    assert not out.exists() and not (tmp_path / "out").exists()


TILED = DOCUMENT.replace('<image name="colour" type="color3">', '<tiledimage name="colour" type="color3">', 1).replace(
    '</image>\n    <image name="rough"', '  <input name="uvtiling" type="vector2" value="2.0, 2.0" />\n'
    '      <input name="uvoffset" type="vector2" value="0.25, 0.0" />\n    </tiledimage>\n    <image name="rough"', 1)


def _face_samples(stage, prim_path: str, n_per_face: int = 12, seed: int = 0):
    """(output-side prim's corner st at points inside each face's first triangle, the points'
    barycentric weights and corners): for comparing two stages of one topology."""
    from pxr import UsdGeom

    mesh = UsdGeom.Mesh(stage.GetPrimAtPath(prim_path))
    counts = np.asarray(mesh.GetFaceVertexCountsAttr().Get())
    starts = np.concatenate([[0], np.cumsum(counts)[:-1]])
    faces = np.repeat(np.arange(len(counts)), n_per_face)
    w = np.random.default_rng(seed).dirichlet((5.0, 5.0, 5.0), len(faces))
    return w, starts[faces, None] + np.array([0, 1, 2])


def _corner_st(stage, prim_path: str) -> np.ndarray:
    from pxr import UsdGeom

    prim = stage.GetPrimAtPath(prim_path)
    pv = UsdGeom.PrimvarsAPI(prim).GetPrimvar("st")
    values = np.asarray(pv.ComputeFlattened(), dtype=np.float64)
    if pv.GetInterpolation() == "faceVarying":
        return values
    return values[np.asarray(UsdGeom.Mesh(prim).GetFaceVertexIndicesAttr().Get())]


def test_a_tiledimage_reads_the_texture_at_its_tiled_and_offset_st(tmp_path):
    """tiledimage's uvtiling and uvoffset (st * tiling - offset, wrapping): the morph's first
    frame shows the box texture there, not at the mesh's own UVs."""
    from helpers.fidelity import bilinear, psnr
    from pxr import Usd

    box = _box_bound_to(tmp_path / "in", "M_Box", TILED)
    out = str(tmp_path / "out" / "m.usdc")
    r = usdmorph.morph(box, box, out)
    # the box's own UVs from the bundled layer (the copy's .mtlx reference is one usd-core cannot compose)
    stage, src = Usd.Stage.Open(out), Usd.Stage.Open(os.path.join(SAMPLES, "box_to_sphere", "box.usda"))
    out_mesh = next(str(p.GetPath()) for p in stage.Traverse() if p.GetTypeName() == "Mesh")
    w, corners = _face_samples(stage, out_mesh)
    mix = lambda v: np.einsum("kj,kjc->kc", w, v[corners])  # noqa: E731
    st_out, uv_in = mix(_corner_st(stage, out_mesh)), mix(_corner_st(src, "/Box/Mesh"))
    warped = image_read.read_texture(r.textures[0]).pixels.astype(np.float64)
    texture = image_read.read_texture(os.path.join(str(tmp_path / "in"), "box.png"), color_space="sRGB").pixels
    tiled = np.concatenate([np.concatenate([texture] * 3, axis=1)] * 3, axis=0).astype(np.float64)
    looked_up = (np.mod(uv_in * 2.0 - np.array([0.25, 0.0]), 1.0) + 1.0) / 3.0
    got, want = bilinear(warped, st_out)[:, :3], bilinear(tiled, looked_up)[:, :3]
    untransformed = bilinear(texture.astype(np.float64), uv_in)[:, :3]
    assert psnr(got, want) >= 30.0, psnr(got, want)
    assert psnr(untransformed, want) < psnr(got, want) - 10.0
