"""A normal map through a surface correspondence: the target's tangent-space normals, written
in the target's own tangent frames (six cube charts), come out of the morph re-expressed in the
shared map's frames on the end geometry, seams of the target's map included (issue 14)."""

from __future__ import annotations

import numpy as np
from builders import write_mesh_layer, write_texture
from fidelity import bilinear, paint
from pxr import Usd, UsdGeom

import usdmorph
from tests.helpers.pairs import pair_meshes
from tests.helpers.shapes import rotation
from usdmorph.mesh import triangulate
from usdmorph.model import UVSet
from usdmorph.read import image_read
from usdmorph.warp.coverage import compute_coverage
from usdmorph.warp.normals import tangent_frames

SIZE = 512
TURN = rotation([1.0, 2.0, 0.5], 130.0)  # the pair's pose (pairs.posed)


def _field(u: np.ndarray) -> np.ndarray:
    """A world-space perturbation on the target, a function of the surface's parameter u."""
    p = np.stack([np.sin(3 * u[:, 0]), np.cos(2 * u[:, 1]), np.sin(2 * u[:, 2] + 1)], axis=1)
    return p @ TURN.T


def _shading(normal: np.ndarray, u: np.ndarray) -> np.ndarray:
    """The shading normal: the face normal tilted along the surface by the field."""
    p = 0.5 * _field(u)
    p -= np.einsum("nd,nd->n", p, normal)[:, None] * normal
    w = normal + p
    return w / np.linalg.norm(w, axis=1, keepdims=True)


def _normal_map(unit, points, tris, st) -> np.ndarray:
    """The target's normal map: the shading normal in its own per-triangle tangent frames."""
    tri_st = st.reshape(-1, 3, 2)
    cov = compute_coverage(tri_st, (SIZE, SIZE), ring=4)
    img = np.zeros((SIZE, SIZE, 3), np.float32)
    img[..., 2] = 1.0
    hit = cov.tri_id >= 0
    k = cov.tri_id[hit]
    bary = cov.bary[hit].astype(np.float64)
    t, b, n, _ok = tangent_frames(points[tris], tri_st)
    u = np.einsum("nj,njc->nc", bary, unit[tris][k])
    w = _shading(n[k], u / np.linalg.norm(u, axis=1, keepdims=True))
    img[hit] = np.stack([(w * t[k]).sum(1), (w * b[k]).sum(1), (w * n[k]).sum(1)], axis=1)
    return ((img + 1.0) / 2.0).astype(np.float32)


def test_the_targets_normals_arrive_in_the_shared_frames(tmp_path):
    source, target, _truth = pair_meshes(rings=32, levels=5)
    layers = []
    for name, (unit, points, tris, st) in (("source", source), ("target", target)):
        uv = UVSet("st", st, np.arange(len(st)), "faceVarying")
        colour = write_texture(str(tmp_path / f"{name}.png"),
                               paint(uv, triangulate(np.full(len(tris), 3)), unit, tris.reshape(-1), 128))
        inputs = {}
        if name == "target":
            normal = write_texture(str(tmp_path / "normal.exr"), _normal_map(unit, points, tris, st))
            inputs = {"normal": (normal, "rgb", (2, 2, 2, 1), (-1, -1, -1, 0))}
        layers.append(write_mesh_layer(str(tmp_path / f"{name}.usda"), points, np.full(len(tris), 3), tris.reshape(-1),
                                       st, None, "faceVarying", colour, inputs=inputs))
    out = tmp_path / "m.usdc"
    r = usdmorph.morph(*layers, str(out), frames=(1, 24), texture_size=SIZE)
    assert r.report["correspondence"]["straddling_triangles"] > 0
    stage = Usd.Stage.Open(str(out))
    mesh = UsdGeom.Mesh(next(p for p in stage.Traverse() if p.IsA(UsdGeom.Mesh)))
    end = np.asarray(mesh.GetPointsAttr().Get(24), dtype=np.float64)
    unit, _points, tris, _st = source
    shared = r.shared_uv.corners()[triangulate(np.full(len(tris), 3)).corners]
    rng = np.random.default_rng(3)
    k = rng.integers(0, len(tris), 6000)
    w = rng.dirichlet((4, 4, 4), len(k))
    at = np.einsum("nj,njc->nc", w, shared[k])
    t, b, n, ok = tangent_frames(end[tris[k]], shared[k])
    u = np.einsum("nj,njc->nc", w, unit[tris[k]])
    want = _shading(n, u / np.linalg.norm(u, axis=1, keepdims=True))
    img = image_read.read_texture(r.report["material_inputs"]["normal"]["files"][-1], data=True).pixels
    got_tangent = bilinear(img, at)
    got = t * got_tangent[:, :1] + b * got_tangent[:, 1:2] + n * got_tangent[:, 2:]
    got /= np.linalg.norm(got, axis=1, keepdims=True)
    angle = np.degrees(np.arccos(np.clip((got * want).sum(1), -1, 1)))[ok]
    # measured: mean 0.48, p95 1.25, max 2.8 degrees; read without the re-expression: mean 32
    assert np.mean(angle) <= 1.0 and np.percentile(angle, 95) <= 2.5, (np.mean(angle), np.percentile(angle, 95))
