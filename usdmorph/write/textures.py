"""The morph's textures written into the staging folder: both warped colour textures, the
pre-blended fallback keys between them (thesis eq. 3.13), and every key of each other textured
input; a UDIM set cut tile by tile from its mosaic. Each EXR records what it is in its header."""

from __future__ import annotations

import os

import numpy as np

from .._version import __version__
from ..material.keys import TextureSet
from ..runtime import progress
from ..udim import TILE_TOKEN, tile_box
from ..warp.blend import cross_fade
from ..warp.normals import normalise
from . import image_write


def tiles_of(name: str, pixels: np.ndarray, used: tuple[int, ...], grid: tuple[int, int], size: int):
    """(tile, file name, pixels) to write: the one image, or each UDIM tile of a mosaic
    (``grid`` columns x rows of ``size``², tile row 0 at the bottom)."""
    if not used:
        yield 0, name, pixels
        return
    for tile in used:
        top, left = tile_box(tile, grid[1], (size, size))
        yield tile, name.replace(TILE_TOKEN, str(tile)), pixels[top : top + size, left : left + size]


class _Writer:
    """One EXR, or one per UDIM tile cut from the mosaic, into the staging folder."""

    def __init__(self, staging, textures: TextureSet, grid: tuple[int, int], size: int, exr):
        self.staging, self.textures, self.grid, self.size, self.exr = staging, textures, grid, size, exr

    def __call__(self, name: str, pixels: np.ndarray, layout: str, metadata: dict) -> None:
        self._each(name, (pixels,), layout, metadata, lambda path, cut, **kw: image_write.write_exr(path, cut[0], **kw))

    def blend(self, name: str, a: np.ndarray, b: np.ndarray, weight: float, layout: str, metadata: dict) -> None:
        """``self(name, cross_fade(a, b, weight), ...)``: the same files, the blend made as written."""
        self._each(name, (a, b), layout, metadata,
                   lambda path, cut, **kw: image_write.write_exr_blend(path, cut[0], cut[1], weight, **kw))

    def _each(self, name: str, images: tuple, layout: str, metadata: dict, write) -> None:
        """``write(path, cuts, ...)`` for the one file, or each UDIM tile cut alike from every image."""
        for parts in zip(*(tiles_of(name, img, self.textures.used, self.grid, self.size) for img in images)):
            tile, file = parts[0][0], parts[0][1]
            progress.note(f"writing {file}")
            write(self.staging.texture_path(file), [p[2] for p in parts], half=self.exr.half,
                  compression=self.exr.compression, tiled=self.exr.tiled, layout=layout,
                  metadata={**metadata, **({"usdmorph:udimTile": str(tile)} if tile else {})})


def write_textures(staging, textures: TextureSet, warped: dict, sources: dict, extra, grid: tuple[int, int],
                   size: int, exr) -> None:
    """Write every texture of ``textures``. ``warped``: "source" / "target" -> (h, w, c) straight
    colour; ``sources``: the same roles -> the input image's path (recorded in the header);
    ``extra``: the other inputs (``material.inputs.Channel``); ``exr``: the resolved EXR options
    (``half``, ``compression``, ``tiled``, ``working_space``)."""
    tool = f"usdmorph {__version__}"
    emit = _Writer(staging, textures, grid, size, exr)
    space = exr.working_space
    for role in ("source", "target"):
        emit(textures.colour[role], warped[role], textures.layout,
             {"software": tool, "usdmorph:inputTexture": os.path.basename(sources[role]), "oiio:ColorSpace": space})
    for (_t, w), name in list(zip(textures.keys, textures.key_names))[1:-1]:  # thesis eq. 3.13
        emit.blend(name, warped["source"], warped["target"], w, textures.layout,
                   {"software": tool, "usdmorph:blendWeight": f"{w:.6g}", "oiio:ColorSpace": space})
    for ch in extra:
        if ch.textured:
            _write_input(emit, textures, ch, tool, space)


def _write_input(emit, textures: TextureSet, ch, tool: str, working_space: str) -> None:
    """Every key of one other input: both ends (a constant end as an image) and the blends."""
    shape = emit.grid[1] * emit.size, emit.grid[0] * emit.size
    ends = [ch.end_image(i, shape) for i in (0, 1)]
    layout = "Y" if ch.mx_type == "float" else "RGB"  # a normal's x, y, z as R, G, B
    space = working_space if ch.kind == "colour" else "raw"
    keys = textures.keys
    buf = None
    for k, ((_t, w), name) in enumerate(zip(keys, textures.inputs[ch.name])):
        img = ends[0] if k == 0 else ends[1] if k == len(keys) - 1 else cross_fade(ends[0], ends[1], w, out=buf)
        if 0 < k < len(keys) - 1:
            buf = img
            if ch.kind == "normal":  # a blend of unit vectors is shorter: renormalise
                normalise(img)
        emit(name, img, layout, {"software": tool, "usdmorph:input": ch.name, "usdmorph:blendWeight": f"{w:.6g}",
                                 "oiio:ColorSpace": space})
