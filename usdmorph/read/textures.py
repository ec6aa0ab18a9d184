"""Textures in: the colour texture of each input decoded whole (a plain file, or the UDIM tiles
read into one mosaic with missing tiles as the fallback), in the layout and working space the
morph uses.

A UDIM texture's tiles must share one size. A tile that does not exist is filled with the
UsdUVTexture's ``fallback``, used as authored (no colour decoding), as the spec says for
textures that cannot be read.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, replace

import numpy as np

from ..errors import InputError, quote_path
from ..model import Image, TextureRef
from ..options import MAX_TEXTURE_SIZE
from ..udim import tile_box, tiles_used, udim_layout
from . import image_read

log = logging.getLogger("usdmorph")


@dataclass(frozen=True)
class Mosaic:
    image: Image  # all tiles, rows from the top like every image
    columns: int
    rows: int
    tile_size: tuple[int, int]  # (w, h) of one tile
    missing: tuple[int, ...]  # tiles the UVs use that do not exist

    def to_mosaic(self, st: np.ndarray) -> np.ndarray:
        """st in UDIM space (..., 2) -> st in the mosaic."""
        return np.asarray(st, dtype=np.float64) / np.array([self.columns, self.rows], dtype=np.float64)


def read_mosaic(ref: TextureRef, color_space: str = "auto", data: bool = False, used: tuple[int, ...] = ()) -> Mosaic:
    """Every tile of ``ref.udim_tiles`` decoded (``image_read.read_texture``) into one mosaic
    wide and high enough for the tiles that exist and the tiles the UVs use (``used``)."""
    tiles = [(t, image_read.read_texture(path, ref.origin, color_space, data=data)) for t, path in ref.udim_tiles]
    first = tiles[0][1]
    for t, img in tiles[1:]:
        if (img.width, img.height) != (first.width, first.height) or img.channels != first.channels:
            raise InputError(f"UDIM tile {t} {quote_path(img.path)} of {ref.origin} is {img.width}x{img.height} "
                             f"{img.channels}, tile {tiles[0][0]} is {first.width}x{first.height} {first.channels}; "
                             "give every tile one size and channel layout.")
    columns, rows = udim_layout([t for t, _ in tiles] + list(used))
    w, h, layout = first.width, first.height, first.channels
    pixels = np.empty((rows * h, columns * w, first.pixels.shape[2]), np.float32)
    fb = np.asarray(ref.fallback, dtype=np.float32)
    colour = fb[:1] if layout.startswith("Y") else fb[:3]
    filler = np.concatenate([colour * (1.0 if data else fb[3]), fb[3:]]) if layout.endswith("A") else colour
    pixels[...] = filler  # the fallback, premultiplied like the tiles where there is alpha
    have = {t for t, _ in tiles}
    for t, img in tiles:
        top, left = tile_box(t, rows, (w, h))
        pixels[top : top + h, left : left + w] = img.pixels
    missing = tuple(t for t in sorted(set(used)) if t not in have)  # tiles the UVs use that do not exist
    image = replace(first, path=ref.resolved, pixels=pixels, metadata={**first.metadata, "udim_tiles": len(tiles)})
    return Mosaic(image=image, columns=columns, rows=rows, tile_size=(w, h), missing=missing)


def read_colour(ref, tri_st: np.ndarray) -> tuple[Image, tuple[int, int], tuple[int, int]]:
    """The colour texture: (image, UDIM grid (columns, rows), one tile's (w, h)); a plain
    texture is one tile. ``tri_st``: the mesh's triangles in its UV map (which tiles it uses)."""
    if ref.udim_tiles:
        mosaic = read_mosaic(ref, ref.color_space, used=tiles_used(tri_st))
        if mosaic.missing:
            log.warning("UDIM tiles %s of %s do not exist: they read as the texture's fallback %s",
                        ", ".join(map(str, mosaic.missing)), ref.origin, tuple(round(v, 4) for v in ref.fallback))
        img, grid, tile = mosaic.image, (mosaic.columns, mosaic.rows), mosaic.tile_size
    else:
        img = image_read.read_texture(ref.resolved, ref.origin, ref.color_space)
        grid, tile = (1, 1), (img.width, img.height)
    if ref.weight != 1.0:  # standard_surface's base, open_pbr_surface's base_weight: colour, not alpha
        colour = 1 if img.channels.startswith("Y") else 3
        img.pixels[..., :colour] *= np.float32(ref.weight)
    _scale_bias(img, ref)
    return img, grid, tile


def _scale_bias(img, ref) -> None:
    """A UsdUVTexture's scale and bias on the straight colour (and alpha), in place; the pixels
    stay premultiplied where there is alpha."""
    scale = tuple(getattr(ref, "scale", (1.0,) * 4))
    bias = tuple(getattr(ref, "bias", (0.0,) * 4))
    if scale == (1.0,) * 4 and bias == (0.0,) * 4:
        return
    px = img.pixels
    colour = 1 if img.channels.startswith("Y") else 3
    alpha = img.channels.endswith("A")
    a = px[..., -1:] if alpha else None
    straight = px[..., :colour] / np.where(a > 0, a, 1.0) if alpha else px[..., :colour]
    straight = straight * np.float32(scale[:colour]) + np.float32(bias[:colour])
    if alpha:
        a = np.clip(a * np.float32(scale[3]) + np.float32(bias[3]), 0.0, 1.0)
        px[..., -1:] = a
        straight = straight * a
    px[..., :colour] = straight


def atlas_side(tile: tuple[int, int], ref) -> int:
    """The shared atlas's side for one input: its texture's, or for UDIM one tile's side times
    ceil(sqrt(tiles)), so the atlas holds about as many texels as the tiles."""
    if not ref.udim_tiles:
        return max(tile)
    return int(min(MAX_TEXTURE_SIZE, max(tile) * int(np.ceil(np.sqrt(len(ref.udim_tiles))))))
