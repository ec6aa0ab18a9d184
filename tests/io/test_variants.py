"""Variants (issue 25, item 3): --variant SET=NAME on both inputs, --source-variant and
--target-variant on one; the set is looked for on the default prim, then below it; an unknown
set or name is exit 64 naming what exists; the selections are in the report, the provenance
and the job digest, and a manifest row takes them as keys."""

from __future__ import annotations

import os
import shutil

import numpy as np
import pytest
from conftest import SAMPLES, run
from pxr import Usd, UsdGeom

import usdmorph
from usdmorph.errors import ExitCode
from usdmorph.options import MorphOptions, row_arguments
from usdmorph.read import image_read

ASSET = '''#usda 1.0
(
    defaultPrim = "Asset"
)

def Xform "Asset" (
    variants = {
        string modelVariant = "box"
    }
    prepend variantSets = "modelVariant"
)
{
    variantSet "modelVariant" = {
        "box" {
            def "Geo" (
                prepend references = @./box_to_sphere/box.usda@
            )
            {
            }
        }
        "sphere" {
            def "Geo" (
                prepend references = @./box_to_sphere/sphere.usda@
            )
            {
            }
        }
    }
}
'''


@pytest.fixture
def asset(tmp_path):
    """One layer whose modelVariant set holds the bundled box and sphere (as references)."""
    shutil.copytree(os.path.join(SAMPLES, "box_to_sphere"), tmp_path / "box_to_sphere")
    path = tmp_path / "asset.usda"
    path.write_text(ASSET)
    return str(path)


def _points(stage_path: str, time: float) -> np.ndarray:
    stage = Usd.Stage.Open(stage_path)
    mesh = next(UsdGeom.Mesh(p) for p in stage.Traverse() if p.IsA(UsdGeom.Mesh))
    return np.asarray(mesh.GetPointsAttr().Get(time))


def test_one_file_morphs_from_one_variant_into_another_as_the_two_layers_do(asset, tmp_path):
    box, sphere = (os.path.join(SAMPLES, "box_to_sphere", n) for n in ("box.usda", "sphere.usda"))
    direct = usdmorph.morph(box, sphere, str(tmp_path / "direct" / "m.usdc"))
    by_variant = usdmorph.morph(asset, asset, str(tmp_path / "variant" / "m.usdc"), target_variant="modelVariant=sphere")
    for t in (1.0, 48.0):  # the same points at both ends
        np.testing.assert_array_equal(_points(by_variant.output, t), _points(direct.output, t))
    for a, b in zip(direct.textures[:2], by_variant.textures[:2]):  # and the same warped textures, texel for texel
        np.testing.assert_array_equal(image_read.read_texture(a).pixels, image_read.read_texture(b).pixels)
    report = by_variant.report
    assert report["source"]["variants"] == {"modelVariant": "box"}  # the layer's own selection
    assert report["target"]["variants"] == {"modelVariant": "sphere"}
    stage = Usd.Stage.Open(by_variant.output)
    prim = next(p for p in stage.Traverse() if p.HasAPI("TextureMorphAPI"))
    assert list(prim.GetAttribute("usdmorph:target:variants").Get()) == ["modelVariant=sphere"]
    assert list(prim.GetAttribute("usdmorph:source:variants").Get()) == ["modelVariant=box"]
    # an input without variant sets writes no such attribute (its output is as before)
    plain_stage = Usd.Stage.Open(direct.output)
    plain = next(p for p in plain_stage.Traverse() if p.HasAPI("TextureMorphAPI"))
    assert not plain.GetAttribute("usdmorph:source:variants").HasAuthoredValue()


def test_variant_for_both_and_for_one_side(asset, tmp_path):
    # --variant selects on both; the side's own wins
    r = usdmorph.morph(asset, asset, str(tmp_path / "m.usdc"), variant="modelVariant=sphere",
                       source_variant="modelVariant=box")
    assert r.report["source"]["variants"] == {"modelVariant": "box"}
    assert r.report["target"]["variants"] == {"modelVariant": "sphere"}


@pytest.mark.parametrize("flag, value, needles", [
    ("--target-variant", "modelVariant=cube", ["no variant 'cube'", "box, sphere", "</Asset>"]),
    ("--variant", "shadingVariant=Red", ["no variant set 'shadingVariant'", "modelVariant (box, sphere)"]),
    ("--variant", "modelVariant", ["is not SET=NAME", "modelVariant=Fancy"]),
])
def test_an_unknown_set_or_name_is_a_usage_error_naming_the_choices(asset, tmp_path, capsys, flag, value, needles):
    out = tmp_path / "out" / "m.usdc"
    code, _o, err = run([asset, asset, "-o", out, flag, value], capsys)
    assert code == ExitCode.USAGE, err
    line = err.strip().splitlines()[-1]
    assert line.startswith("usdmorph: error: usage: ") and all(n in line for n in needles), line
    assert not out.exists() and not (tmp_path / "out").exists()


def test_the_selections_shape_the_job_digest_and_nothing_else_does():
    base = MorphOptions()
    with_variant = MorphOptions.from_flat({"target_variant": "modelVariant=sphere"})
    assert "target_variant" not in base.digest_fields()  # outputs made before variants stay current
    assert with_variant.digest_fields()["target_variant"] == (("modelVariant", "sphere"),)
    assert MorphOptions.from_flat({"variant": ["a=1", "b=2"]}).read.variant == (("a", "1"), ("b", "2"))


def test_a_manifest_row_takes_variants_as_keys():
    assert row_arguments({"source": "a", "target": "b", "output": "c", "target_variant": "modelVariant=sphere"},
                         str, "row 2") == ["--target-variant", "modelVariant=sphere"]
    assert row_arguments({"variant": ["modelVariant=Fancy", "shadingVariant=Red"]}, str, "row 2") == [
        "--variant", "modelVariant=Fancy", "--variant", "shadingVariant=Red"]
