"""Normal maps through the morph: each warped normal is re-expressed in the shared map's
tangent frame, so the shading normal it gives is the input's (issue 6, section 2)."""

from __future__ import annotations

import numpy as np
import pytest
from builders import analytic, grid_mesh, similarity, write_mesh_layer, write_texture
from fidelity import bilinear
from pxr import Usd
from stage_checks import morph_stage_errors

import usdmorph
from usdmorph.mesh import triangulate
from usdmorph.read import image_read

SIZE = 192


def world_normal(p: np.ndarray) -> np.ndarray:
    """The shading normal field on the flat sheet (z = 0), as a function of the point."""
    n = np.stack([0.35 * np.sin(2 * np.pi * p[..., 0]), 0.35 * np.cos(2 * np.pi * 1.5 * p[..., 1]),
                  np.ones(p.shape[:-1])], -1)
    return n / np.linalg.norm(n, axis=-1, keepdims=True)


def _map(angle, scale, mirror):
    """The linear part L and offset of st = L (xy - 0.5) + 0.5 (``builders.similarity``)."""
    m = np.diag([-1.0, 1.0]) if mirror else np.eye(2)
    a = np.radians(angle)
    r = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
    return scale * r @ m


def normal_map(angle, scale, mirror):
    """The texture of that UV map encoding ``world_normal`` in its tangent frame (x along
    dP/ds, y along dP/dt, z along the surface normal), as (n + 1) / 2."""
    lin = _map(angle, scale, mirror)
    inv = np.linalg.inv(lin)
    x = (np.arange(SIZE) + 0.5) / SIZE
    s, t = np.meshgrid(x, 1.0 - x)
    st = np.stack([s, t], -1)
    p = (st - 0.5) @ inv.T + 0.5  # the sheet's point at each texel centre
    w = world_normal(p)
    tangent = inv[:, 0] / np.linalg.norm(inv[:, 0])  # dP/ds in the sheet's plane
    bitangent = inv[:, 1] / np.linalg.norm(inv[:, 1])
    comps = np.stack([w[..., :2] @ tangent, w[..., :2] @ bitangent, w[..., 2]], -1)
    return ((comps + 1.0) / 2.0).astype(np.float32)


@pytest.mark.parametrize("mirror", [False, True], ids=["turned", "mirrored"])
def test_warped_normal_maps_shade_like_their_inputs(tmp_path, mirror):
    p99, worst = _shading_error(tmp_path, mirror)
    assert p99 < 0.5 and worst < 2.0, (p99, worst)


def test_without_the_turn_the_normals_would_be_wrong(tmp_path, monkeypatch):
    """The reframing is what makes the test above pass: the same morph with every turn the
    identity (the warped normals left in the input maps' frames) shades tens of degrees off."""
    import usdmorph.warp.normals as normals

    monkeypatch.setattr(normals, "turns_between", lambda frames_in, _out: np.tile(np.eye(2), (len(frames_in[0]), 1, 1)))
    monkeypatch.setattr(normals, "tangent_turns", lambda shared, _input: np.tile(np.eye(2), (len(shared), 1, 1)))
    p99, _worst = _shading_error(tmp_path, False)
    assert p99 > 20.0, p99


def _shading_error(tmp_path, mirror) -> tuple[float, float]:
    """(p99, max) in degrees over both ends: the shading normal the warped normal maps give
    against ``world_normal``; the blends between are checked to be unit vectors."""
    points, counts, indices, base = grid_mesh(8, 8)
    maps = ((25.0, 0.65, False), (-110.0, 0.6, mirror))
    folder = tmp_path / "in"
    folder.mkdir()
    layers = []
    for role, (angle, scale, mir) in zip(("s", "t"), maps):
        colour = write_texture(str(folder / f"{role}_colour.exr"), analytic(np.random.default_rng(0).random((SIZE, SIZE, 2))))
        normal = write_texture(str(folder / f"{role}_normal.exr"), normal_map(angle, scale, mir))
        layers.append(write_mesh_layer(str(folder / f"{role}.usda"), points, counts, indices,
                                       similarity(base, angle, scale, mirror=mir), None, "vertex", colour,
                                       root=role.upper(),
                                       inputs={"normal": (normal, "rgb", (2, 2, 2, 1), (-1, -1, -1, 0))}))
    r = usdmorph.morph(*layers, str(tmp_path / "m.usdc"), frames=(1, 48))
    assert morph_stage_errors(Usd.Stage.Open(str(tmp_path / "m.usdc")), points, points, 1, 48) == []
    files = r.report["material_inputs"]["normal"]["files"]

    tri = triangulate(counts)
    shared = r.shared_uv.corners()[tri.corners]
    corners3d = points[indices][tri.corners]
    k = np.random.default_rng(1).integers(0, len(shared), 4000)
    w = np.random.default_rng(2).dirichlet((4, 4, 4), len(k))
    at_shared = np.einsum("nj,njc->nc", w, shared[k])
    p = np.einsum("nj,njc->nc", w, corners3d[k])
    # each point's tangent frame in the shared map: d P / d st of its triangle
    e3 = np.stack([corners3d[k, 1] - corners3d[k, 0], corners3d[k, 2] - corners3d[k, 0]], -1)
    euv = np.stack([shared[k, 1] - shared[k, 0], shared[k, 2] - shared[k, 0]], -1)
    frame = np.einsum("nij,njk->nik", e3, np.linalg.inv(euv))
    frame /= np.linalg.norm(frame, axis=1, keepdims=True)
    want = world_normal(p)
    angles = []
    for name in (files[0], files[-1]):  # both ends: each input's normals, in the shared frame
        n = bilinear(image_read.read_texture(name, data=True).pixels, at_shared)
        assert np.allclose(np.linalg.norm(n, axis=1), 1.0, atol=2e-3)  # renormalised (half floats)
        got = frame[:, :, 0] * n[:, :1] + frame[:, :, 1] * n[:, 1:2] + np.array([0, 0, 1.0]) * n[:, 2:]
        got /= np.linalg.norm(got, axis=1, keepdims=True)
        angles.append(np.degrees(np.arccos(np.clip((got * want).sum(1), -1, 1))))
    # the blends between them are unit vectors too
    mid = image_read.read_texture(files[len(files) // 2], data=True).pixels
    assert np.allclose(np.linalg.norm(bilinear(mid, at_shared), axis=1), 1.0, atol=5e-3)
    angle = np.concatenate(angles)
    return float(np.percentile(angle, 99)), float(angle.max())


def test_the_2d_turn_is_the_maps_rotation_or_reflection():
    """``tangent_turns`` of a map turned 135 degrees is that turn; of a mirrored map, the mirror."""
    from usdmorph.warp.normals import tangent_turns

    tri = np.array([[[0.1, 0.1], [0.5, 0.1], [0.1, 0.5]]])
    a = np.radians(135.0)
    r = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
    u = tangent_turns((tri - 0.3) @ r.T * 0.7 + 0.5, tri)[0]
    np.testing.assert_allclose(u, r, atol=1e-12)
    mirrored = tangent_turns((tri - 0.3) * [-1, 1] + 0.5, tri)[0]
    np.testing.assert_allclose(mirrored, np.diag([-1.0, 1.0]), atol=1e-12)


def _twisted(points: np.ndarray) -> np.ndarray:
    """The sheet squashed to 40 % in y and twisted up to 70 degrees about its x axis."""
    x, y = points[:, 0], 0.4 * (points[:, 1] - 0.5)
    a = np.radians(70.0) * x
    return np.stack([x, y * np.cos(a), y * np.sin(a) + 0.3 * (x - 0.5) ** 2], axis=1)


def _tangent_field(st: np.ndarray) -> np.ndarray:
    """A normal-map perturbation defined in a map's own tangent space, as a function of st."""
    n = np.stack([0.4 * np.sin(2 * np.pi * st[..., 0]), 0.3 * np.cos(3 * np.pi * st[..., 1]), np.ones(st.shape[:-1])], -1)
    return n / np.linalg.norm(n, axis=-1, keepdims=True)


def _tangent_image(uv_map) -> np.ndarray:
    x = (np.arange(SIZE) + 0.5) / SIZE
    s, t = np.meshgrid(x, 1.0 - x)
    return ((_tangent_field(np.stack([s, t], -1)) + 1.0) / 2.0).astype(np.float32)


def test_normal_maps_on_a_stretched_map_shade_as_their_inputs_do(tmp_path):
    """Issue 15, item 3: the same UV layout on a squashed and twisted target. Each end's normal
    map is re-expressed with that end's 3D tangent frames, so the shading normal a renderer
    rebuilds from the output (per-triangle frames of the shared map on that end's geometry,
    Gram-Schmidt) is the one the input gives on its own geometry. 0.4.0's 2D turn was 4.6 degrees
    off on average, 17 at p95, 31 at most on the target side; the goal is 0.5 / 2."""
    from usdmorph.warp.normals import tangent_frames

    points, counts, indices, base = grid_mesh(10, 10, quads=False)
    geometry = {"s": points, "t": _twisted(points)}
    uvs = {"s": similarity(base, 20.0, 0.7), "t": similarity(base, -35.0, 0.75)}
    folder = tmp_path / "in"
    folder.mkdir()
    layers = []
    normal = {}
    for role in ("s", "t"):
        colour = write_texture(str(folder / f"{role}_colour.exr"), analytic(np.random.default_rng(0).random((SIZE, SIZE, 2))))
        normal[role] = write_texture(str(folder / f"{role}_normal.exr"), _tangent_image(uvs[role]))
        layers.append(write_mesh_layer(str(folder / f"{role}.usda"), geometry[role], counts, indices, uvs[role], None,
                                       "vertex", colour, root=role.upper(),
                                       inputs={"normal": (normal[role], "rgb", (2, 2, 2, 1), (-1, -1, -1, 0))}))
    r = usdmorph.morph(*layers, str(tmp_path / "m.usdc"), frames=(1, 48), texture_size=512)
    files = r.report["material_inputs"]["normal"]["files"]
    tri = triangulate(counts)
    shared = r.shared_uv.corners()[tri.corners]
    rng = np.random.default_rng(3)
    k = rng.integers(0, len(shared), 6000)
    w = rng.dirichlet((4, 4, 4), len(k))
    at_shared = np.einsum("nj,njc->nc", w, shared[k])
    stats = {}
    for role, name in (("s", files[0]), ("t", files[-1])):
        tri_points = geometry[role][indices][tri.corners]
        own = uvs[role][indices][tri.corners]
        ti, bi, n, _ok = (a[k] for a in tangent_frames(tri_points, own))
        truth = _tangent_field(np.einsum("nj,njc->nc", w, own[k]))  # what the input shows, on its own
        want = ti * truth[:, :1] + bi * truth[:, 1:2] + n * truth[:, 2:]
        ts, bs, n, _ok = (a[k] for a in tangent_frames(tri_points, shared))
        got_t = bilinear(image_read.read_texture(name, data=True).pixels, at_shared)
        got = ts * got_t[:, :1] + bs * got_t[:, 1:2] + n * got_t[:, 2:]
        got /= np.linalg.norm(got, axis=1, keepdims=True)
        err = np.degrees(np.arccos(np.clip((got * want).sum(1), -1, 1)))
        stats[role] = (err.mean(), np.percentile(err, 95), err.max())
    for mean, p95, _worst in stats.values():
        assert mean < 0.5 and p95 < 2.0, stats
