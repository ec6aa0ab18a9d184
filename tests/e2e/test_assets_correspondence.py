"""Two topologies on a real model, against an exact truth: Spot decimated (libigl's qslim) and
re-unwrapped (xatlas) as the source, Spot itself, posed, scaled, moved and bent, with its
artist's UVs as the target. A decimated vertex lies on (near) the original surface, so its true
place on the target is the bend and pose of its closest original point; both textures paint
one colour field of the original surface's points (``fidelity.surface_colour``)."""

from __future__ import annotations

import os
import sys

import numpy as np
import pytest
from conftest import ASSETS, ROOT

from tests.helpers.builders import write_mesh_layer, write_texture
from tests.helpers.fidelity import paint, psnr
from tests.helpers.pairs import bend, posed
from usdmorph.cli import main
from usdmorph.correspond.match import surface_match
from usdmorph.correspond.surface import Surface
from usdmorph.mesh import triangulate
from usdmorph.model import MeshData, UVSet
from usdmorph.read.image_read import read_texture

pytestmark = [pytest.mark.skipif(not os.path.isdir(ASSETS), reason=f"no public models at {ASSETS}")]

SPOT = os.path.join(ASSETS, "spot", "spot_triangulated.obj")


def _spot():
    sys.path.insert(0, os.path.join(ROOT, "tools"))
    from try_assets import read_obj

    v, f, vt, ft = read_obj(SPOT)
    return v, f, vt[ft.reshape(-1)]


def _decimated(v, f, faces=3000):
    import igl
    import xatlas

    dv, df, _j, _i = igl.qslim(np.asfortranarray(v), np.asfortranarray(f.astype(np.int32)), faces)
    vmap, tris, uvs = xatlas.parametrize(np.asarray(dv, dtype=np.float32), np.asarray(df, dtype=np.uint32))
    # xatlas splits vertices along its seams: weld them back (one point per position)
    return np.asarray(dv), np.asarray(vmap[tris], dtype=np.int64), uvs[tris.reshape(-1)].astype(np.float64)


def _mesh(points, tris, st, layer) -> MeshData:
    uv = UVSet("st", st, np.arange(len(st)), "faceVarying")
    return MeshData(layer=layer, prim_path="/World/Mesh", points=points, face_counts=np.full(len(tris), 3),
                    face_indices=tris.reshape(-1), orientation="rightHanded", subdivision_scheme="none", uv=uv,
                    texture=None, up_axis="Y", meters_per_unit=1.0)


@pytest.fixture(scope="module")
def spot():
    v, f, st = _spot()
    dv, dtri, dst = _decimated(v, f)
    rest = Surface(v, f).closest(dv).point  # each decimated vertex's place on the original
    return dict(v=v, f=f, st=st, dv=dv, dtri=dtri, dst=dst, rest=rest)


@pytest.mark.parametrize("amount, mean_goal, p95_goal", [(0.0, 0.003, 0.01), (0.05, 0.01, 0.03)],
                         ids=["level of detail", "bent"])
def test_spot_decimated_lands_on_its_true_places(spot, amount, mean_goal, p95_goal):
    target = posed(bend(spot["v"], amount), 70.0, 1.8, (0.5, 2.0, -1.0))
    truth = posed(bend(spot["rest"], amount), 70.0, 1.8, (0.5, 2.0, -1.0))
    src, tgt = _mesh(spot["dv"], spot["dtri"], spot["dst"], "source"), _mesh(target, spot["f"], spot["st"], "target")
    wrapped, match = surface_match(src, tgt, triangulate(src.face_counts).corners, None)
    err = np.linalg.norm(wrapped.points - truth, axis=1) / Surface(target, spot["f"]).diagonal
    assert err.mean() <= mean_goal and np.percentile(err, 95) <= p95_goal, (err.mean(), np.percentile(err, 95))
    f = match.figures
    assert f["target_to_end"]["mean"] <= 0.005 and f["target_to_end"]["p99"] <= 0.02
    assert f["inverted_share"] <= 0.005


def test_spot_decimated_morph_brings_the_targets_texture_through(spot, tmp_path):
    target = posed(spot["v"], 70.0, 1.8, (0.5, 2.0, -1.0))
    layers = []
    for name, points, rest, tris, st in (("source", spot["dv"], spot["rest"], spot["dtri"], spot["dst"]),
                                         ("target", target, spot["v"], spot["f"], spot["st"])):
        uv = UVSet("st", st, np.arange(len(st)), "faceVarying")
        tex = write_texture(str(tmp_path / f"{name}.png"),
                            paint(uv, triangulate(np.full(len(tris), 3)), rest, tris.reshape(-1), 512))
        layers.append(write_mesh_layer(str(tmp_path / f"{name}.usda"), points, np.full(len(tris), 3), tris.reshape(-1),
                                       st, None, "faceVarying", tex))
    out = tmp_path / "out" / "spot.usdc"
    assert main([*layers, "-o", str(out), "-q"]) == 0
    (sub,) = os.listdir(tmp_path / "out" / "spot_textures")
    base = tmp_path / "out" / "spot_textures" / sub
    a = read_texture(str(base / "source_warped.exr"), "test", data=True).pixels
    b = read_texture(str(base / "target_warped.exr"), "test", data=True).pixels
    assert psnr(a, b) >= 30.0
