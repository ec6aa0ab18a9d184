"""usdmorph preview (issue 7): the morph rendered by Mitsuba 3 on the CPU, checked against the
surface colours the stage's textures and mix weight say, at t = 0, 0.5 and 1."""

from __future__ import annotations

import os

import numpy as np
import pytest
from builders import grid_mesh, similarity, write_mesh_layer, write_texture
from conftest import run

import usdmorph
from usdmorph.read import image_read

pytest.importorskip("mitsuba")

RED, GREEN, BLUE = np.float32([0.8, 0.1, 0.1]), np.float32([0.1, 0.7, 0.2]), np.float32([0.1, 0.2, 0.7])


def _morph(tmp_path):
    """A flat square facing +z: the source painted red above v = 0.5 and green below, through
    a turned UV map; the target blue all over."""
    points, counts, indices, base = grid_mesh(4, 4)
    uv_s = similarity(base, 90.0, 0.8)  # the source map turned a quarter: the square's y runs along -u
    # each texel shows what the square has at the point mapped there: similarity turns (x, y)
    # about (0.5, 0.5) by +90 degrees and scales by 0.8, so u - 0.5 = -0.8 (y - 0.5)
    xs = (np.arange(64) + 0.5) / 64
    u, _v = np.meshgrid(xs, 1.0 - xs)
    y = 0.5 - (u - 0.5) / 0.8
    s_tex = np.where((y > 0.5)[..., None], RED, GREEN).astype(np.float32)
    folder = tmp_path / "in"
    folder.mkdir()
    s = write_mesh_layer(str(folder / "s.usda"), points, counts, indices, uv_s, None, "vertex",
                         write_texture(str(folder / "s.exr"), s_tex), root="S")
    t = write_mesh_layer(str(folder / "t.usda"), points, counts, indices, base, None, "vertex",
                         write_texture(str(folder / "t.exr"), np.broadcast_to(BLUE, (64, 64, 3)).copy()), root="T")
    out = tmp_path / "m.usdc"
    usdmorph.morph(s, t, str(out), frames=(1, 25), texture_size=128)
    return out


def test_rendered_pixels_are_the_surface_colours(tmp_path, capsys):
    out = _morph(tmp_path)
    size = 64
    code, _o, err = run(["preview", out, "-o", tmp_path / "sheet.png", "--times", "0,0.5,1", "--size", size,
                         "--samples", 64, "--view", "front", "--frames-dir", tmp_path / "frames"], capsys)
    assert code == 0, err
    assert sorted(os.listdir(tmp_path / "frames")) == ["00_frame1.png", "01_frame13.png", "02_frame25.png"]
    sheet = image_read.read_texture(str(tmp_path / "sheet.png")).pixels  # sRGB PNG back to linear
    assert sheet.shape[:2] == (size, 3 * size + 2 * 8)
    pics = [sheet[:, k * (size + 8): k * (size + 8) + size] for k in range(3)]
    np.testing.assert_array_equal(image_read.read_texture(str(tmp_path / "frames" / "02_frame25.png")).pixels, pics[2])
    # the square fills the middle of each picture: rows 16-28 are its top half, 36-48 its bottom
    top, bottom, cols = slice(17, 28), slice(37, 48), slice(17, 47)
    want = {0: (RED, GREEN), 1: ((RED + BLUE) / 2, (GREEN + BLUE) / 2), 2: (BLUE, BLUE)}
    for k, (w_top, w_bottom) in want.items():
        for rows, colour in ((top, w_top), (bottom, w_bottom)):
            region = pics[k][rows, cols].reshape(-1, 3)
            np.testing.assert_allclose(np.median(region, axis=0), colour, atol=0.02, err_msg=f"picture {k}")
            assert np.percentile(np.abs(region - colour).max(axis=1), 90) < 0.06
    assert np.allclose(pics[0][1, 1], 1.0, atol=0.02)  # the sky is white


def test_preview_refusals(tmp_path, capsys):
    code, _o, err = run(["preview", tmp_path / "none.usdc", "-o", tmp_path / "s.png"], capsys)
    assert code == 66 and "none.usdc" in err and "Traceback" not in err
    code, _o, err = run(["preview", tmp_path / "none.usdc", "-o", tmp_path / "s.jpg"], capsys)
    assert code == 64 and ".png" in err
    (tmp_path / "s.png").write_bytes(b"x")
    code, _o, err = run(["preview", tmp_path / "none.usdc", "-o", tmp_path / "s.png"], capsys)
    assert code == 73 and "--force" in err
    code, _o, err = run(["preview", tmp_path / "none.usdc", "-o", tmp_path / "t.png", "--times", "0,2"], capsys)
    assert code == 64 and "fractions in [0, 1]" in err


def test_corner_normals_keep_creases_and_smooth_curves():
    from usdmorph.preview.render import corner_normals

    corners = np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)], float)
    quads = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    tris = np.array([t for q in quads for t in ((q[0], q[1], q[2]), (q[0], q[2], q[3]))])
    p = corners[tris]
    face = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    face /= np.linalg.norm(face, axis=1, keepdims=True)
    np.testing.assert_allclose(corner_normals(corners, tris), np.repeat(face[:, None], 3, axis=1), atol=1e-12)
    # a finely cut sphere: each corner's normal is its point's radius, to a degree
    rings, segs = 24, 48
    th, ph = np.meshgrid(np.linspace(0.1, np.pi - 0.1, rings), np.linspace(0, 2 * np.pi, segs, endpoint=False))
    pts = np.stack([np.sin(th) * np.cos(ph), np.sin(th) * np.sin(ph), np.cos(th)], -1).reshape(-1, 3)
    idx = np.arange(segs * rings).reshape(segs, rings)
    a, b = idx[:, :-1], np.roll(idx, -1, axis=0)[:, :-1]
    c, d = np.roll(idx, -1, axis=0)[:, 1:], idx[:, 1:]
    tri = np.concatenate([np.stack([a, b, c], -1).reshape(-1, 3), np.stack([a, c, d], -1).reshape(-1, 3)])
    n = corner_normals(pts, tri)
    ring = tri % rings
    inner = (ring > 0) & (ring < rings - 1)  # the open rim's normals lean inwards, as they should
    cos = np.abs(np.einsum("tij,tij->ti", n, pts[tri]))[inner]
    assert np.degrees(np.arccos(np.clip(cos.min(), -1, 1))) < 1.0


def test_studio_lighting_shades_the_shape(tmp_path, capsys):
    """Under the sky the square shows exactly its colour; the studio's dimmer sky and sun change
    it, and the background is the dimmer sky."""
    out = _morph(tmp_path)
    pics = {}
    for lighting in ("sky", "studio"):
        code, _o, err = run(["preview", out, "-o", tmp_path / f"{lighting}.png", "--times", "0", "--size", 96,
                             "--samples", 32, "--view", "front", "--lighting", lighting, "--threads", 1], capsys)
        assert code == 0, err
        pics[lighting] = image_read.read_texture(str(tmp_path / f"{lighting}.png")).pixels
    assert pics["sky"].shape[0] == 96 + 22  # the picture over its label
    top = (slice(26, 42), slice(26, 70))  # inside the square's red half, as in the test above at 64 pixels
    sky, studio = (np.median(pics[k][top].reshape(-1, 3), axis=0) for k in ("sky", "studio"))
    np.testing.assert_allclose(sky, RED, atol=0.03)
    assert np.abs(studio - RED).max() > 0.05
    np.testing.assert_allclose(pics["studio"][2, 2], 0.45, atol=0.02)


@pytest.mark.assets
def test_preview_of_a_real_model(tmp_path, capsys):
    """Spot against its rotated, tinted copy: the sheet shows the cow, tinted more as t grows."""
    import sys

    from conftest import ASSETS, ROOT

    if not os.path.isdir(ASSETS):
        pytest.skip(f"no public models at {ASSETS}")
    sys.path.insert(0, os.path.join(ROOT, "tools"))
    import try_assets

    row = try_assets.run_one("spot", "similar", str(tmp_path / "work"), 256, str(tmp_path / "out"))
    assert row["exit"] == 0, row
    stage = tmp_path / "out" / "spot_similar_arap" / "spot_similar.usdc"
    code, _o, err = run(["preview", stage, "-o", tmp_path / "s.png", "--times", "0,1", "--size", 64, "--samples", 4],
                        capsys)
    assert code == 0, err
    sheet = image_read.read_texture(str(tmp_path / "s.png")).pixels
    pics = [sheet[:, :64], sheet[:, 72:136]]
    cow = [np.any(p < 0.9, axis=2) for p in pics]  # not the white sky
    assert all(0.05 < c.mean() < 0.8 for c in cow)
