"""GeomSubsets (issue 25, item 1): the source mesh's face subsets are kept on the output mesh,
names, families, family types and faces as read, a materialBind subset bound to the morph's
material; a subset listing a face the mesh does not have is refused, naming it, with nothing
written."""

from __future__ import annotations

import os
import shutil

import pytest
from conftest import SAMPLES, run
from pxr import Usd, UsdGeom, UsdShade, Vt
from stage_checks import validation_errors

import usdmorph
from usdmorph.errors import ExitCode


def _with_subsets(folder, subsets):
    """The bundled box, with ``subsets`` {name: (family, faces)} under its mesh."""
    shutil.copytree(os.path.join(SAMPLES, "box_to_sphere"), folder)
    path = str(folder / "box.usda")
    stage = Usd.Stage.Open(path)
    mesh = UsdGeom.Mesh(next(p for p in stage.Traverse() if p.IsA(UsdGeom.Mesh)))
    families = set()
    for name, (family, faces) in subsets.items():
        UsdGeom.Subset.CreateGeomSubset(mesh, name, UsdGeom.Tokens.face, Vt.IntArray(faces), family)
        families.add(family)
    if "materialBind" in families:
        UsdGeom.Subset.SetFamilyType(mesh, "materialBind", UsdGeom.Tokens.nonOverlapping)
    stage.GetRootLayer().Save()
    return path, str(folder / "sphere.usda"), len(mesh.GetFaceVertexCountsAttr().Get())


def test_the_source_subsets_are_kept_and_bound_to_the_morph(tmp_path):
    faces = 60
    lid, body = list(range(0, 12)), list(range(12, faces))
    source, target, count = _with_subsets(tmp_path / "in", {"Lid": ("materialBind", lid), "Body": ("materialBind", body),
                                                            "Eyes": ("parts", [3, 4, 5])})
    assert count == faces
    r = usdmorph.morph(source, target, str(tmp_path / "m.usdc"))
    stage = Usd.Stage.Open(r.output)
    mesh = UsdGeom.Mesh(next(p for p in stage.Traverse() if p.IsA(UsdGeom.Mesh)))
    got = {s.GetPrim().GetName(): (s.GetFamilyNameAttr().Get(), list(s.GetIndicesAttr().Get()))
           for s in UsdGeom.Subset.GetAllGeomSubsets(mesh)}
    assert got == {"Lid": ("materialBind", lid), "Body": ("materialBind", body), "Eyes": ("parts", [3, 4, 5])}
    assert UsdGeom.Subset.GetFamilyType(mesh, "materialBind") == UsdGeom.Tokens.nonOverlapping
    morph_material = UsdShade.MaterialBindingAPI(mesh.GetPrim()).ComputeBoundMaterial()[0].GetPath()
    for subset in UsdGeom.Subset.GetAllGeomSubsets(mesh):
        bound = UsdShade.MaterialBindingAPI(subset.GetPrim()).ComputeBoundMaterial()[0]
        assert bound and bound.GetPath() == morph_material  # every face draws with the morph's material
    valid, why = UsdGeom.Subset.ValidateFamily(mesh, UsdGeom.Tokens.face, "materialBind")
    assert valid, why
    assert validation_errors(stage) == []  # usd-core's own validators


@pytest.mark.parametrize("faces", [[0, 1, 999], [-1]])
def test_a_subset_with_a_face_the_mesh_lacks_is_refused(tmp_path, capsys, faces):
    source, target, _n = _with_subsets(tmp_path / "in", {"Bad": ("materialBind", faces)})
    out = tmp_path / "out" / "m.usdc"
    code, _o, err = run([source, target, "-o", out], capsys)
    assert code == ExitCode.DATA, err
    line = err.strip().splitlines()[-1]
    assert "GeomSubset </Box/Mesh/Bad>" in line and "box.usda" in line and "fix its indices" in line, line
    assert not out.exists() and not (tmp_path / "out").exists()
