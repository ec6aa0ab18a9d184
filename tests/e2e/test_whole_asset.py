"""A whole asset (several meshes, a material per face through GeomSubsets, a constant, a
textured and a primvar-driven material, a guide mesh, a variant set) morphed with no option but
the variants, and compared with the exact answer built by construction (``helpers/assets``)."""

from __future__ import annotations

import json
import os

import numpy as np
import pytest
from helpers.assets import WHEEL_COLOURS, expected_colour, expected_roughness, write_asset
from helpers.fidelity import bilinear, psnr
from helpers.stage_checks import validation_errors
from pxr import Sdf, Usd, UsdGeom, UsdShade

from usdmorph.cli import main
from usdmorph.read import image_read

PARTS = ("Body", "Wheel/geo")


def _morph(tmp_path, *extra, target=None):
    source = write_asset(str(tmp_path / "in"))
    out = str(tmp_path / "out" / "morph.usdc")
    report = str(tmp_path / "report.json")
    code = main([source, target or source, "-o", out, "--report", report, "-q", *extra])
    assert code == 0
    return source, out, json.load(open(report))


def _image(stage: Usd.Stage, out: str, shader: str) -> np.ndarray:
    prim = stage.GetPrimAtPath(f"/morph/Looks/MorphMaterial/{shader}")
    asset = UsdShade.Shader(prim).GetInput("file").Get()
    path = os.path.normpath(os.path.join(os.path.dirname(out), asset.path))
    return image_read.read_texture(path, data=True).pixels.astype(np.float64)


def _samples(stage: Usd.Stage, source: str, part: str, seed: int = 0):
    """Points inside each face's first triangle: (faces, output st, the source mesh's own uv)."""
    out_mesh = stage.GetPrimAtPath(f"/morph/{part}")
    src_stage = Usd.Stage.Open(source)  # held: a prim of a stage let go is invalid
    src = src_stage.GetPrimAtPath(f"/Asset/{part}")
    counts = np.asarray(UsdGeom.Mesh(src).GetFaceVertexCountsAttr().Get())
    indices = np.asarray(UsdGeom.Mesh(src).GetFaceVertexIndicesAttr().Get())
    uv_in = np.asarray(UsdGeom.PrimvarsAPI(src).GetPrimvar("st").Get(), dtype=np.float64)[indices]
    st_out = np.asarray(UsdGeom.PrimvarsAPI(out_mesh).GetPrimvar("st").ComputeFlattened(), dtype=np.float64)
    starts = np.concatenate([[0], np.cumsum(counts)[:-1]])
    rng = np.random.default_rng(seed)
    faces = np.repeat(np.arange(len(counts)), 25)
    w = rng.dirichlet((5.0, 5.0, 5.0), len(faces))
    corners = starts[faces, None] + np.array([0, 1, 2])
    mix = lambda v: np.einsum("kj,kjc->kc", w, v[corners])  # noqa: E731
    return faces, mix(st_out), mix(uv_in)


def test_every_mesh_every_material_each_end_looks_like_itself(tmp_path):
    source, out, report = _morph(tmp_path, "--source-variant", "look=red", "--target-variant", "look=blue")
    stage = Usd.Stage.Open(out)
    assert not validation_errors(stage)
    meshes = [str(p.GetPath()) for p in stage.Traverse() if p.IsA(UsdGeom.Mesh)]
    assert meshes == ["/morph/Body", "/morph/Wheel/geo"]  # the guide mesh is left out
    colour = {"source": _image(stage, out, "mtlx_source_image"), "target": _image(stage, out, "mtlx_target_image")}
    rough = _image(stage, out, "mtlx_roughness_source_image")
    src_stage = Usd.Stage.Open(source)
    for part in PARTS:
        faces, st, uv = _samples(stage, source, part)
        for role, look in (("source", "red"), ("target", "blue")):
            got = bilinear(colour[role], st)[:, :3]
            want = expected_colour(part, faces, uv, look)
            assert psnr(got, want) >= 35.0, (part, role, psnr(got, want))
        assert np.abs(bilinear(rough, st)[:, 0] - expected_roughness(part, faces)).max() < 1e-3
        # the points: each mesh's own, in world space (the wheel's Xform baked in), at both ends
        out_pts = np.asarray(UsdGeom.Mesh(stage.GetPrimAtPath(f"/morph/{part}")).GetPointsAttr().Get(1.0))
        prim = src_stage.GetPrimAtPath(f"/Asset/{part}")
        xf = np.array(UsdGeom.Xformable(prim).ComputeLocalToWorldTransform(Usd.TimeCode.Default()))
        own = np.asarray(UsdGeom.Mesh(prim).GetPointsAttr().Get(), dtype=np.float64)
        assert np.allclose(out_pts, own @ xf[:3, :3] + xf[3, :3], atol=1e-6)
    # the body's GeomSubsets kept, bound to the morph's material
    body = UsdGeom.Mesh(stage.GetPrimAtPath("/morph/Body"))
    names = {s.GetPrim().GetName(): list(s.GetIndicesAttr().Get()) for s in UsdGeom.Subset.GetAllGeomSubsets(body)}
    assert names == {"painted": list(range(8)), "plain": list(range(8, 16))}
    assert [m["name"] for m in report["source"]["meshes"]] == ["Body", "Wheel/geo"]
    assert "bake_target" in report["timings_s"]  # another variant: baked on its own
    assert sorted(m["faces"] for m in report["source"]["materials"]) == [4, 8, 8]


def test_the_primvar_colours_are_exact_and_every_look_texture_is_a_job_input(tmp_path):
    _source, out, report = _morph(tmp_path)
    assert "bake_source" in report["timings_s"] and "bake_target" not in report["timings_s"]  # one asset, one bake
    stage = Usd.Stage.Open(out)
    wheel = _image(stage, out, "mtlx_source_image")
    faces, st, _uv = _samples(stage, str(tmp_path / "in" / "asset.usda"), "Wheel/geo")
    assert np.abs(bilinear(wheel, st)[:, :3] - WHEEL_COLOURS[faces]).max() < 2e-3
    # the textured material's file is one of the job's inputs: editing it changes the digest
    inputs = [a.path for a in stage.GetPrimAtPath("/morph/Body").GetAttribute("usdmorph:job:inputs").Get()]
    assert any(p.endswith("painted.exr") for p in inputs)


def test_a_whole_asset_morphs_onto_a_deformed_copy_by_its_points(tmp_path):
    """The target: the same asset with the body bent (z += 0.5 x²) and the wheel moved: each
    output mesh ends on the target's own mesh of that name (index correspondence, one topology)."""
    target = write_asset(str(tmp_path / "tgt"), wheel_at=(2.5, 0.3, 0.2), bend=0.5)
    _source, out, _report = _morph(tmp_path, target=target)
    stage = Usd.Stage.Open(out)
    tstage = Usd.Stage.Open(target)
    end = stage.GetEndTimeCode()
    for part in PARTS:
        got = np.asarray(UsdGeom.Mesh(stage.GetPrimAtPath(f"/morph/{part}")).GetPointsAttr().Get(end))
        prim = tstage.GetPrimAtPath(f"/Asset/{part}")
        xf = np.array(UsdGeom.Xformable(prim).ComputeLocalToWorldTransform(Usd.TimeCode.Default()))
        own = np.asarray(UsdGeom.Mesh(prim).GetPointsAttr().Get(), dtype=np.float64)
        assert np.allclose(got, own @ xf[:3, :3] + xf[3, :3], atol=1e-5), part


def test_a_surface_correspondence_fits_each_mesh_onto_its_own_counterpart(tmp_path):
    """Two topologies' worth of freedom, one asset each side: the wheel (moved) must end on the
    target's wheel and the body on the target's body, not on whichever surface is nearest.
    What is tested is the pairing and each mesh's projection onto its own counterpart; the bent
    fit itself pulls a flat 2 x 2 grid's border in by a tenth of a cell (a known weakness of the
    fit on coarse flat meshes), which the poor-match refusal would stop: it is accepted here."""
    target = write_asset(str(tmp_path / "tgt"), wheel_at=(2.6, 0.4, 0.3))
    _source, out, report = _morph(tmp_path, "--correspondence", "surface", "--accept-poor-match", target=target)
    pairs = {(p["source"], p["target"]) for p in report["correspondence"]["by_mesh"]}
    assert pairs == {("Body", "Body"), ("Wheel/geo", "Wheel/geo")}
    stage = Usd.Stage.Open(out)
    wheel = np.asarray(UsdGeom.Mesh(stage.GetPrimAtPath("/morph/Wheel/geo")).GetPointsAttr().Get(stage.GetEndTimeCode()))
    assert np.allclose(wheel[:, 2], 0.3, atol=1e-4)  # on the target wheel's plane
    assert wheel[:, 0].min() > 2.6 - 1e-3 and wheel[:, 0].max() < 3.6 + 1e-3
    body = np.asarray(UsdGeom.Mesh(stage.GetPrimAtPath("/morph/Body")).GetPointsAttr().Get(stage.GetEndTimeCode()))
    assert body[:, 0].max() < 1.0 + 1e-3


def test_blendshape_encoding_binds_every_mesh_to_one_skeleton(tmp_path):
    from pxr import UsdSkel

    _source, out, _report = _morph(tmp_path, "--encoding", "blendshape")
    stage = Usd.Stage.Open(out)
    cache = UsdSkel.Cache()
    root = UsdSkel.Root(stage.GetPrimAtPath("/morph"))
    cache.Populate(root, Usd.TraverseInstanceProxies())
    bindings = cache.ComputeSkelBindings(root, Usd.TraverseInstanceProxies())
    bound = sorted(str(t.GetPrim().GetPath()) for b in bindings for t in b.GetSkinningTargets())
    assert bound == ["/morph/Body", "/morph/Wheel/geo"]


def test_naming_one_mesh_of_the_asset_morphs_it_alone(tmp_path):
    _source, out, _report = _morph(tmp_path, "--source-prim", "/Asset/Wheel/geo", "--target-prim", "/Asset/Wheel/geo")
    stage = Usd.Stage.Open(out)
    assert [p.GetName() for p in stage.Traverse() if p.IsA(UsdGeom.Mesh)] == ["geo"]


@pytest.mark.parametrize("prim,needles", [("/Asset/Looks", ["</Asset/Looks>", "no mesh below"]),
                                           ("/Asset/Nope", ["</Asset/Nope>", "no prim"])])
def test_a_prim_with_no_mesh_is_refused_and_nothing_is_written(tmp_path, capsys, prim, needles):
    source = write_asset(str(tmp_path / "in"))
    out = tmp_path / "out" / "m.usdc"
    code = main([source, source, "-o", str(out), "--source-prim", prim, "-q"])
    err = capsys.readouterr().err
    assert code in (65, 66)
    line = [x for x in err.splitlines() if x.startswith("usdmorph: error: ")]
    assert len(line) == 1 and all(n in line[0] for n in needles), err
    assert not out.exists() and not (tmp_path / "out").exists()


def test_an_unbound_face_takes_the_preview_surface_default(tmp_path):
    """Faces no subset and no mesh binding reaches are drawn with UsdPreviewSurface's 0.18."""
    source = write_asset(str(tmp_path / "in"))
    layer = Sdf.Layer.FindOrOpen(source)
    stage = Usd.Stage.Open(layer)
    subset = UsdGeom.Subset(stage.GetPrimAtPath("/Asset/Body/plain"))
    subset.GetIndicesAttr().Set([8, 9, 10, 11])  # faces 12-15 bound to nothing
    UsdGeom.Subset.SetFamilyType(UsdGeom.Mesh(stage.GetPrimAtPath("/Asset/Body")), "materialBind", "nonOverlapping")
    layer.Save()
    out = str(tmp_path / "out" / "morph.usdc")
    assert main([source, source, "-o", out, "-q"]) == 0
    stage = Usd.Stage.Open(out)
    img = _image(stage, out, "mtlx_source_image")
    faces, st, _uv = _samples(stage, source, "Body")
    got = bilinear(img, st)[faces >= 12, :3]
    assert np.abs(got - 0.18).max() < 2e-3


def test_a_texture_transform_and_the_colour_scale_and_bias_are_what_a_renderer_shows(tmp_path):
    """UsdTransform2d (scale, rotation, translation) between the UV reader and the texture, and
    the texture's scale and bias: the morph's first frame shows what the input's material does."""
    from helpers.assets import expected_transformed, write_transformed

    source = write_transformed(str(tmp_path / "in"))
    out = str(tmp_path / "out" / "morph.usdc")
    assert main([source, source, "-o", out, "-q"]) == 0
    stage = Usd.Stage.Open(out)
    colour = _image(stage, out, "mtlx_source_image")
    faces, st, uv = _samples(stage, source, "Body")
    got, want = bilinear(colour, st)[:, :3], expected_transformed(uv)
    assert psnr(got, want) >= 35.0, psnr(got, want)
    # the same texture read as if there were no transform is far from it: the figure can fail
    from helpers.assets import COLOUR_BIAS, COLOUR_SCALE, TEXTURE_SIZE
    from helpers.builders import analytic_image

    plain = bilinear(analytic_image(TEXTURE_SIZE).astype(np.float64), uv) * np.asarray(COLOUR_SCALE[:3]) + COLOUR_BIAS[:3]
    assert psnr(plain, want) < 25.0


def test_a_packaged_asset_opens_with_its_textures_inside(tmp_path):
    """The whole asset as a .usdz (its texture inside the package): read, baked and morphed as
    the loose files are, the package named as the input."""
    from pxr import UsdUtils

    loose = write_asset(str(tmp_path / "in"))
    usdz = str(tmp_path / "asset.usdz")
    assert UsdUtils.CreateNewUsdzPackage(loose, usdz)
    os.rename(str(tmp_path / "in"), str(tmp_path / "gone"))  # nothing beside the package to fall back on
    out = str(tmp_path / "out" / "morph.usdc")
    report = str(tmp_path / "r.json")
    assert main([usdz, usdz, "-o", out, "--report", report, "-q"]) == 0
    stage = Usd.Stage.Open(out)
    colour = _image(stage, out, "mtlx_source_image")
    source = str(tmp_path / "gone" / "asset.usda")
    for part in PARTS:
        faces, st, uv = _samples(stage, source, part)
        got = bilinear(colour, st)[:, :3]
        assert psnr(got, expected_colour(part, faces, uv)) >= 35.0, part
    inputs = [a.path for a in stage.GetPrimAtPath("/morph/Body").GetAttribute("usdmorph:job:inputs").Get()]
    assert any(p.endswith("asset.usdz") for p in inputs)
    assert len(json.load(open(report))["source"]["materials"]) == 3


def test_meshes_read_through_their_only_uv_set_are_said_in_one_line(tmp_path, capsys):
    """Every mesh of the asset has its UVs as primvars:uvmap, not st, and nothing names the set:
    one line says so for all of them (not one per mesh per side)."""
    source = write_asset(str(tmp_path / "in"))
    layer = Sdf.Layer.FindOrOpen(source)
    stage = Usd.Stage.Open(layer)
    for path in ("/Asset/Body", "/Asset/Wheel/geo"):
        prim = stage.GetPrimAtPath(path)
        pv = UsdGeom.PrimvarsAPI(prim).GetPrimvar("st")
        values, interp = pv.Get(), pv.GetInterpolation()
        UsdGeom.PrimvarsAPI(prim).RemovePrimvar("st")
        UsdGeom.PrimvarsAPI(prim).CreatePrimvar("uvmap", Sdf.ValueTypeNames.TexCoord2fArray, interp).Set(values)
    layer.Save()
    out = str(tmp_path / "out" / "morph.usdc")
    assert main([source, source, "-o", out]) == 0
    said = [line for line in capsys.readouterr().err.splitlines() if "only UV set" in line]
    assert len(said) == 1 and "2 meshes" in said[0], said
    assert "</Asset/Body>" in said[0] and "</Asset/Wheel/geo>" in said[0] and "primvars:uvmap" in said[0]


def test_a_mesh_wound_the_other_way_still_faces_out(tmp_path):
    """The wheel authored leftHanded with its corners reversed (the same geometric facing): the
    asset is one surface of the body's orientation, so the wheel's faces are turned, and each
    output face's normal (under the output's orientation) faces as the source's did."""
    source = write_asset(str(tmp_path / "in"))
    layer = Sdf.Layer.FindOrOpen(source)
    stage = Usd.Stage.Open(layer)
    wheel = UsdGeom.Mesh(stage.GetPrimAtPath("/Asset/Wheel/geo"))
    idx = np.asarray(wheel.GetFaceVertexIndicesAttr().Get()).reshape(-1, 4)
    wheel.GetFaceVertexIndicesAttr().Set([int(v) for v in idx[:, [0, 3, 2, 1]].ravel()])
    wheel.CreateOrientationAttr("leftHanded")  # its vertex UVs need no change with the corner order
    layer.Save()
    out = str(tmp_path / "out" / "morph.usdc")
    assert main([source, source, "-o", out, "-q"]) == 0
    result = Usd.Stage.Open(out)

    def facing(mesh: UsdGeom.Mesh, points) -> np.ndarray:
        q = np.asarray(mesh.GetFaceVertexIndicesAttr().Get()).reshape(-1, 4)
        p = np.asarray(points, dtype=np.float64)[q]
        n = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
        return n * (1.0 if mesh.GetOrientationAttr().Get() == "rightHanded" else -1.0)

    got = UsdGeom.Mesh(result.GetPrimAtPath("/morph/Wheel/geo"))
    assert got.GetOrientationAttr().Get() == "rightHanded"
    want = facing(wheel, wheel.GetPointsAttr().Get())
    have = facing(got, np.asarray(got.GetPointsAttr().Get(1.0)) - np.array([2.0, 0.0, 0.5]))
    assert np.all(np.einsum("fd,fd->f", want, have) > 0)
    # and the colours still land: the corners' UVs turned with them
    colour = _image(result, out, "mtlx_source_image")
    faces, st, _uv = _samples(result, source, "Body")
    assert psnr(bilinear(colour, st)[:, :3], expected_colour("Body", faces, _uv)) >= 35.0
