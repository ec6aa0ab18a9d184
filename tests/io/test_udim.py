"""UDIM inputs: tiles read with USD's UDIM helpers into one mosaic, missing tiles as the
texture's fallback, the shared map over the whole tile range (issue 6, section 3)."""

from __future__ import annotations

import numpy as np
import pytest
from builders import analytic, grid_mesh, write_mesh_layer, write_texture
from fidelity import bilinear, interior_points, psnr
from pxr import Gf, Sdf, Usd, UsdShade
from stage_checks import morph_stage_errors, tile_images

import usdmorph
from usdmorph.mesh import triangulate
from usdmorph.read import image_read

TILE = 64
FALLBACK = (0.2, 0.4, 0.6, 1.0)


def _tile_image(tile: int) -> np.ndarray:
    x = (np.arange(TILE) + 0.5) / TILE
    s, t = np.meshgrid(x, 1.0 - x)
    return analytic(np.stack([s, t], -1), phase=0.1 * (tile - 1001)).astype(np.float32)


def _three_tile_sheet():
    """A 9 x 3 sheet cut into three islands, island i laid out in UDIM tile 1001 + i."""
    points, counts, indices, base = grid_mesh(9, 3)
    corners = points[indices][:, :2]
    face = np.repeat(np.arange(len(counts)), 4)
    centre_x = np.add.reduceat(corners[:, 0], np.arange(0, len(indices), 4)) / 4
    island = np.minimum((centre_x * 3).astype(int), 2)[face]
    uv = np.stack([(corners[:, 0] - island / 3) * 3 * 0.8 + 0.1 + island, corners[:, 1] * 0.8 + 0.1], 1)
    return points, counts, indices, base, uv, island


def _udim_source(tmp_path, tiles, points, counts, indices, uv):
    """The source layer painted on ``tiles`` with its fallback authored, and a target texture:
    (folder, source layer, target texture)."""
    folder = tmp_path / "in"
    folder.mkdir()
    for tile in tiles:
        write_texture(str(folder / f"paint.{tile}.exr"), _tile_image(tile))
    s = write_mesh_layer(str(folder / "s.usda"), points, counts, indices, uv, np.arange(len(indices)), "faceVarying",
                         str(folder / "paint.<UDIM>.exr"), root="S")
    stage = Usd.Stage.Open(s)
    UsdShade.Shader(stage.GetPrimAtPath("/S/Looks/M/Tex")).CreateInput("fallback", Sdf.ValueTypeNames.Float4).Set(
        Gf.Vec4f(*FALLBACK))
    stage.GetRootLayer().Save()
    t_tex = write_texture(str(folder / "t.exr"), analytic(np.random.default_rng(0).random((TILE, TILE, 2))).astype(np.float32))
    return folder, s, t_tex


@pytest.mark.usd_warnings  # the <UDIM> quirk below: the provenance names the input's <UDIM> texture and layer
def test_three_tiles_with_one_missing(tmp_path, caplog):
    points, counts, indices, base, uv, island = _three_tile_sheet()
    folder, s, t_tex = _udim_source(tmp_path, (1001, 1002), points, counts, indices, uv)  # 1003 is missing
    t = write_mesh_layer(str(folder / "t.usda"), points, counts, indices, base * 0.8 + 0.1, None, "vertex", t_tex, root="T")
    with caplog.at_level("WARNING", logger="usdmorph"):
        r = usdmorph.morph(s, t, str(tmp_path / "m.usdc"), frames=(1, 24))
    assert "UDIM tiles 1003" in caplog.text and "fallback" in caplog.text
    assert r.report["source"]["texture"]["udim_tiles"] == [1001, 1002]
    assert r.report["texture_size"] == [TILE * 2, TILE * 2]  # three tiles' worth of texels, squared up
    assert morph_stage_errors(Usd.Stage.Open(str(tmp_path / "m.usdc")), points, points, 1, 24) == []

    tri = triangulate(counts)
    shared = r.shared_uv.corners()[tri.corners]
    src = uv[tri.corners]
    tri_island = island[tri.corners[:, 0]]
    warped = image_read.read_texture(r.textures[0]).pixels
    for i in range(3):
        keep = tri_island == i
        at_shared, at_src = interior_points(shared[keep], src[keep], 4000, seed=i)
        got = bilinear(warped, at_shared)
        if i < 2:  # the tile's own painting, at the point's st inside the tile
            want = analytic(at_src - [i, 0], phase=0.1 * i)
            assert psnr(got, want) > 45.0, (i, psnr(got, want))
        else:  # the missing tile reads as the fallback, as authored
            np.testing.assert_allclose(got, np.broadcast_to(FALLBACK[:3], got.shape), atol=2e-3)


def test_no_tile_at_all_is_an_error_naming_the_path(tmp_path):
    from usdmorph.errors import InputNotFoundError

    points, counts, indices, base, uv, _island = _three_tile_sheet()
    folder = tmp_path / "in"
    folder.mkdir()
    s = write_mesh_layer(str(folder / "s.usda"), points, counts, indices, uv, np.arange(len(indices)), "faceVarying",
                         str(folder / "none.<UDIM>.exr"), root="S")
    t_tex = write_texture(str(folder / "t.exr"), np.full((8, 8, 3), 0.5, np.float32))
    t = write_mesh_layer(str(folder / "t.usda"), points, counts, indices, base, None, "vertex", t_tex, root="T")
    with pytest.raises(InputNotFoundError, match=r"none\.<UDIM>\.exr.*1001-1100"):
        usdmorph.morph(s, t, str(tmp_path / "m.usdc"))
    assert not (tmp_path / "m.usdc").exists()


def _udim_sample(files: dict, st: np.ndarray) -> np.ndarray:
    """What the MaterialX per-tile network reads at UDIM st: the sum over tiles of each tile's
    image at st - (u, v), black outside [0, 1]² (``usd_shade._mtlx_image``)."""
    total = np.zeros((len(st), 3))
    for tile, pixels in files.items():
        u, v = (tile - 1001) % 10, (tile - 1001) // 10
        local = st - [u, v]
        inside = np.all((local >= 0) & (local <= 1), axis=1)
        total[inside] += bilinear(pixels, local[inside])
    return total


# usd-core 26.11's dependency walk (UsdUtils.ComputeAllDependencies, which the validators run)
# warns "Failed to resolve reference" for every <UDIM> template it meets, while it resolves the
# tiles themselves and reports none unresolved: measured on a one-shader layer too
@pytest.mark.usd_warnings
def test_udim_out_three_tiles_round_trip(tmp_path):
    """--udim-out: a 3-tile input (one tile missing) comes out as UDIM tiles of the input's
    tile size, no chart crossing a tile's edge, every tile's texels the input's painting."""
    points, counts, indices, base, uv, island = _three_tile_sheet()
    folder, s, t_tex = _udim_source(tmp_path, (1001, 1003), points, counts, indices, uv)  # 1002 is missing
    rough = write_texture(str(folder / "rough.exr"), np.full((TILE, TILE, 1), 0.35, np.float32))
    t = write_mesh_layer(str(folder / "t.usda"), points, counts, indices, base * 0.8 + 0.1, None, "vertex", t_tex, root="T",
                         inputs={"roughness": (rough, "r")})
    out = tmp_path / "m.usda"
    r = usdmorph.morph(s, t, str(out), frames=(1, 24), udim_out=True, udim_tiles=3, debug_images=str(tmp_path / "pics"))
    assert r.report["udim_tiles"] == [1001, 1002, 1003] and r.report["texture_size"] == [TILE, TILE]
    pic = image_read.read_texture(str(tmp_path / "pics" / "shared_uv_source.png"))
    assert (pic.width, pic.height) == (3 * 512, 512)  # the three tiles side by side, not squeezed
    out_stage = Usd.Stage.Open(str(out))
    assert morph_stage_errors(out_stage, points, points, 1, 24) == []
    # the other inputs come out as tiles too, read per tile in MaterialX and through <UDIM> in the fallback
    files = [f.rsplit("/", 1)[-1] for f in r.report["material_inputs"]["roughness"]["files"]]
    assert files == [f"roughness_{k:02d}.{t}.exr" for k in range(5) for t in (1001, 1002, 1003)]
    mix = UsdShade.Shader(out_stage.GetPrimAtPath("/m/Looks/MorphMaterial/mtlx_roughness_mix"))
    fg = mix.GetInput("fg").GetConnectedSources()[0][0].source
    assert [t for t, _ in tile_images(UsdShade.Shader(fg.GetPrim()))] == [1001, 1002, 1003]
    preview = UsdShade.Shader(out_stage.GetPrimAtPath("/m/Looks/MorphMaterial/preview_roughness"))
    assert "<UDIM>" in preview.GetInput("file").GetAttr().Get(1.0).path

    tri = triangulate(counts)
    shared = r.shared_uv.corners()[tri.corners]
    assert np.all(np.floor(shared.min(axis=1)) == np.floor(shared.max(axis=1) - 1e-12)), "a triangle crosses a tile edge"
    files = {}
    for path in r.textures:
        name = path.rsplit("/", 1)[-1]
        if name.startswith("source_warped."):
            img = image_read.read_texture(path)
            assert (img.width, img.height) == (TILE, TILE)
            files[int(name.split(".")[1])] = img.pixels
    assert sorted(files) == [1001, 1002, 1003]
    src = uv[tri.corners]
    tri_island = island[tri.corners[:, 0]]
    for i in range(3):
        keep = tri_island == i
        at_shared, at_src = interior_points(shared[keep], src[keep], 4000, seed=i)
        got = _udim_sample(files, at_shared)
        if i != 1:
            want = analytic(at_src - [i, 0], phase=0.1 * i)
            assert psnr(got, want) > 40.0, (i, psnr(got, want))
        else:
            np.testing.assert_allclose(got, np.broadcast_to(FALLBACK[:3], got.shape), atol=2e-3)


def test_udim_out_refusals(tmp_path):
    from usdmorph.errors import UsageError

    with pytest.raises(UsageError, match="--uv-method arap"):
        usdmorph.morph("a.usda", "b.usda", str(tmp_path / "m.usdc"), udim_out=True, uv_method="rotate")
    with pytest.raises(UsageError, match="needs --udim-out"):
        usdmorph.morph("a.usda", "b.usda", str(tmp_path / "m.usdc"), udim_tiles=4)
    with pytest.raises(UsageError, match=r"\[1, 100\]"):
        usdmorph.morph("a.usda", "b.usda", str(tmp_path / "m.usdc"), udim_out=True, udim_tiles=101)
