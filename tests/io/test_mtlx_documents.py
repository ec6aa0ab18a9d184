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
