"""The material's other inputs: every textured or authored UsdPreviewSurface input is morphed."""

from __future__ import annotations

import numpy as np
import OpenImageIO as oiio
import pytest
from builders import analytic, grid_mesh, similarity, write_mesh_layer, write_texture
from fidelity import bilinear, interior_points, psnr
from pxr import Sdf, Usd, UsdShade
from stage_checks import materialx_errors, morph_stage_errors, validation_errors

import usdmorph
from usdmorph import channels
from usdmorph.mesh import triangulate
from usdmorph.read import image_read


def _st(size):
    x = (np.arange(size) + 0.5) / size
    s, t = np.meshgrid(x, 1.0 - x)
    return np.stack([s, t], axis=-1)


def field(st, k):
    """A smooth data field of st in [0.1, 0.9], different for each k."""
    return 0.5 + 0.4 * np.sin(2 * np.pi * (st[..., 0] + 0.3 * k)) * np.cos(2 * np.pi * (st[..., 1] * (1 + 0.2 * k)))


def _source_of(inp):
    sources = inp.GetConnectedSources()[0] if inp else []
    return (UsdShade.Shader(sources[0].source.GetPrim()), sources[0].sourceName) if sources else (None, None)


def _pair(tmp_path, size=128, n=10):
    points, counts, indices, base = grid_mesh(n, n)
    src_uv, tgt_uv = similarity(base, 25.0, 0.65), similarity(base, -40.0, 0.6)
    st = _st(size)
    folder = tmp_path / "in"
    folder.mkdir()
    tex = lambda name, img: write_texture(str(folder / name), img.astype(np.float32))  # noqa: E731
    colour_s, colour_t = tex("cs.exr", analytic(st)), tex("ct.exr", analytic(st, 0.4))
    # the source: five textured inputs (one ORM texture read three ways, one with scale and bias,
    # an emissive colour) and a constant; the target: two of them textured, the rest constants
    orm = tex("orm.exr", np.stack([field(st, 0), field(st, 1), field(st, 2)], -1))
    rough_t = tex("rough_t.exr", field(st, 3)[..., None])
    emit_s = tex("emit.png", analytic(st, 0.7) * 0.8)
    src_inputs = {"occlusion": (orm, "r"), "roughness": (orm, "g"), "metallic": (orm, "b", (0.5, 0.5, 0.5, 1), (0.25, 0.25, 0.25, 0)),
                  "emissiveColor": (emit_s, "rgb"), "clearcoat": 0.3, "ior": 1.4,
                  "displacement": (orm, "r", (0.2, 1, 1, 1), (-0.1, 0, 0, 0))}  # signed: [-0.08, 0.08]
    tgt_inputs = {"roughness": (rough_t, "r"), "metallic": 0.9, "clearcoat": 0.7}
    s = write_mesh_layer(str(folder / "s.usda"), points, counts, indices, src_uv, None, "vertex", colour_s, root="S",
                         inputs=src_inputs)
    t = write_mesh_layer(str(folder / "t.usda"), points, counts, indices, tgt_uv, None, "vertex", colour_t, root="T",
                         inputs=tgt_inputs)
    return s, t, points, counts, indices, src_uv, tgt_uv


def test_every_input_of_the_material_is_morphed(tmp_path):
    s, t, points, counts, indices, src_uv, tgt_uv = _pair(tmp_path)
    out = tmp_path / "m.usdc"
    r = usdmorph.morph(s, t, str(out), frames=(1, 48))
    inputs = r.report["material_inputs"]
    assert set(inputs) == {"emissiveColor", "metallic", "roughness", "clearcoat", "occlusion", "ior", "displacement"}
    assert inputs["metallic"]["target"] == "constant 0.9" and inputs["clearcoat"]["files"] == []
    stage = Usd.Stage.Open(str(out))
    assert morph_stage_errors(stage, points, points, 1, 48) == []
    assert validation_errors(stage) == [] and materialx_errors(stage) == []

    material = UsdShade.Material(stage.GetPrimAtPath("/S/Looks/MorphMaterial")) if stage.GetPrimAtPath(
        "/S/Looks/MorphMaterial") else next(UsdShade.Material(p) for p in stage.Traverse() if p.IsA(UsdShade.Material))
    surface, _ = _source_of(material.GetSurfaceOutput("mtlx"))
    preview, _ = _source_of(material.GetSurfaceOutput())
    for name in inputs:
        mix, _ = _source_of(surface.GetInput(name))
        assert mix is not None and mix.GetIdAttr().Get().startswith("ND_mix_"), name
        weight = mix.GetInput("mix").GetAttr()
        assert [weight.Get(1), weight.Get(24.5), weight.Get(48)] == [0.0, 0.5, 1.0], name
        assert preview.GetInput(name), name
    # a constant end is the mix's value, a textured end an image
    mix, _ = _source_of(surface.GetInput("metallic"))
    assert _source_of(mix.GetInput("bg"))[0].GetIdAttr().Get() == "ND_image_float"
    assert abs(mix.GetInput("fg").Get() - 0.9) < 1e-6
    # two constants: no texture at all, the fallback input itself goes from one to the other
    assert abs(preview.GetInput("clearcoat").Get(1) - 0.3) < 1e-6 and abs(preview.GetInput("clearcoat").Get(48) - 0.7) < 1e-6
    # ior is authored on one side only: the other end is the spec's default, 1.5
    mix, _ = _source_of(surface.GetInput("ior"))
    assert abs(mix.GetInput("bg").Get() - 1.4) < 1e-6 and abs(mix.GetInput("fg").Get() - 1.5) < 1e-6

    # the warped values are the fields at the input points, scale and bias applied, never colour converted
    tri = triangulate(counts)
    u_tri = r.shared_uv.corners()[tri.corners]
    at_shared, at_src = interior_points(u_tri, src_uv[indices][tri.corners], 20000, seed=7)
    _s, at_tgt = interior_points(u_tri, tgt_uv[indices][tri.corners], 20000, seed=7)
    files = {name: inputs[name]["files"] for name in inputs}
    for name, want in (("occlusion", field(at_src, 0)), ("roughness", field(at_src, 1)),
                       ("metallic", field(at_src, 2) * 0.5 + 0.25), ("displacement", field(at_src, 0) * 0.2 - 0.1)):
        got = image_read.read_texture(files[name][0], data=True).pixels
        assert got.shape[2] == 1
        assert psnr(bilinear(got, at_shared)[:, 0], want) > 60.0, name
    got = image_read.read_texture(files["roughness"][-1], data=True).pixels
    assert psnr(bilinear(got, at_shared)[:, 0], field(at_tgt, 3)) > 60.0
    np.testing.assert_allclose(image_read.read_texture(files["metallic"][-1], data=True).pixels, 0.9, atol=1e-3)
    # the 8-bit sRGB emissive texture is decoded like the colour (40+ dB: 8-bit quantisation)
    got = image_read.read_texture(files["emissiveColor"][0]).pixels
    assert psnr(bilinear(got, at_shared), analytic(at_src, 0.7) * 0.8) > 40.0
    # the middle key is the halfway blend
    keys = files["roughness"]
    mid = image_read.read_texture(keys[len(keys) // 2], data=True).pixels
    ends = [image_read.read_texture(keys[i], data=True).pixels for i in (0, -1)]
    np.testing.assert_allclose(mid, 0.5 * (ends[0] + ends[1]), atol=2e-3)


def test_an_input_fed_by_something_else_is_refused(tmp_path):
    from usdmorph.errors import InputError

    s, t, *_ = _pair(tmp_path)
    stage = Usd.Stage.Open(s)
    surf = UsdShade.Shader(stage.GetPrimAtPath("/S/Looks/M/Surface"))
    other = UsdShade.Shader.Define(stage, "/S/Looks/M/Noise")
    other.CreateIdAttr("UsdPrimvarReader_float")
    surf.GetInput("roughness").ConnectToSource(other.CreateOutput("result", Sdf.ValueTypeNames.Float))
    stage.GetRootLayer().Save()
    with pytest.raises(InputError, match=r"inputs:roughness.*bake it to a texture"):
        usdmorph.morph(s, t, str(tmp_path / "x.usdc"))
    assert not (tmp_path / "x.usdc").exists()


def test_debug_images_show_each_warped_input(tmp_path):
    s, t, *_ = _pair(tmp_path, size=32, n=4)
    usdmorph.morph(s, t, str(tmp_path / "m.usdc"), debug_images=str(tmp_path / "pics"))
    for name in ("roughness_source.png", "roughness_target.png", "occlusion_source.png", "emissiveColor_source.png"):
        inp = oiio.ImageInput.open(str(tmp_path / "pics" / name))
        assert inp is not None, name
        assert inp.spec().width == 32
        inp.close()
    assert not (tmp_path / "pics" / "metallic_target.png").exists()  # a constant end has no picture


def _add_input(layer: str, name: str, texture: str, output: str) -> None:
    """Feed ``name`` of the layer's /Asset/Looks/M/Surface from ``texture`` (tools/try_assets layout)."""
    from pxr import Sdf

    stage = Usd.Stage.Open(layer)
    surf = UsdShade.Shader(stage.GetPrimAtPath("/Asset/Looks/M/Surface"))
    tex = UsdShade.Shader.Define(stage, f"/Asset/Looks/M/{name}_tex")
    tex.CreateIdAttr("UsdUVTexture")
    tex.CreateInput("file", Sdf.ValueTypeNames.Asset).Set(Sdf.AssetPath(texture))
    tex.CreateInput("sourceColorSpace", Sdf.ValueTypeNames.Token).Set("raw")
    surf.CreateInput(name, Sdf.ValueTypeNames.Float).ConnectToSource(tex.CreateOutput(output, Sdf.ValueTypeNames.Float))
    stage.GetRootLayer().Save()


def test_spot_roughness_from_its_texture_follows_the_surface(tmp_path):
    """Spot, and a copy whose UVs and texture are turned 150 degrees (tools/try_assets.py), each
    with a roughness read from its own texture's green channel: the two warped roughness maps
    must agree, as the colours do."""
    import os
    import sys

    from conftest import ASSETS, ROOT

    if not os.path.isdir(ASSETS):
        pytest.skip(f"no public models at {ASSETS}")
    sys.path.insert(0, os.path.join(ROOT, "tools"))
    import try_assets

    work = str(tmp_path / "work")
    os.makedirs(work)
    src, prim, tex, mesh = try_assets.load_asset("spot", work, 512)
    tgt, tgt_tex = try_assets.similar_copy(work, "spot", mesh, tex, 512)
    _add_input(src, "roughness", tex, "g")
    _add_input(tgt, "roughness", tgt_tex, "g")
    r = usdmorph.morph(src, tgt, str(tmp_path / "m.usdc"), texture_size=512)
    files = r.report["material_inputs"]["roughness"]["files"]
    a = image_read.read_texture(files[0], data=True).pixels[..., 0]
    b = image_read.read_texture(files[-1], data=True).pixels[..., 0] / try_assets.TINT[1]
    # the source's green is 8-bit sRGB-encoded data read as stored, the copy's a float EXR of the
    # decoded (linear) image: compare like with like
    a = channels.srgb_to_linear(a)
    diff = np.abs(a - b)
    print(f"spot roughness: median {np.median(diff):.4f}, mean {np.mean(diff):.4f}")
    assert np.median(diff) < 0.01 and np.mean(diff) < 0.03, (np.median(diff), np.mean(diff))
    # and not because both are flat: the roughness varies over the surface as the texture does
    assert np.std(a) > 0.1


def test_opacity_from_alpha_on_one_side_and_an_input_on_the_other_is_logged(tmp_path, caplog):
    points, counts, indices, base = grid_mesh(4, 4)
    st = _st(32)
    folder = tmp_path / "in"
    folder.mkdir()
    rgba = np.concatenate([analytic(st), np.full((32, 32, 1), 0.5)], -1).astype(np.float32)
    s_tex = write_texture(str(folder / "s.png"), rgba)
    t_tex = write_texture(str(folder / "t.png"), analytic(st, 0.3).astype(np.float32))
    s = write_mesh_layer(str(folder / "s.usda"), points, counts, indices, similarity(base, 10, 0.7), None, "vertex", s_tex,
                         root="S", opacity=True)
    t = write_mesh_layer(str(folder / "t.usda"), points, counts, indices, similarity(base, 60, 0.7), None, "vertex", t_tex,
                         root="T", inputs={"opacity": 0.25})
    with caplog.at_level("WARNING", logger="usdmorph"):
        r = usdmorph.morph(s, t, str(tmp_path / "m.usdc"))
    assert "takes it from the alpha" in caplog.text
    assert r.report["exr"]["opacity_from_alpha"] and "opacity" not in r.report["material_inputs"]
    stage = Usd.Stage.Open(str(tmp_path / "m.usdc"))
    assert validation_errors(stage) == [] and materialx_errors(stage) == []


def test_a_materialx_only_source_is_read(tmp_path):
    """A source whose material has only a MaterialX network (ND_UsdPreviewSurface_surfaceshader
    fed by ND_image_color3 with colorSpace srgb_texture and ND_image_float): its colour and its
    roughness are morphed like a UsdPreviewSurface's."""
    points, counts, indices, base = grid_mesh(6, 6)
    st = _st(64)
    folder = tmp_path / "in"
    folder.mkdir()
    colour = write_texture(str(folder / "c.png"), analytic(st).astype(np.float32))  # 8-bit sRGB
    rough = write_texture(str(folder / "r.exr"), field(st, 1)[..., None].astype(np.float32))
    s = write_mesh_layer(str(folder / "s.usda"), points, counts, indices, similarity(base, 20, 0.7), None, "vertex", None,
                         root="S")
    stage = Usd.Stage.Open(s)
    mat = UsdShade.Material.Define(stage, "/S/Looks/X")
    surf = UsdShade.Shader.Define(stage, "/S/Looks/X/Surface")
    surf.CreateIdAttr("ND_UsdPreviewSurface_surfaceshader")
    for name, node, file, vtype, space in (("diffuseColor", "ND_image_color3", colour, Sdf.ValueTypeNames.Color3f, "srgb_texture"),
                                           ("roughness", "ND_image_float", rough, Sdf.ValueTypeNames.Float, "")):
        img = UsdShade.Shader.Define(stage, f"/S/Looks/X/{name}_image")
        img.CreateIdAttr(node)
        f = img.CreateInput("file", Sdf.ValueTypeNames.Asset)
        f.Set(Sdf.AssetPath("./" + file.split("/")[-1]))
        if space:
            f.GetAttr().SetColorSpace(space)
        img.CreateInput("uaddressmode", Sdf.ValueTypeNames.String).Set("clamp")
        surf.CreateInput(name, vtype).ConnectToSource(img.CreateOutput("out", vtype))
    mat.CreateSurfaceOutput("mtlx").ConnectToSource(surf.CreateOutput("out", Sdf.ValueTypeNames.Token))
    UsdShade.MaterialBindingAPI.Apply(stage.GetPrimAtPath("/S/Mesh")).Bind(mat)
    stage.GetRootLayer().Save()
    t_tex = write_texture(str(folder / "t.exr"), analytic(st, 0.5).astype(np.float32))
    t = write_mesh_layer(str(folder / "t.usda"), points, counts, indices, similarity(base, -30, 0.6), None, "vertex", t_tex,
                         root="T")
    r = usdmorph.morph(s, t, str(tmp_path / "m.usdc"))
    assert r.report["source"]["texture"]["decoded_as"] == "sRGB"
    assert r.report["source"]["texture"]["wrap"] == ["clamp", "repeat"]
    assert r.report["material_inputs"]["roughness"]["source"].endswith("r.exr (r)")
    tri = triangulate(counts)
    u_tri = r.shared_uv.corners()[tri.corners]
    src_uv = similarity(base, 20, 0.7)
    at_shared, at_src = interior_points(u_tri, src_uv[indices][tri.corners], 10000, seed=3)
    assert psnr(bilinear(image_read.read_texture(r.textures[0]).pixels, at_shared), analytic(at_src)) > 40.0
    got = image_read.read_texture(r.report["material_inputs"]["roughness"]["files"][0], data=True).pixels
    assert psnr(bilinear(got, at_shared)[:, 0], field(at_src, 1)) > 60.0
    assert morph_stage_errors(Usd.Stage.Open(str(tmp_path / "m.usdc")), points, points, 1, 48) == []


@pytest.mark.parametrize("surface_id", ["ND_standard_surface_surfaceshader", "ND_open_pbr_surface_surfaceshader"])
def test_a_physically_based_materialx_source_is_read(tmp_path, caplog, surface_id):
    """standard_surface / open_pbr_surface: base_color times its weight, specular_roughness and
    a tangent-space normal map behind ND_normalmap are read like UsdPreviewSurface's
    diffuseColor, roughness and normal; inputs with no counterpart are logged."""
    standard = surface_id.startswith("ND_standard")
    points, counts, indices, base = grid_mesh(6, 6)
    st = _st(64)
    folder = tmp_path / "in"
    folder.mkdir()
    colour = write_texture(str(folder / "c.exr"), analytic(st).astype(np.float32))
    rough = write_texture(str(folder / "r.exr"), field(st, 1)[..., None].astype(np.float32))
    flat = write_texture(str(folder / "n.exr"), np.broadcast_to(np.float32([0.5, 0.5, 1.0]), (64, 64, 3)).copy())
    s = write_mesh_layer(str(folder / "s.usda"), points, counts, indices, base * 0.8 + 0.1, None, "vertex", None, root="S")
    stage = Usd.Stage.Open(s)
    mat = UsdShade.Material.Define(stage, "/S/Looks/X")
    surf = UsdShade.Shader.Define(stage, "/S/Looks/X/Surface")
    surf.CreateIdAttr(surface_id)
    names = ("base_color", "specular_roughness", "normal" if standard else "geometry_normal")
    for name, node, file, vtype in ((names[0], "ND_image_color3", colour, Sdf.ValueTypeNames.Color3f),
                                    (names[1], "ND_image_float", rough, Sdf.ValueTypeNames.Float),
                                    (names[2], "ND_image_vector3", flat, Sdf.ValueTypeNames.Vector3f)):
        img = UsdShade.Shader.Define(stage, f"/S/Looks/X/{name}_image")
        img.CreateIdAttr(node)
        img.CreateInput("file", Sdf.ValueTypeNames.Asset).Set(Sdf.AssetPath("./" + file.split("/")[-1]))
        out = img.CreateOutput("out", vtype)
        if node == "ND_image_vector3":  # tangent space, decoded by the normal map node
            nmap = UsdShade.Shader.Define(stage, "/S/Looks/X/normalmap")
            nmap.CreateIdAttr("ND_normalmap_float")
            nmap.CreateInput("in", vtype).ConnectToSource(out)
            out = nmap.CreateOutput("out", vtype)
        surf.CreateInput(name, vtype).ConnectToSource(out)
    if standard:
        surf.CreateInput("base", Sdf.ValueTypeNames.Float).Set(0.5)
        surf.CreateInput("sheen", Sdf.ValueTypeNames.Float).Set(0.3)  # no UsdPreviewSurface counterpart
    else:  # base_weight left at its default, 1
        surf.CreateInput("fuzz_weight", Sdf.ValueTypeNames.Float).Set(0.3)
    mat.CreateSurfaceOutput("mtlx").ConnectToSource(surf.CreateOutput("out", Sdf.ValueTypeNames.Token))
    UsdShade.MaterialBindingAPI.Apply(stage.GetPrimAtPath("/S/Mesh")).Bind(mat)
    stage.GetRootLayer().Save()
    t_tex = write_texture(str(folder / "t.exr"), analytic(st, 0.5).astype(np.float32))
    t = write_mesh_layer(str(folder / "t.usda"), points, counts, indices, base * 0.7 + 0.2, None, "vertex", t_tex, root="T")
    with caplog.at_level("WARNING", logger="usdmorph"):
        r = usdmorph.morph(s, t, str(tmp_path / "m.usdc"))
    assert ("sheen" if standard else "fuzz_weight") in caplog.text and "not carried" in caplog.text
    tri = triangulate(counts)
    u_tri = r.shared_uv.corners()[tri.corners]
    at_shared, at_src = interior_points(u_tri, (base * 0.8 + 0.1)[indices][tri.corners], 10000, seed=4)
    weight = 0.5 if standard else 1.0
    assert psnr(bilinear(image_read.read_texture(r.textures[0]).pixels, at_shared), weight * analytic(at_src)) > 60.0
    inputs = r.report["material_inputs"]
    got = image_read.read_texture(inputs["roughness"]["files"][0], data=True).pixels
    assert psnr(bilinear(got, at_shared)[:, 0], field(at_src, 1)) > 60.0
    normal = image_read.read_texture(inputs["normal"]["files"][0], data=True).pixels
    np.testing.assert_allclose(bilinear(normal, at_shared), np.broadcast_to([0, 0, 1], (len(at_shared), 3)), atol=1e-3)
    assert morph_stage_errors(Usd.Stage.Open(str(tmp_path / "m.usdc")), points, points, 1, 48) == []
