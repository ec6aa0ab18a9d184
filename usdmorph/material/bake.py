"""One side's looks baked into one atlas: a whole asset (several meshes, a material per face
through GeomSubsets) becomes one surface with one UV map, one colour texture and one texture
(or constant) per other input, which the morph then reads like any single textured mesh.

The atlas keeps the side's own UV charts (every part's, cut where its UVs are cut), each scaled
to its share of the side's surface area, so texel density is even over the asset whatever
each material's UVs measured (a kit's swatch UVs run to +-46), and packs them with the shared
map's packer (``uv/packing.pack``: xatlas places, usdmorph moves the charts rigidly). Each texel
then shows what the renderer shows at its surface point: the material bound to its face, its
colour texture looked up at the face's own UVs (wrap, UDIM tiles and colour weight as read),
each other input likewise, or the input's constant; a face's material lacking an input gives
it the shader's default. Tangent-space normals are turned from each material's UV frame into
the atlas's (``warp/normals.reframe_normals``), so each keeps its meaning. Gutter texels take
their nearest covered texel's material.

Written as float EXRs (linear, no colour transform) into the run's scratch folder.
"""

from __future__ import annotations

import logging
import os
from dataclasses import replace

import numpy as np

from .. import channels
from ..mesh import triangulate
from ..model import SURFACE_INPUTS, Look, MaterialInput, MeshData, TextureRef, UVSet
from ..read import image_read
from ..read.image_bake import write_float_exr
from ..read.textures import read_colour, read_mosaic
from ..texcoord import apply as through
from ..udim import tiles_used
from ..warp.coverage import compute_coverage
from ..warp.gutter import nearest_known, unpremultiply
from ..warp.normals import reframe_normals
from ..warp.resample import warp_texture
from .inputs import _end, _select

log = logging.getLogger("usdmorph")

#: the atlas's side when every look's texture is smaller (a kit's 32² swatches), and at most
BAKE_MIN, BAKE_MAX = 1024, 4096


def needs_bake(mesh: MeshData) -> bool:
    """Not baked yet, and the faces wear more than one material, or a texture is looked up
    through a transform of the mesh's UVs (``texcoord.py``: the baked atlas has none)."""
    if mesh.baked_from:
        return False
    return bool(mesh.looks) or any(ref.transform for ref in _textures(mesh))


def _textures(mesh: MeshData) -> list[TextureRef]:
    refs = [mesh.texture] + [m.texture for m in mesh.material if m.texture is not None]
    return [r for r in refs if r is not None]


def _looks(mesh: MeshData) -> tuple:
    """The looks to bake: the mesh's, or its one material on every face."""
    if mesh.looks:
        return mesh.looks
    return (Look(faces=np.arange(len(mesh.face_counts), dtype=np.int64), texture=mesh.texture,
                 material=mesh.material, binding=f"<{mesh.prim_path}>"),)


def bake_size(mesh: MeshData) -> int:
    """The atlas's side: the largest look texture's (a UDIM texture's tiles side by side), at
    least ``BAKE_MIN``, at most ``BAKE_MAX``."""
    from ..read.textures import atlas_side

    sides = []
    for look in mesh.looks:
        path = look.texture.udim_tiles[0][1] if look.texture.udim_tiles else look.texture.resolved
        try:
            sides.append(atlas_side(image_read.image_size(path), look.texture))
        except Exception:  # noqa: BLE001 - a texture that does not read is reported where it is decoded
            continue
    return int(min(BAKE_MAX, max([BAKE_MIN, *sides])))


def _cut_at_looks(mesh: MeshData) -> tuple[np.ndarray, np.ndarray]:
    """((c,) the UV value of each corner, made distinct per look: the charts are cut where two
    materials meet, so each gets its own gutter and no lookup blends one material into another;
    (k,) the value each new one copies)."""
    corner_look = np.repeat(face_looks(mesh), mesh.face_counts)
    _u, cut = np.unique(mesh.uv.corner_index * max(len(mesh.looks), 1) + corner_look, return_inverse=True)
    return cut.astype(np.int64), _u // max(len(mesh.looks), 1)


def atlas(mesh: MeshData, tris, size: int) -> UVSet:
    """The side's UV charts, cut where materials meet, packed into [0, 1]², each at its share of
    the surface's area."""
    from ..triangles import islands
    from ..uv.packing import pack

    corner_index, value_of = _cut_at_looks(mesh)
    values = mesh.uv.values[value_of]
    tri_values = corner_index[tris.corners]
    count, labels = islands(tri_values)
    p = mesh.points[mesh.face_indices[tris.corners]]
    area = 0.5 * np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), axis=1)
    per_chart = np.bincount(labels, weights=area, minlength=count)
    shares = per_chart / per_chart.sum() if per_chart.sum() > 0 else np.full(count, 1.0 / max(count, 1))
    packed = pack(values, corner_index, tris, labels, count, shares, size)
    return UVSet(name="st", values=packed.values, corner_index=packed.corner_index, interpolation="faceVarying")


def face_looks(mesh: MeshData) -> np.ndarray:
    """(f,) the look each face wears (0 for all when the mesh has none)."""
    face_look = np.zeros(len(mesh.face_counts), dtype=np.int64)
    for k, look in enumerate(mesh.looks):
        face_look[look.faces] = k
    return face_look


def _texel_looks(mesh: MeshData, tris, coverage) -> np.ndarray:
    """(h, w) the look each texel shows: its triangle's face's, a gutter texel its nearest
    covered texel's."""
    face_look = face_looks(mesh)
    tri = coverage.tri_id.astype(np.int64)
    if coverage.gutter_offsets is not None:
        h, w = tri.shape
        rows, cols = np.indices((h, w))
        tri = tri[rows + coverage.gutter_offsets[..., 0], cols + coverage.gutter_offsets[..., 1]]
    return face_look[tris.face[np.maximum(tri, 0)]]


def _only(coverage, tris, mesh: MeshData, k: int, cache: dict):
    """The coverage of look ``k``'s triangles alone (the others' texels are gutter to it, filled
    from its own), so each look samples only its own texels: a kit's 32² swatch read at UVs of
    +-46 supersamples every texel 64 times, once per look instead of once per look per texel."""
    if k not in cache:
        mine = face_looks(mesh)[tris.face] == k
        tri_id = np.where((coverage.tri_id >= 0) & mine[np.maximum(coverage.tri_id, 0)], coverage.tri_id, -1)
        hit = tri_id >= 0
        cache[k] = replace(coverage, tri_id=tri_id.astype(coverage.tri_id.dtype), inside=coverage.inside & hit,
                           gutter_offsets=nearest_known(hit) if hit.any() and not hit.all() else None)
    return cache[k]


def bake_looks(mesh: MeshData, role: str, scratch: str, filter: str = "bilinear", size: int | None = None) -> MeshData:
    """``mesh`` with its looks baked (module docstring): a fresh ``uv`` atlas, ``texture`` the
    baked colour, ``material`` the baked (or constant) other inputs, ``baked_from`` every texture
    read. A mesh that wears one material is returned as it is."""
    if not needs_bake(mesh):
        return mesh
    mesh = replace(mesh, looks=_looks(mesh))
    tris = triangulate(mesh.face_counts)
    size = size or bake_size(mesh)
    new_uv = atlas(mesh, tris, size)
    atlas_tri = new_uv.corners()[tris.corners]
    # the gutter: each chart's own colours dilated (no seam continuation: across a material's edge
    # it would carry the other material in)
    coverage = compute_coverage(atlas_tri, (size, size))
    where = _texel_looks(mesh, tris, coverage)
    own_tri = mesh.uv.corners()[tris.corners]
    folder = os.path.join(scratch, f"baked-{role}")
    read: list[TextureRef] = []

    # the colour: every look's texture, premultiplied, in one layout
    images = []
    for look in mesh.looks:
        img, grid, _tile = read_colour(look.texture, through(look.texture.transform, own_tri))
        images.append((img, np.asarray(grid, dtype=np.float64)))
        read.append(look.texture)
    layout = images[0][0].channels
    for img, _grid in images[1:]:
        layout = channels.common_layout(layout, img.channels)
    colour = np.zeros((size, size, len(layout)), dtype=np.float32)
    alone: dict = {}  # look -> the coverage of its triangles alone (``_only``)
    for k, (look, (img, grid)) in enumerate(zip(mesh.looks, images)):
        pixels = channels.conform(img.pixels, img.channels, layout)
        warped = warp_texture(pixels, _only(coverage, tris, mesh, k, alone), through(look.texture.transform, own_tri) / grid,
                              wrap=look.texture.wrap, filter=filter)
        mine = where == k
        colour[mine] = warped[mine]
    colour_path = write_float_exr(os.path.join(folder, "looks-colour.exr"), colour)
    names = sorted({look.binding.split(" (")[0].strip("<>").rsplit("/", 1)[-1] for look in mesh.looks})
    texture = TextureRef(resolved=colour_path, authored="", color_space="raw", identifier=mesh.layer, wrap=("clamp", "clamp"),
                         origin=f"the {len(mesh.looks)} materials of {mesh.prim_path} (baked into one atlas)",
                         opacity_from_alpha=any(look.texture.opacity_from_alpha for look in mesh.looks))
    material, more = _bake_inputs(mesh, tris, coverage, where, own_tri, atlas_tri, folder, filter, alone)
    read += more
    log.info("%s: %d materials baked into one %dx%d atlas (%s)", role, len(mesh.looks), size, size,
             "; ".join(names[:6]) + (" ..." if len(names) > 6 else ""))
    return replace(mesh, uv=new_uv, texture=texture, material=material, baked_from=tuple(read))


def _bake_inputs(mesh: MeshData, tris, coverage, where, own_tri, atlas_tri, folder: str, filter: str, alone: dict):
    """(the other inputs, the textures read): per ``SURFACE_INPUTS`` name any look authors, one
    constant where every look has the same, else one baked texture."""
    by_look = [{m.name: m for m in look.material} for look in mesh.looks]
    size = coverage.shape[0]
    decoded: dict = {}
    out, read = [], []
    for name, (kind, mx_type, _default) in SURFACE_INPUTS.items():
        if not any(name in b for b in by_look):
            continue
        ends = [_end(b.get(name), name) for b in by_look]
        if all(e.texture is None for e in ends) and len({_key(e.value) for e in ends}) == 1:
            out.append(MaterialInput(name=name, value=ends[0].value))
            continue
        width = 1 if mx_type == "float" else 3
        plane = np.zeros((size, size, width), dtype=np.float32)
        data = kind != "colour"
        for k, inp in enumerate(ends):
            mine = where == k
            if inp.texture is None:
                plane[mine] = np.atleast_1d(np.asarray(inp.value, dtype=np.float32))[:width]
                continue
            ref = inp.texture
            read.append(ref)
            looked_up = through(ref.transform, own_tri)  # the st this texture is read at
            key = (ref.resolved, ref.color_space, data)
            if key not in decoded:
                if ref.udim_tiles:
                    mosaic = read_mosaic(ref, ref.color_space, data=data, used=tiles_used(looked_up))
                    decoded[key] = (mosaic.image, np.array([mosaic.columns, mosaic.rows], dtype=np.float64))
                else:
                    decoded[key] = (image_read.read_texture(ref.resolved, ref.origin, ref.color_space, data=data), 1.0)
            img, grid = decoded[key]
            values = img.pixels if data else unpremultiply(img.pixels, img.channels)
            chosen = _select(values, img.channels, inp, mx_type)
            warped = warp_texture(chosen, _only(coverage, tris, mesh, k, alone), looked_up / grid, wrap=ref.wrap,
                                  filter=filter, signed=data)
            if kind == "normal":  # from the texture's own frames (the st it is read at) into the atlas's
                tri_points = mesh.points[mesh.face_indices[tris.corners]]
                reframe_normals(warped, coverage, looked_up, tri_points, atlas_tri)
            plane[mine] = warped[mine]
        path = write_float_exr(os.path.join(folder, f"looks-{name}.exr"), plane)
        baked = TextureRef(resolved=path, authored="", color_space="raw", identifier=mesh.layer,
                           origin=f"{name} of the {len(mesh.looks)} materials of {mesh.prim_path} (baked)",
                           wrap=("clamp", "clamp"))
        out.append(MaterialInput(name=name, texture=baked, output="rgb" if width == 3 else "r"))
    return tuple(out), read


def _key(value):
    return tuple(np.atleast_1d(np.asarray(value, dtype=np.float64)).round(9).tolist())
