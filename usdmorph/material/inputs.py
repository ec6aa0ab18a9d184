"""The material's other inputs (roughness, metallic, emissiveColor, ...): read, warp, blend.

For every UsdPreviewSurface input in ``model.SURFACE_INPUTS`` that either input material
authors, the morph gets one channel: each end is the input's texture (decoded, the texture's
``scale`` and ``bias`` applied, the chosen output taken, then warped into the shared map like the
colour) or its constant (the authored value, else the spec's default), and the same
time-varying weight mixes them. Colour inputs are decoded and converted like diffuseColor; data
inputs are read as stored and never colour-converted. A tangent-space normal map (``normal``,
its scale and bias taking it to [-1, 1]) is read as data; each warped normal's (x, y) is then
turned by its triangle's rotation or reflection from the input map to the shared map
(``warp/normals.reframe_normals``) and renormalised; its blends are renormalised too. Both ends
constant: no texture at all.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model import SURFACE_INPUTS, Image, MaterialInput, MeshData
from ..read import image_read
from ..read.textures import read_mosaic
from ..udim import tiles_used
from ..warp.coverage import Coverage
from ..warp.gutter import unpremultiply
from ..warp.normals import reframe_normals, turn_normals
from ..warp.resample import warp_texture

_INDEX = {"r": 0, "g": 1, "b": 2, "a": 3}


@dataclass(frozen=True)
class Channel:
    """One morphed input. ``pixels``: (source, target) warped (h, w, 1 | 3) float32 for the
    textured ends, None for a constant end; ``values``: the constant of each end (None for a
    textured one)."""

    name: str
    kind: str  # "colour", "data" or "normal"
    mx_type: str  # "float", "color3" or "vector3"
    pixels: tuple[np.ndarray | None, np.ndarray | None]
    values: tuple[float | tuple | None, float | tuple | None]
    sources: tuple[str, str]  # what each end came from, for the report

    @property
    def textured(self) -> bool:
        return any(p is not None for p in self.pixels)

    def end_image(self, i: int, shape: tuple[int, int]) -> np.ndarray:
        """End i as an image: the warped texture, or its constant everywhere."""
        if self.pixels[i] is not None:
            return self.pixels[i]
        value = np.atleast_1d(np.asarray(self.values[i], dtype=np.float32))
        return np.broadcast_to(value, (*shape, len(value))).copy()


def _end(inp: MaterialInput | None, name: str) -> MaterialInput:
    return inp if inp is not None else MaterialInput(name=name, value=SURFACE_INPUTS[name][2])


def _select(pixels: np.ndarray, layout: str, inp: MaterialInput, mx_type: str) -> np.ndarray:  # noqa: ARG001 - the caller's shape
    """The texture's chosen output, with its scale and bias: (h, w, 3) for rgb, (h, w, 1) else.
    A one-channel image's r, g and b are that channel and its a is 1 (the spec's rule)."""
    grey = layout.startswith("Y")
    alpha = layout.endswith("A")
    if inp.output == "rgb":
        rgb = np.repeat(pixels[..., :1], 3, axis=2) if grey else pixels[..., :3]
        return rgb * np.float32(inp.scale[:3]) + np.float32(inp.bias[:3])
    i = _INDEX[inp.output]
    if i == 3:
        plane = pixels[..., -1:] if alpha else np.ones(pixels.shape[:2] + (1,), np.float32)
    else:
        plane = pixels[..., :1] if grey else pixels[..., i : i + 1]
    return np.ascontiguousarray(plane * np.float32(inp.scale[i]) + np.float32(inp.bias[i]), dtype=np.float32)


def morph_channels(src: MeshData, tgt: MeshData, coverage: Coverage, tri_corners: np.ndarray, filter: str,
                   working_space: str, shared_st: np.ndarray | None = None, target_texels=None) -> list[Channel]:
    """Every channel of the morph besides diffuseColor, in ``SURFACE_INPUTS`` order.
    ``shared_st``: (t, 3, 2) the shared map's triangles in its own (UDIM) space, for the
    tangent frames of normal maps (each end's on that end's geometry). ``target_texels``:
    (``warp.transfer.Straddles``, (k, 2, 2) normal turns) where a surface correspondence reads
    the target's map texel by texel."""
    by_side = [{m.name: m for m in mesh.material} for mesh in (src, tgt)]
    decoded: dict[tuple, tuple[Image, np.ndarray | float]] = {}  # one decode per file and mode (an ORM texture feeds three inputs)
    out = []
    for name, (kind, mx_type, _default) in SURFACE_INPUTS.items():
        if name not in by_side[0] and name not in by_side[1]:
            continue
        ends = [_end(by_side[i].get(name), name) for i in (0, 1)]
        pixels: list[np.ndarray | None] = [None, None]
        values: list = [None, None]
        sources = []
        for i, (mesh, inp) in enumerate(zip((src, tgt), ends)):
            if inp.texture is None:
                values[i] = inp.value
                shown = f"{inp.value:g}" if isinstance(inp.value, float) else "(" + ", ".join(f"{v:g}" for v in inp.value) + ")"
                sources.append(f"constant {shown}")
                continue
            ref = inp.texture
            data = kind != "colour"
            key = (ref.resolved, ref.color_space, data)
            if key not in decoded:
                if ref.udim_tiles:
                    mosaic = read_mosaic(ref, ref.color_space, data=data, used=tiles_used(mesh.uv.corners()[tri_corners]))
                    decoded[key] = (mosaic.image, np.array([mosaic.columns, mosaic.rows], dtype=np.float64))
                else:
                    decoded[key] = (image_read.read_texture(ref.resolved, ref.origin, ref.color_space, data=data), 1.0)
            img, grid = decoded[key]
            colour = img.pixels if data else unpremultiply(img.pixels, img.channels)  # straight
            plane = _select(colour, img.channels, inp, mx_type)
            if kind == "colour" and working_space != "lin_rec709":
                plane = image_read.to_working_space(plane, working_space)
            input_tri = mesh.uv.corners()[tri_corners] / grid  # UDIM space -> the mosaic
            per_texel = target_texels if i == 1 else None
            at = (per_texel[0].texels, per_texel[0].st / grid) if per_texel else None
            # data may be signed once scale and bias are applied (a normal in [-1, 1]): no clamp at 0
            pixels[i] = warp_texture(plane, coverage, input_tri, wrap=ref.wrap, filter=filter, signed=data, at_texels=at)
            if kind == "normal":  # each end's normals in the shared map's frames on that end's geometry
                raw = pixels[i].reshape(-1, 3)[per_texel[0].texels].copy() if per_texel else None
                tri_points = mesh.points[mesh.face_indices[tri_corners]]
                reframe_normals(pixels[i], coverage, mesh.uv.corners()[tri_corners], tri_points,
                                coverage.tri_st if shared_st is None else shared_st)
                if per_texel:  # the straddling texels: from the target's own frame there
                    pixels[i].reshape(-1, 3)[per_texel[0].texels] = turn_normals(raw, per_texel[1])
            sources.append(f"{ref.name} ({inp.output})")
        out.append(Channel(name=name, kind=kind, mx_type=mx_type, pixels=(pixels[0], pixels[1]),
                           values=(values[0], values[1]), sources=(sources[0], sources[1])))
    return out
