"""Two meshes of different topology, morphed end to end through the command line, against the
pair's exact truth (``helpers/pairs.py``): the points at both ends, the target's texture at
the end frame, the report, and every refusal with nothing written."""

from __future__ import annotations

import json
import os

import numpy as np
import pytest
from pxr import Usd, UsdGeom

from tests.helpers.fidelity import psnr
from tests.helpers.pairs import write_pair
from tests.helpers.stage_checks import materialx_errors, shader_default_errors, validation_errors
from usdmorph.cli import main
from usdmorph.correspond.surface import Surface
from usdmorph.read.image_read import read_texture


@pytest.fixture(scope="module")
def pair(tmp_path_factory):
    folder = tmp_path_factory.mktemp("pair")
    source, target, truth, src, tgt = write_pair(str(folder), size=256, rings=24, levels=4, amount=0.05)
    out = str(folder / "out" / "morph.usdc")
    report = str(folder / "report.json")
    code = main([source, target, "-o", out, "--report", report, "--frames", "1:24", "-q"])
    return dict(folder=folder, source=source, target=target, truth=truth, src=src, tgt=tgt, out=out, code=code,
                report=json.load(open(report)) if code == 0 else None)


def test_it_morphs_and_each_end_is_where_it_belongs(pair):
    assert pair["code"] == 0
    stage = Usd.Stage.Open(pair["out"])
    mesh = next(UsdGeom.Mesh(p) for p in stage.Traverse() if p.IsA(UsdGeom.Mesh))
    first = np.array(mesh.GetPointsAttr().Get(1), dtype=np.float64)
    last = np.array(mesh.GetPointsAttr().Get(24), dtype=np.float64)
    assert np.allclose(first, pair["src"][1], atol=1e-5)  # the source as it sits
    target = Surface(pair["tgt"][1], pair["tgt"][2])
    diag = target.diagonal
    assert target.closest(last).distance.max() <= 1e-4 * diag + 1e-6  # on the target's surface
    err = np.linalg.norm(last - pair["truth"], axis=1) / diag
    assert err.mean() <= 0.01 and np.percentile(err, 95) <= 0.03
    # the output keeps the source's topology
    assert len(mesh.GetFaceVertexCountsAttr().Get()) == len(pair["src"][2])
    assert validation_errors(stage) == [] and materialx_errors(stage) == [] and shader_default_errors(stage) == []


def test_texture_morph_api_records_the_correspondence(pair):
    stage = Usd.Stage.Open(pair["out"])
    prim = next(p for p in stage.Traverse() if p.IsA(UsdGeom.Mesh))
    assert prim.GetAttribute("usdmorph:correspondence:method").Get() == "surface"
    assert prim.GetAttribute("usdmorph:correspondence:alignment").Get() == "automatic"
    c = pair["report"]["correspondence"]
    assert abs(prim.GetAttribute("usdmorph:correspondence:targetToEndMean").Get() - c["target_to_end"]["mean"]) < 1e-6


def test_the_targets_texture_arrives_through_the_truth(pair):
    # both textures paint one colour field through the exact correspondence, so the target's,
    # warped into the shared map at the end frame, must show what the source's shows
    folder = os.path.dirname(pair["out"])
    (sub,) = os.listdir(os.path.join(folder, "morph_textures"))
    base = os.path.join(folder, "morph_textures", sub)
    src = read_texture(os.path.join(base, "source_warped.exr"), "test", data=True).pixels
    tgt = read_texture(os.path.join(base, "target_warped.exr"), "test", data=True).pixels
    assert psnr(src, tgt) >= 30.0


def test_the_report_says_how_good_the_match_is(pair):
    c = pair["report"]["correspondence"]
    assert c["method"] == "surface" and c["alignment"]["method"] == "automatic"
    for key in ("fitted_to_target", "target_to_fitted", "target_to_end"):
        assert set(c[key]) == {"mean", "p95", "p99", "max"}
    assert c["target_to_end"]["mean"] <= 0.005 and c["target_to_end"]["p99"] <= 0.02
    assert c["target_covered"] >= 0.99 and c["inverted_share"] <= 0.005
    assert c["straddling_triangles"] > 0  # the target's cube charts cut across the source's triangles
    assert pair["report"]["target"]["points"] == len(pair["tgt"][1])  # the target as read
    assert c["shared_map_from"] == "source"


def test_a_bad_landmarks_file_writes_nothing(pair, capsys):
    bad = pair["folder"] / "bad.json"
    bad.write_text('{"landmarks": [{"name": "eye", "source": {"vertex": 0}}]}')
    out = str(pair["folder"] / "refused" / "m.usdc")
    code = main([pair["source"], pair["target"], "-o", out, "--landmarks", str(bad)])
    err = capsys.readouterr().err
    assert code == 65 and "bad.json" in err and 'entry 0 ("eye")' in err and "Traceback" not in err
    assert not os.path.exists(out) and not os.path.exists(os.path.dirname(out))


def test_index_refuses_two_topologies(pair, capsys):
    out = str(pair["folder"] / "index" / "m.usdc")
    code = main([pair["source"], pair["target"], "-o", out, "--correspondence", "index"])
    err = capsys.readouterr().err
    assert code == 65 and "source.usda" in err and "target.usda" in err
    assert not os.path.exists(out)


def test_a_udim_target_arrives_through_the_truth(tmp_path):
    """The target's charts over two UDIM tiles (the cube's third column in 1002): read as one
    mosaic through the correspondence, seams and straddles included, it shows what the
    source's texture shows at the end frame."""
    from tests.helpers.builders import write_mesh_layer, write_texture
    from tests.helpers.fidelity import paint
    from tests.helpers.pairs import pair_meshes
    from usdmorph.mesh import triangulate
    from usdmorph.model import UVSet

    source, target, _truth = pair_meshes(rings=24, levels=4)
    unit, points, tris, st = target
    st = st.copy()
    third = (st.reshape(-1, 3, 2)[:, :, 0].mean(axis=1) > 2 / 3)  # the triangles of the cube's third column
    st.reshape(-1, 3, 2)[third, :, 0] += 1.0
    tri = triangulate(np.full(len(tris), 3))
    for tile, shift in ((1001, 0.0), (1002, 1.0)):
        uv = UVSet("st", st - [shift, 0.0], np.arange(len(st)), "faceVarying")
        write_texture(str(tmp_path / f"paint.{tile}.png"), paint(uv, tri, unit, tris.reshape(-1), 256))
    layers = []
    for name, (u, p, t, s) in (("source", source), ("target", (unit, points, tris, st))):
        if name == "source":
            uv = UVSet("st", s, np.arange(len(s)), "faceVarying")
            texture = write_texture(str(tmp_path / "source.png"), paint(uv, triangulate(np.full(len(t), 3)), u,
                                                                         t.reshape(-1), 256))
        else:
            texture = str(tmp_path / "paint.<UDIM>.png")
        layers.append(write_mesh_layer(str(tmp_path / f"{name}.usda"), p, np.full(len(t), 3), t.reshape(-1), s, None,
                                       "faceVarying", texture))
    out = tmp_path / "out" / "m.usdc"
    assert main([*layers, "-o", str(out), "-q", "--texture-size", "256"]) == 0
    (sub,) = os.listdir(tmp_path / "out" / "m_textures")
    base = tmp_path / "out" / "m_textures" / sub
    a = read_texture(str(base / "source_warped.exr"), "test", data=True).pixels
    b = read_texture(str(base / "target_warped.exr"), "test", data=True).pixels
    assert psnr(a, b) >= 30.0


def test_debug_images_show_the_end_surface_error_over_both_maps(pair, tmp_path):
    """--debug-images with a surface correspondence adds correspondence_error.png: over the
    source's map the end surface's distance from the target, over the target's the target's
    from the end surface. This pair's end lies on the target (0.05 % of the diagonal at most,
    mean), so almost every texel is below the tolerance (black to blue); none is red."""
    pics = tmp_path / "pics"
    assert main([pair["source"], pair["target"], "-o", str(tmp_path / "m.usdc"), "--frames", "1:2", "-q",
                 "--debug-images", str(pics)]) == 0
    img = read_texture(str(pics / "correspondence_error.png")).pixels[..., :3]
    grey = np.all(np.abs(img - img[0, 0]) < 0.02, axis=2)  # the background and the gap
    painted = img[~grey]
    assert len(painted) > 0.2 * grey.size
    red = (painted[:, 0] > 0.5) & (painted[:, 1] < 0.3)
    yellow = (painted[:, 0] > 0.5) & (painted[:, 1] > 0.5)
    assert red.mean() < 0.005 and yellow.mean() < 0.02, (red.mean(), yellow.mean())
