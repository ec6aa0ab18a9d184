"""The committed sample_stages/ are what sample_stages/build.py makes, and they are the
thesis's two cases."""

import os
import subprocess
import sys

import numpy as np
import pytest
from conftest import SAMPLES
from pxr import Usd, UsdGeom

from usdmorph.read import image_read

FILES = ["box_to_sphere/box.usda", "box_to_sphere/sphere.usda", "box_to_sphere/box.png", "box_to_sphere/sphere.exr",
         "blob_to_peanut/blob.usda", "blob_to_peanut/peanut.usda", "blob_to_peanut/blob.png", "blob_to_peanut/peanut.exr"]


@pytest.fixture(scope="module")
def rebuilt(tmp_path_factory):
    out = tmp_path_factory.mktemp("samples")
    subprocess.run([sys.executable, os.path.join(SAMPLES, "build.py"), str(out)], check=True, capture_output=True)
    return out


@pytest.mark.parametrize("name", FILES)
def test_committed_samples_match_the_build_script(rebuilt, name):
    committed, fresh = os.path.join(SAMPLES, name), os.path.join(rebuilt, name)
    if name.endswith(".usda"):
        assert open(committed, encoding="utf-8").read() == open(fresh, encoding="utf-8").read()
    else:
        a, b = image_read.read_texture(committed).pixels, image_read.read_texture(fresh).pixels
        assert np.array_equal(a, b)


@pytest.mark.parametrize("layer,points,faces,size", [
    ("box_to_sphere/box.usda", 32, 60, 256), ("box_to_sphere/sphere.usda", 32, 60, 256),
    ("blob_to_peanut/blob.usda", 242, 480, 512), ("blob_to_peanut/peanut.usda", 242, 480, 512),
])
def test_samples_are_the_thesis_cases(layer, points, faces, size):
    stage = Usd.Stage.Open(os.path.join(SAMPLES, layer))
    mesh = UsdGeom.Mesh(next(p for p in stage.Traverse() if p.IsA(UsdGeom.Mesh)))
    assert len(mesh.GetPointsAttr().Get()) == points and len(mesh.GetFaceVertexCountsAttr().Get()) == faces
    tex = [p for p in stage.Traverse() if p.GetName() == "Texture"][0].GetAttribute("inputs:file").Get().resolvedPath
    assert image_read.image_size(tex) == (size, size)
