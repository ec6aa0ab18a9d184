"""Every point of the output stage (issue 2, section 6), on the bundled sample stages."""

import os
import shutil
import subprocess
import sys
import textwrap

import numpy as np
import pytest
from pxr import Sdf, Usd, UsdGeom, UsdShade
from stage_checks import materialx_errors, morph_stage_errors, validation_errors

import usdmorph
from usdmorph.errors import WriteError
from usdmorph.read import image_read
from usdmorph.write import usd_write

CASES = {
    "box_to_sphere": ("box_to_sphere/box.usda", "box_to_sphere/sphere.usda"),
    "blob_to_peanut": ("blob_to_peanut/blob.usda", "blob_to_peanut/peanut.usda"),
}


@pytest.fixture(scope="module", params=sorted(CASES))
def morphed(request, tmp_path_factory):
    src, tgt = (os.path.join(os.path.dirname(__file__), "..", "..", "sample_stages", p) for p in CASES[request.param])
    out = tmp_path_factory.mktemp(request.param) / f"{request.param}.usdc"
    result = usdmorph.morph(src, tgt, str(out), frames=(1, 48), fps=24)
    stage = Usd.Stage.Open(str(out))
    return request.param, src, tgt, result, stage


def _read(path):
    stage = Usd.Stage.Open(path)
    mesh = next(p for p in stage.Traverse() if p.IsA(UsdGeom.Mesh))
    return stage, UsdGeom.Mesh(mesh)


def _mesh(stage):
    meshes = [p for p in Usd.PrimRange(stage.GetDefaultPrim()) if p.IsA(UsdGeom.Mesh)]
    assert len(meshes) == 1
    return UsdGeom.Mesh(meshes[0])


def test_stage_metadata(morphed):
    _name, src, _tgt, _r, stage = morphed
    src_stage, _ = _read(src)
    assert stage.GetDefaultPrim()
    assert (stage.GetStartTimeCode(), stage.GetEndTimeCode()) == (1, 48)
    assert stage.GetTimeCodesPerSecond() == 24 and stage.GetFramesPerSecond() == 24
    assert UsdGeom.GetStageUpAxis(stage) == UsdGeom.GetStageUpAxis(src_stage)
    assert UsdGeom.GetStageMetersPerUnit(stage) == UsdGeom.GetStageMetersPerUnit(src_stage)


def test_points_morph_linearly_from_source_to_target(morphed):
    name, src, tgt, _r, stage = morphed
    mesh = _mesh(stage)
    _, smesh = _read(src)
    tstage, tmesh = _read(tgt)
    s = np.asarray(smesh.GetPointsAttr().Get(), float)
    t = np.asarray(tmesh.GetPointsAttr().Get(), float)
    if name == "blob_to_peanut":  # target is Z-up centimetres: into the source's Y-up metres
        assert UsdGeom.GetStageUpAxis(tstage) == "Z"
        t = np.stack([t[:, 0], t[:, 2], -t[:, 1]], axis=1) * 0.01
    pts = mesh.GetPointsAttr()
    assert pts.GetNumTimeSamples() == 2
    assert np.allclose(pts.Get(1), s, atol=1e-6)
    assert np.allclose(pts.Get(48), t, atol=1e-5)
    for frame in (10, 24.5, 40):
        w = (frame - 1) / 47
        assert np.allclose(pts.Get(frame), (1 - w) * s + w * t, atol=1e-5)
    extent = mesh.GetExtentAttr()
    assert extent.GetTimeSamples() == pts.GetTimeSamples()
    for time in pts.GetTimeSamples():
        lo, hi = np.asarray(extent.Get(time))
        p = np.asarray(pts.Get(time))
        assert np.allclose(lo, p.min(0)) and np.allclose(hi, p.max(0))


def test_topology_and_scheme_are_the_sources(morphed):
    _n, src, _t, _r, stage = morphed
    mesh = _mesh(stage)
    _, smesh = _read(src)
    assert list(mesh.GetFaceVertexCountsAttr().Get()) == list(smesh.GetFaceVertexCountsAttr().Get())
    assert list(mesh.GetFaceVertexIndicesAttr().Get()) == list(smesh.GetFaceVertexIndicesAttr().Get())
    assert mesh.GetSubdivisionSchemeAttr().Get() == smesh.GetSubdivisionSchemeAttr().Get()
    assert mesh.GetOrientationAttr().Get() == smesh.GetOrientationAttr().Get()


def test_one_shared_st_not_time_sampled(morphed):
    _n, _s, _t, result, stage = morphed
    pv = UsdGeom.PrimvarsAPI(_mesh(stage)).GetPrimvar("st")
    assert pv.GetTypeName() == Sdf.ValueTypeNames.TexCoord2fArray
    assert pv.GetInterpolation() in ("faceVarying", "vertex")
    assert pv.GetAttr().GetNumTimeSamples() == 0 and pv.GetIndicesAttr().GetNumTimeSamples() == 0
    flat = np.asarray(pv.ComputeFlattened(), float)
    assert np.allclose(flat, result.shared_uv.corners(), atol=1e-6)
    assert flat.min() >= 0 and flat.max() <= 1


def _connected(inp):
    src = inp.GetConnectedSources()[0]
    assert src, f"{inp.GetAttr().GetPath()} is not connected"
    return UsdShade.Shader(src[0].source.GetPrim()), src[0].sourceName


def test_materialx_network(morphed):
    _n, _s, _t, result, stage = morphed
    mesh = _mesh(stage)
    assert mesh.GetPrim().HasAPI(UsdShade.MaterialBindingAPI)
    material = UsdShade.MaterialBindingAPI(mesh).GetDirectBinding().GetMaterial()
    assert material
    surface, _ = _connected(material.GetSurfaceOutput("mtlx"))
    assert surface.GetIdAttr().Get() == "ND_UsdPreviewSurface_surfaceshader"
    mix, _ = _connected(surface.GetInput("diffuseColor"))
    assert mix.GetIdAttr().Get() == "ND_mix_color3"
    bg, _ = _connected(mix.GetInput("bg"))
    fg, _ = _connected(mix.GetInput("fg"))
    for image, name in ((bg, "source_warped.exr"), (fg, "target_warped.exr")):
        assert image.GetIdAttr().Get() == "ND_image_color3"
        file_attr = image.GetInput("file").GetAttr()
        assert file_attr.Get().path.endswith("/" + name)
        assert os.path.isfile(file_attr.Get().resolvedPath)
        assert file_attr.GetColorSpace() == "lin_rec709"
        reader, _ = _connected(image.GetInput("texcoord"))
        assert reader.GetIdAttr().Get() == "ND_geompropvalue_vector2"
        assert reader.GetInput("geomprop").Get() == "st"
    weight = mix.GetInput("mix").GetAttr()
    assert weight.Get(1) == 0.0 and weight.Get(48) == 1.0
    values = [weight.Get(f) for f in np.linspace(0, 50, 101)]
    assert all(b >= a for a, b in zip(values, values[1:]))


def test_universal_preview_surface_fallback(morphed):
    _n, _s, _t, result, stage = morphed
    material = UsdShade.MaterialBindingAPI(_mesh(stage)).GetDirectBinding().GetMaterial()
    preview, _ = _connected(material.GetSurfaceOutput())
    assert preview.GetIdAttr().Get() == "UsdPreviewSurface"
    tex, out = _connected(preview.GetInput("diffuseColor"))
    assert tex.GetIdAttr().Get() == "UsdUVTexture" and out == "rgb"
    assert tex.GetInput("sourceColorSpace").Get() == "raw"
    reader, _ = _connected(tex.GetInput("st"))
    assert reader.GetIdAttr().Get() == "UsdPrimvarReader_float2" and reader.GetInput("varname").Get() == "st"
    file_attr = tex.GetInput("file").GetAttr()
    times = file_attr.GetTimeSamples()
    assert len(times) == 5 and times[0] == 1
    for t in times:
        assert os.path.isfile(file_attr.Get(t).resolvedPath)
    # the key shown at START is the warped source, the one at END the warped target
    first = image_read.read_texture(file_attr.Get(1).resolvedPath).pixels
    last = image_read.read_texture(file_attr.Get(48).resolvedPath).pixels
    src = image_read.read_texture(result.textures[0]).pixels
    tgt = image_read.read_texture(result.textures[1]).pixels
    assert np.array_equal(first, src) and np.array_equal(last, tgt)


@pytest.mark.parametrize("usd_first", [False, True], ids=["usdmorph first", "usd first"])
def test_the_schema_is_known_whether_usd_or_usdmorph_is_imported_first(usd_first, tmp_path):
    # before USD loads, import usdmorph only names the schema folder in PXR_PLUGINPATH_NAME
    # (and does not load USD); after, it registers the plugin with USD's own call
    code = textwrap.dedent(f"""
        import sys
        {"from pxr import Usd" if usd_first else ""}
        import usdmorph
        loaded = "pxr.Usd" in sys.modules
        from pxr import Usd
        known = Usd.SchemaRegistry().FindAppliedAPIPrimDefinition("TextureMorphAPI") is not None
        print(loaded, known)
    """)
    env = {k: v for k, v in os.environ.items() if k != "PXR_PLUGINPATH_NAME"}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, check=True)
    assert out.stdout.split() == [str(usd_first), "True"], out.stderr


def _layer_naming(folder, textures):
    """A stage layer in ``folder`` naming ``textures`` in the ways a stage can: a default, an
    asset array, time samples, and a sublayer."""
    layer = Sdf.Layer.CreateNew(str(folder / "m.usda"))
    stage = Usd.Stage.Open(layer)
    prim = stage.DefinePrim("/M")
    prim.CreateAttribute("one", Sdf.ValueTypeNames.Asset).Set(Sdf.AssetPath(textures[0]))
    prim.CreateAttribute("many", Sdf.ValueTypeNames.AssetArray).Set(Sdf.AssetPathArray([textures[1]]))
    timed = prim.CreateAttribute("timed", Sdf.ValueTypeNames.Asset)
    for t, name in enumerate(textures[2:]):
        timed.Set(Sdf.AssetPath(name), t)
    layer.subLayerPaths.append("./sub.usda")
    layer.Save()
    return str(folder / "m.usda")


def test_the_read_back_finds_every_file_a_stage_names_and_misses_none(tmp_path):
    names = ["./t/a.exr", "./t/b.exr", "./t/c.exr", "./t/d.<UDIM>.exr"]
    Sdf.Layer.CreateNew(str(tmp_path / "sub.usda")).Save()
    path = _layer_naming(tmp_path, names)
    found = usd_write.named_assets(Sdf.Layer.OpenAsAnonymous(path), str(tmp_path))
    assert sorted(found) == sorted(os.path.normpath(tmp_path / n) for n in [*names, "./sub.usda"])
    os.makedirs(tmp_path / "t")
    for n in ("a.exr", "b.exr", "c.exr", "d.1001.exr"):
        (tmp_path / "t" / n).write_bytes(b"")
    assert all(usd_write._exists(f) for f in found)
    for gone in ("t/c.exr", "t/d.1001.exr", "sub.usda"):  # a time sample, a UDIM set's only tile, a sublayer
        os.rename(tmp_path / gone, tmp_path / (gone + ".away"))
        missing = [f for f in found if not usd_write._exists(f)]
        assert missing == [os.path.normpath(tmp_path / gone.replace("1001", "<UDIM>"))]
        os.rename(tmp_path / (gone + ".away"), tmp_path / gone)


def test_verifying_a_stage_does_not_open_the_inputs_its_provenance_names(tmp_path):
    # UsdUtils.ComputeAllDependencies opened (parsed) the input layers the provenance names; the
    # read-back needs only the stage's own files. The input here does not parse: opening it at
    # all prints USD's syntax error.
    (tmp_path / "input.usda").write_text("#usda 1.0\n( this is not usd\n")
    stage = Usd.Stage.CreateNew(str(tmp_path / "m.usda"))
    mesh = UsdGeom.Mesh.Define(stage, "/M")
    mesh.GetPointsAttr().Set([(0.0, 0.0, 0.0)], 1)
    mesh.GetPointsAttr().Set([(1.0, 0.0, 0.0)], 2)
    mesh.GetPrim().CreateAttribute("usdmorph:source:layer", Sdf.ValueTypeNames.Asset).Set(Sdf.AssetPath("./input.usda"))
    stage.Save()
    code = f"from usdmorph.write.usd_write import verify_stage; verify_stage({str(tmp_path / 'm.usda')!r}, 2); print('ok')"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert out.stdout.split() == ["ok"], out.stderr
    assert "input.usda" not in out.stderr, out.stderr


def test_a_stage_whose_texture_went_missing_fails_its_read_back(morphed, tmp_path):
    _n, _src, _tgt, result, stage = morphed
    here = os.path.dirname(stage.GetRootLayer().realPath)
    copy = tmp_path / "copy"
    shutil.copytree(here, copy)
    staged = copy / os.path.basename(stage.GetRootLayer().realPath)
    samples = UsdGeom.Mesh(next(p for p in stage.Traverse() if p.IsA(UsdGeom.Mesh))).GetPointsAttr().GetNumTimeSamples()
    gone = copy / os.path.relpath(result.textures[1], here)
    usd_write.verify_stage(str(staged), samples, str(gone.parent))
    os.remove(gone)
    with pytest.raises(WriteError, match="names files that are not there"):
        usd_write.verify_stage(str(staged), samples, str(gone.parent))


def test_the_fallback_keys_are_the_cross_fades_of_the_warped_ends(morphed):
    # the keys are blended straight into half floats as they are written (write_exr_blend)
    _n, _s, _t, result, stage = morphed
    folder = os.path.dirname(result.textures[0])
    src = image_read.read_texture(os.path.join(folder, "source_warped.exr")).pixels
    tgt = image_read.read_texture(os.path.join(folder, "target_warped.exr")).pixels
    keys = sorted(n for n in os.listdir(folder) if n.startswith("blend_"))
    assert keys
    for name in keys:
        path = os.path.join(folder, name)
        w = float(image_read.oiio.ImageInput.open(path).spec().get_string_attribute("usdmorph:blendWeight"))
        assert 0 < w < 1
        key = image_read.read_texture(path).pixels
        # the ends were rounded to half on their own: within half's rounding of the blend
        np.testing.assert_allclose(key, (1 - w) * src + w * tgt, rtol=2e-3, atol=2e-4)


def test_texture_morph_api_records_provenance(morphed):
    _n, src, tgt, result, stage = morphed
    prim = _mesh(stage).GetPrim()
    assert prim.HasAPI("TextureMorphAPI")
    assert prim.GetAttribute("usdmorph:uv:method").Get() == "arap"
    q = result.report["shared_uv"]["quality"]
    assert prim.GetAttribute("usdmorph:uv:charts").Get() == q["charts"] >= 1
    assert prim.GetAttribute("usdmorph:uv:flippedTriangles").Get() == q["flipped_triangles"] == 0
    assert prim.GetAttribute("usdmorph:uv:overlap").Get() == pytest.approx(q["overlap"]) and q["overlap"] == 0
    assert prim.GetAttribute("usdmorph:uv:source:angleDistortionP95").Get() == pytest.approx(
        q["inputs"]["source"]["distortion"]["angle"]["p95"], rel=1e-6)
    assert prim.GetAttribute("usdmorph:uv:blend").Get() == pytest.approx(0.5)
    assert prim.GetAttribute("usdmorph:uv:rotationDegrees").Get() == pytest.approx(result.shared_uv.rotation_degrees, abs=1e-3)
    assert prim.GetAttribute("usdmorph:version").Get() == usdmorph.__version__
    assert prim.GetAttribute("usdmorph:source:primPath").Get().endswith("/Mesh")
    layer_dir = os.path.dirname(stage.GetRootLayer().realPath)
    assert os.path.samefile(os.path.join(layer_dir, prim.GetAttribute("usdmorph:source:layer").Get().path), src)
    assert os.path.samefile(os.path.join(layer_dir, prim.GetAttribute("usdmorph:target:layer").Get().path), tgt)
    assert os.path.samefile(prim.GetAttribute("usdmorph:source:layer").Get().resolvedPath, src)
    assert os.path.isfile(prim.GetAttribute("usdmorph:warped:sourceTexture").Get().resolvedPath)


def test_stage_passes_usd_validators_and_materialx(morphed):
    stage = morphed[4]
    assert validation_errors(stage) == []
    assert materialx_errors(stage) == []


def test_rotation_of_the_samples_is_recovered(morphed):
    name, *_rest, result, _stage = morphed
    assert result.shared_uv.rotation_degrees == pytest.approx({"box_to_sphere": 120.0, "blob_to_peanut": -145.0}[name], abs=1e-3)
    assert result.shared_uv.flipped == 0


def test_painted_features_land_on_the_same_texels_in_both_warped_textures(morphed):
    """The eyes (white in both textures) cover the same texels of the shared map: they stay on
    the surface instead of sliding during the cross-fade."""
    result = morphed[3]
    a = image_read.read_texture(result.textures[0]).pixels
    b = image_read.read_texture(result.textures[1]).pixels
    ea, eb = a.min(-1) > 0.9, b.min(-1) > 0.9
    iou = (ea & eb).sum() / (ea | eb).sum()
    assert ea.sum() > 50 and iou > 0.8, iou


def test_file_size_does_not_grow_with_the_frame_count(tmp_path, samples):
    src, tgt = (os.path.join(samples, p) for p in CASES["box_to_sphere"])
    sizes = []
    for frames in ((1, 48), (1, 48000)):
        out = tmp_path / f"m{frames[1]}.usdc"
        usdmorph.morph(src, tgt, str(out), frames=frames)
        sizes.append(out.stat().st_size)
    assert abs(sizes[0] - sizes[1]) <= 16, sizes


def test_material_interface_puts_the_samples_on_a_material_input(tmp_path, samples):
    src, tgt = (os.path.join(samples, p) for p in CASES["box_to_sphere"])
    out = tmp_path / "m.usda"
    usdmorph.morph(src, tgt, str(out), frames=(10, 20), material_interface=True, fallback_keys=3)
    stage = Usd.Stage.Open(str(out))
    material = UsdShade.MaterialBindingAPI(_mesh(stage)).GetDirectBinding().GetMaterial()
    weight = material.GetInput("morph_mix")
    assert weight.GetAttr().Get(10) == 0.0 and weight.GetAttr().Get(20) == 1.0
    surface, _ = _connected(material.GetSurfaceOutput("mtlx"))
    mix, _ = _connected(surface.GetInput("diffuseColor"))
    src_of_mix = mix.GetInput("mix").GetConnectedSources()[0][0]
    assert src_of_mix.source.GetPrim() == material.GetPrim()
    assert mix.GetInput("mix").GetAttr().GetNumTimeSamples() == 0
    assert validation_errors(stage) == [] and materialx_errors(stage) == []
    preview, _ = _connected(material.GetSurfaceOutput())
    tex, _ = _connected(preview.GetInput("diffuseColor"))
    assert len(tex.GetInput("file").GetAttr().GetTimeSamples()) == 3


def test_outputs_are_byte_identical_across_runs(tmp_path, samples):
    src, tgt = (os.path.join(samples, p) for p in CASES["box_to_sphere"])
    digests = []
    for k in range(2):
        out = tmp_path / f"run{k}" / "m.usdc"
        usdmorph.morph(src, tgt, str(out))
        files = sorted(p for p in out.parent.rglob("*") if p.is_file())
        digests.append([(p.relative_to(out.parent).as_posix(), p.read_bytes()) for p in files])
    assert digests[0] == digests[1]


def test_the_whole_contract_in_one_check(morphed):
    """stage_checks.morph_stage_errors (used on the real models too) agrees with the tests above."""
    name, src, tgt, _r, stage = morphed
    _, smesh = _read(src)
    tstage, tmesh = _read(tgt)
    s = np.asarray(smesh.GetPointsAttr().Get(), float)
    t = np.asarray(tmesh.GetPointsAttr().Get(), float)
    if name == "blob_to_peanut":
        t = np.stack([t[:, 0], t[:, 2], -t[:, 1]], axis=1) * 0.01
    assert morph_stage_errors(stage, s, t, 1, 48) == []
    assert morph_stage_errors(stage, s, s, 1, 48) == ["points at END are not the target's", "points halfway are not the blend"]


def test_a_working_space_converts_the_light_and_is_recorded(tmp_path):
    """--working-space acescg: the warped EXRs hold the same light in ACEScg (the AP1 matrix of
    the ACES specification applied to the Rec.709 result), the MaterialX file inputs say
    acescg, and the material carries ColorSpaceAPI lin_ap1_scene."""
    from conftest import ROOT

    box = [os.path.join(ROOT, "sample_stages", "box_to_sphere", n) for n in ("box.usda", "sphere.usda")]
    rec = usdmorph.morph(*box, str(tmp_path / "rec.usdc"), frames=(1, 10))
    aces = usdmorph.morph(*box, str(tmp_path / "aces.usdc"), frames=(1, 10), working_space="acescg")
    rec709_to_ap1 = np.array([[0.61309732, 0.33952285, 0.04737928],
                              [0.07019422, 0.91635557, 0.01345259],
                              [0.02061560, 0.10956983, 0.86981512]])  # Bradford D65 -> D60 included
    a = image_read.read_texture(rec.textures[0]).pixels.astype(np.float64)
    b = image_read.read_texture(aces.textures[0]).pixels.astype(np.float64)
    # where neither result was clamped at 0 (bicubic ringing at hard edges is clamped in the
    # space the filtering ran in, so there the two differ by design)
    unclamped = (a.min(axis=-1) > 1e-3) & (b.min(axis=-1) > 1e-3)
    assert unclamped.mean() > 0.9
    assert np.abs(a @ rec709_to_ap1.T - b)[unclamped].max() < 2e-3  # half-float EXRs
    stage = Usd.Stage.Open(aces.output)
    material = next(p for p in stage.Traverse() if p.IsA(UsdShade.Material))
    assert Usd.ColorSpaceAPI(material).GetColorSpaceNameAttr().Get() == "lin_ap1_scene"
    files = [p.GetAttribute("inputs:file") for p in stage.Traverse() if p.GetAttribute("info:id").Get() == "ND_image_color3"]
    assert files and all(f.GetColorSpace() == "acescg" for f in files)
    assert aces.report["exr"]["color_space"] == "acescg"
    assert validation_errors(stage) == [] and materialx_errors(stage) == []


def test_time_sampled_shader_inputs_have_a_default_and_constant_inputs_are_plain(tmp_path):
    """Blender's importer reads material inputs at the default time: a file or weight that has
    only time samples reads as nothing there (the morph rendered magenta), and a constant input
    authored as two equal samples lost its value (0.6 became 0.5). Issue 15, item 1."""
    import numpy as np
    from builders import grid_mesh, write_mesh_layer
    from pxr import Usd, UsdShade
    from stage_checks import shader_default_errors

    import usdmorph

    points, counts, indices, base = grid_mesh(4, 4)
    tex = tmp_path / "t.png"
    from usdmorph.write import image_write

    image_write.write_png(str(tex), np.full((16, 16, 3), 0.5, np.float32))
    layers = []
    for name, roughness in (("a", 0.6), ("b", 0.6)):
        layers.append(write_mesh_layer(str(tmp_path / f"{name}.usda"), points, counts, indices, base, indices,
                                       interpolation="faceVarying", texture=str(tex),
                                       inputs={"roughness": roughness}))
    out = tmp_path / "m.usda"
    usdmorph.morph(*layers, str(out), texture_size=32)
    stage = Usd.Stage.Open(str(out))
    assert shader_default_errors(stage) == []
    preview = UsdShade.Shader(stage.GetPrimAtPath("/m/Looks/MorphMaterial/preview_surface"))
    rough = preview.GetInput("roughness").GetAttr()
    assert rough.GetNumTimeSamples() == 0 and rough.Get() == pytest.approx(0.6)
    tex_file = UsdShade.Shader(stage.GetPrimAtPath("/m/Looks/MorphMaterial/preview_texture")).GetInput("file").GetAttr()
    assert tex_file.Get(Usd.TimeCode.Default()).path.endswith("source_warped.exr")


@pytest.mark.usd_warnings  # CreateNewUsdzPackage warns "Failed to resolve reference @0/box.png@" for every
# file outside the layer's folder it remaps into the package (its own rewritten path, looked up
# beside the original layer); the package itself resolves them, as the test checks
def test_provenance_paths_follow_the_stage_when_it_is_flattened_or_packaged(tmp_path):
    """Issue 15, item 9: the layers, textures and job inputs a morph records are asset paths,
    so USD anchors them when the stage is flattened elsewhere and packs them into a .usdz,
    instead of plain strings that point nowhere once the stage moves."""
    from pxr import Sdf, UsdUtils

    import usdmorph

    box = [os.path.join(os.path.dirname(__file__), "..", "..", "sample_stages", "box_to_sphere", n)
           for n in ("box.usda", "sphere.usda")]
    out = tmp_path / "a" / "m.usda"
    usdmorph.morph(*box, str(out), texture_size=32)
    names = ("usdmorph:source:layer", "usdmorph:target:layer", "usdmorph:source:texture", "usdmorph:target:texture")

    flat = tmp_path / "elsewhere" / "deeper" / "flat.usda"
    flat.parent.mkdir(parents=True)
    Usd.Stage.Open(str(out)).Flatten().Export(str(flat))
    stage = Usd.Stage.Open(str(flat))
    mesh = next(p for p in stage.Traverse() if p.HasAPI("TextureMorphAPI"))
    for name in names:
        assert mesh.GetAttribute(name).GetTypeName() == Sdf.ValueTypeNames.Asset
        assert os.path.isfile(mesh.GetAttribute(name).Get().resolvedPath), name
    inputs = mesh.GetAttribute("usdmorph:job:inputs").Get()
    assert len(inputs) == 4 and all(os.path.isfile(a.resolvedPath) for a in inputs)

    package = tmp_path / "m.usdz"
    assert UsdUtils.CreateNewUsdzPackage(Sdf.AssetPath(str(out)), str(package))
    stage = Usd.Stage.Open(str(package))
    mesh = next(p for p in stage.Traverse() if p.HasAPI("TextureMorphAPI"))
    for name in names:
        resolved = mesh.GetAttribute(name).Get().resolvedPath
        assert resolved.startswith(str(package)) and "[" in resolved, (name, resolved)  # inside the package


def test_an_arap_path_is_written_as_samples_usd_interpolates_within_the_tolerance(tmp_path):
    """--interpolation arap: a sample at every frame USD's linear interpolation cannot stand
    in for (judged through USD's own interpolation at every integer frame), an extent at each,
    the ends exact; the stage still validates."""
    from builders import write_mesh_layer, write_texture
    from pxr import UsdGeom
    from shapes import bar, cell_uvs, twist
    from stage_checks import shader_default_errors, validation_errors

    import usdmorph
    from usdmorph.shape.path import arap_samples

    points, tris = bar(n_long=8, n_side=2)
    target = twist(points, 180.0)
    tex = write_texture(str(tmp_path / "t.png"), np.full((8, 8, 3), 0.5, np.float32))
    uv = cell_uvs(len(tris))  # each triangle its own cell of the map: no seams to match
    counts = np.full(len(tris), 3)
    s, t = (write_mesh_layer(str(tmp_path / f"{n}.usda"), p, counts, tris.ravel(), uv, np.arange(len(uv)), "faceVarying",
                             tex, root=n.upper()) for n, p in (("s", points), ("t", target)))
    out = tmp_path / "m.usda"
    r = usdmorph.morph(s, t, str(out), interpolation="arap", path_tolerance=1e-2, frames="1:24", texture_size=32)
    stage = Usd.Stage.Open(str(out))
    mesh = UsdGeom.Mesh(next(p for p in stage.Traverse() if p.IsA(UsdGeom.Mesh)))
    attr = mesh.GetPointsAttr()
    kept = attr.GetTimeSamples()
    assert 2 < len(kept) < 24 and kept[0] == 1 and kept[-1] == 24 and r.report["path"]["samples"] == len(kept)
    assert list(mesh.GetExtentAttr().GetTimeSamples()) == list(kept)
    diagonal = np.linalg.norm(np.ptp(np.concatenate([points, target]), axis=0))
    assert np.abs(np.asarray(attr.Get(1)) - points).max() <= 1e-5 * diagonal
    assert np.abs(np.asarray(attr.Get(24)) - target).max() <= 1e-5 * diagonal
    full = dict(arap_samples(points, target, tris, 1.0, 24.0))
    for f in range(1, 25):
        got = np.asarray(attr.Get(Usd.TimeCode(f)), dtype=np.float64)
        assert np.linalg.norm(got - full[float(f)], axis=1).max() <= 1e-2 * diagonal + 1e-6, f
    assert validation_errors(stage) == [] and shader_default_errors(stage) == []
    linear = usdmorph.morph(s, t, str(tmp_path / "l.usda"), frames="1:24", texture_size=32)
    assert linear.report["path"] == {"interpolation": "linear", "samples": 2}


@pytest.mark.parametrize("interpolation", ["linear", "arap"])
def test_the_blendshape_encoding_plays_the_same_path_in_usdskel(tmp_path, interpolation):
    """--encoding blendshape: UsdSkel's own evaluation (BakeSkinning, on the stage in memory)
    gives the points encoding's points at every frame, within 1e-5 of the diagonal, and the
    stage still validates."""
    from builders import write_mesh_layer, write_texture
    from pxr import Gf, UsdGeom, UsdSkel
    from shapes import bar, cell_uvs, twist
    from stage_checks import shader_default_errors, validation_errors

    import usdmorph

    points, tris = bar(n_long=8, n_side=2)
    target = twist(points, 150.0) + [0.5, 0.0, 0.0]
    tex = write_texture(str(tmp_path / "t.png"), np.full((8, 8, 3), 0.5, np.float32))
    uv = cell_uvs(len(tris))
    counts = np.full(len(tris), 3)
    s, t = (write_mesh_layer(str(tmp_path / f"{n}.usda"), p, counts, tris.ravel(), uv, np.arange(len(uv)), "faceVarying",
                             tex, root=n.upper()) for n, p in (("s", points), ("t", target)))
    common = dict(interpolation=interpolation, frames="1:20", texture_size=32, path_tolerance=1e-3)
    usdmorph.morph(s, t, str(tmp_path / "p.usda"), encoding="points", **common)
    r = usdmorph.morph(s, t, str(tmp_path / "b.usda"), encoding="blendshape", **common)
    assert r.report["path"]["interpolation"] == interpolation

    ref = Usd.Stage.Open(str(tmp_path / "p.usda"))
    ref_points = UsdGeom.Mesh(next(p for p in ref.Traverse() if p.IsA(UsdGeom.Mesh))).GetPointsAttr()
    stage = Usd.Stage.Open(str(tmp_path / "b.usda"))
    assert validation_errors(stage) == [] and shader_default_errors(stage) == []
    root = stage.GetDefaultPrim()
    assert root.IsA(UsdSkel.Root)
    mesh = UsdGeom.Mesh(next(p for p in stage.Traverse() if p.IsA(UsdGeom.Mesh)))
    assert mesh.GetPointsAttr().GetNumTimeSamples() == 0  # the source's points; the shapes move them
    assert UsdSkel.BakeSkinning(UsdSkel.Root(root), Gf.Interval(1, 20))
    diagonal = np.linalg.norm(np.ptp(np.concatenate([points, target]), axis=0))
    for f in range(1, 21):
        want = np.asarray(ref_points.Get(Usd.TimeCode(f)), dtype=np.float64)
        got = np.asarray(mesh.GetPointsAttr().Get(Usd.TimeCode(f)), dtype=np.float64)
        assert np.abs(got - want).max() <= 1e-5 * diagonal, f


def test_an_input_bound_to_usdskel_is_read_as_its_points_and_said_so(tmp_path, caplog):
    """A blend-shape morph fed back in (its mesh under a SkelRoot, bound to a skeleton and
    blend shapes) as the source of another blend-shape morph: kept, read as its own points,
    with a warning that its skinning is not carried; the new stage validates."""
    import logging

    from builders import write_mesh_layer, write_texture
    from pxr import UsdGeom, UsdSkel
    from shapes import bar, cell_uvs, twist
    from stage_checks import validation_errors

    import usdmorph

    points, tris = bar(n_long=6, n_side=2)
    tex = write_texture(str(tmp_path / "t.png"), np.full((8, 8, 3), 0.5, np.float32))
    uv = cell_uvs(len(tris))
    counts = np.full(len(tris), 3)
    s, t = (write_mesh_layer(str(tmp_path / f"{n}.usda"), p, counts, tris.ravel(), uv, np.arange(len(uv)), "faceVarying",
                             tex, root=n.upper()) for n, p in (("s", points), ("t", twist(points, 90.0))))
    skinned = str(tmp_path / "skinned.usda")
    usdmorph.morph(s, t, skinned, encoding="blendshape", frames="1:8", texture_size=16)
    with caplog.at_level(logging.WARNING, logger="usdmorph"):
        again = usdmorph.morph(skinned, t, str(tmp_path / "again.usda"), encoding="blendshape", frames="1:8",
                               texture_size=16)
    said = [r.getMessage() for r in caplog.records if "UsdSkel" in r.getMessage()]
    assert said and "skinned.usda" in said[0] and "not evaluated or carried" in said[0]
    stage = Usd.Stage.Open(again.output)
    assert stage.GetDefaultPrim().IsA(UsdSkel.Root) and validation_errors(stage) == []
    mesh = UsdGeom.Mesh(next(p for p in stage.Traverse() if p.IsA(UsdGeom.Mesh)))
    assert np.allclose(np.asarray(mesh.GetPointsAttr().Get(), dtype=np.float64), points, atol=1e-5)
