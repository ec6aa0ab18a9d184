"""Greyscale and alpha through the whole morph: one channel stays one, alpha becomes opacity."""

from __future__ import annotations

import numpy as np
import OpenImageIO as oiio
from builders import analytic, grid_mesh, similarity, write_mesh_layer, write_texture
from fidelity import bilinear, interior_points, psnr
from pxr import Usd
from stage_checks import morph_stage_errors

import usdmorph
from usdmorph.mesh import triangulate
from usdmorph.read import image_read
from usdmorph.warp.gutter import unpremultiply


def _st_image(size: int) -> np.ndarray:
    x = (np.arange(size) + 0.5) / size
    s, t = np.meshgrid(x, 1.0 - x)
    return np.stack([s, t], axis=-1)


def alpha_field(st: np.ndarray) -> np.ndarray:
    """A smooth opacity of st in [0.2, 1]."""
    return 0.6 + 0.4 * np.sin(2 * np.pi * st[..., 0]) * np.cos(2 * np.pi * st[..., 1])


def grey_field(st: np.ndarray) -> np.ndarray:
    return analytic(st)[..., 1:2]


def _pair(tmp_path, src_pixels, tgt_pixels, src_ext, tgt_ext, opacity=(False, False), n=10):
    points, counts, indices, base = grid_mesh(n, n)
    src_uv = similarity(base, 25.0, 0.65)  # inside [0, 1]² at every angle
    tgt_uv = similarity(base, -40.0, 0.6)
    folder = tmp_path / "in"
    folder.mkdir()
    s_tex = write_texture(str(folder / f"s.{src_ext}"), src_pixels)
    t_tex = write_texture(str(folder / f"t.{tgt_ext}"), tgt_pixels)
    s = write_mesh_layer(str(folder / "s.usda"), points, counts, indices, src_uv, None, "vertex", s_tex, root="S",
                         opacity=opacity[0])
    t = write_mesh_layer(str(folder / "t.usda"), points, counts, indices, tgt_uv, None, "vertex", t_tex, root="T",
                         opacity=opacity[1])
    return s, t, points, counts, indices, src_uv, tgt_uv


def _channels(path):
    inp = oiio.ImageInput.open(path)
    names = tuple(inp.spec().channelnames)
    inp.close()
    return names


def test_alpha_becomes_the_morphs_opacity(tmp_path):
    """An RGBA PNG whose alpha is the material's opacity, morphed into an opaque RGB EXR: the
    warped EXRs carry straight colour and alpha, both networks feed opacity from it, and the
    warped alpha and colour match the analytic fields."""
    size = 256
    st = _st_image(size)
    rgba = np.concatenate([analytic(st), alpha_field(st)[..., None]], axis=2).astype(np.float32)
    rgb = analytic(st, 0.37).astype(np.float32)
    s, t, points, counts, indices, src_uv, tgt_uv = _pair(tmp_path, rgba, rgb, "png", "exr", opacity=(True, False))
    out = tmp_path / "m.usdc"
    r = usdmorph.morph(s, t, str(out), frames=(1, 48))
    assert r.report["exr"]["channels"] == "RGBA" and r.report["exr"]["opacity_from_alpha"]
    assert all(_channels(p) == ("R", "G", "B", "A") for p in r.textures)
    stage = Usd.Stage.Open(str(out))
    assert morph_stage_errors(stage, points, points, 1, 48) == []

    tri = triangulate(counts)
    u_tri = r.shared_uv.corners()[tri.corners]
    src_exr = image_read.read_texture(r.textures[0])  # premultiplied in memory, like every input
    straight = unpremultiply(src_exr.pixels, src_exr.channels)
    at_shared, at_input = interior_points(u_tri, src_uv[indices][tri.corners], 20000, seed=5)
    # 8-bit PNG: alpha quantised to 1/255 (at most 59 dB), colour to 8-bit sRGB
    assert psnr(bilinear(straight[..., 3:], at_shared)[:, 0], alpha_field(at_input)) > 50.0
    assert psnr(bilinear(straight[..., :3], at_shared), analytic(at_input)) > 50.0  # measured 57
    tgt_exr = image_read.read_texture(r.textures[1])
    np.testing.assert_allclose(tgt_exr.pixels[..., 3], 1.0, atol=1e-3)  # the opaque end stays opaque


def test_alpha_without_opacity_is_carried_but_not_wired(tmp_path):
    size = 64
    st = _st_image(size)
    rgba = np.concatenate([analytic(st), alpha_field(st)[..., None]], axis=2).astype(np.float32)
    s, t, points, *_ = _pair(tmp_path, rgba, analytic(st, 0.2).astype(np.float32), "png", "png")
    r = usdmorph.morph(s, t, str(tmp_path / "m.usdc"), frames=(1, 48))
    assert r.report["exr"]["channels"] == "RGBA" and not r.report["exr"]["opacity_from_alpha"]
    stage = Usd.Stage.Open(str(tmp_path / "m.usdc"))
    assert morph_stage_errors(stage, points, points, 1, 48) == []  # the color3 network
    assert not any(p.GetName() == "mtlx_alpha" for p in stage.Traverse())


def test_greyscale_stays_one_channel_and_meets_colour_as_colour(tmp_path):
    size = 128
    st = _st_image(size)
    grey = grey_field(st).astype(np.float32)
    s, t, points, counts, indices, src_uv, _ = _pair(tmp_path, grey, grey_field(st[::-1]).astype(np.float32), "exr", "exr")
    r = usdmorph.morph(s, t, str(tmp_path / "g.usdc"), frames=(1, 48))
    assert r.report["exr"]["channels"] == "Y" and all(_channels(p) == ("Y",) for p in r.textures)
    assert morph_stage_errors(Usd.Stage.Open(str(tmp_path / "g.usdc")), points, points, 1, 48) == []
    tri = triangulate(counts)
    u_tri = r.shared_uv.corners()[tri.corners]
    warped = image_read.read_texture(r.textures[0]).pixels
    at_shared, at_input = interior_points(u_tri, src_uv[indices][tri.corners], 20000, seed=6)
    assert psnr(bilinear(warped, at_shared), grey_field(at_input)) > 60.0

    (tmp_path / "in").rename(tmp_path / "in_grey")
    s, t, *_ = _pair(tmp_path, grey, analytic(st).astype(np.float32), "exr", "exr")
    r = usdmorph.morph(s, t, str(tmp_path / "c.usdc"), frames=(1, 48))
    assert r.report["exr"]["channels"] == "RGB" and all(_channels(p) == ("R", "G", "B") for p in r.textures)
    src = image_read.read_texture(r.textures[0]).pixels
    np.testing.assert_array_equal(src[..., 0], src[..., 2])  # the grey end is grey in colour


def _z_only_exr(path) -> str:
    """An EXR whose only channel is a depth, Z (what a renderer's depth pass writes)."""
    import OpenEXR

    z = np.linspace(0.0, 5.0, 16 * 16, dtype=np.float32).reshape(16, 16)
    OpenEXR.File({"type": OpenEXR.scanlineimage, "compression": OpenEXR.ZIP_COMPRESSION}, {"Z": z}).write(str(path))
    return str(path)


def test_a_depth_only_exr_is_not_taken_as_a_colour(tmp_path, capsys):
    """Issue 15, item 6: a Z-only EXR feeding diffuseColor was morphed as grey (exit 0)."""
    from conftest import run

    points, counts, indices, base = grid_mesh(3, 3)
    z = _z_only_exr(tmp_path / "depth.exr")
    s, t = (write_mesh_layer(str(tmp_path / f"{n}.usda"), points, counts, indices, base, interpolation="vertex", texture=z)
            for n in "st")
    code, _out, err = run([s, t, "-o", tmp_path / "out" / "m.usdc"], capsys)
    assert code == 65, err
    line = err.strip().splitlines()[-1]
    assert "depth.exr" in line and "channels Z" in line and "not a colour" in line
    assert not (tmp_path / "out").exists()  # nothing written


def test_a_data_input_reads_its_one_channel_whatever_its_name(tmp_path):
    z = _z_only_exr(tmp_path / "depth.exr")
    img = image_read.read_texture(z, data=True)
    assert img.channels == "Y" and np.allclose(img.pixels[..., 0].ravel()[[0, -1]], [0.0, 5.0])
