"""UDIM textures: tiles 1001-1100 read into one mosaic image, missing tiles as the fallback.

Tile 1001 + u + 10 v covers st in [u, u + 1] x [v, v + 1]. The mosaic puts the tiles side by
side, ``columns`` wide and ``rows`` high (as many as the highest tile needs), so a lookup at st
in UDIM space is a lookup at (s / columns, t / rows) in the mosaic. Every tile must have one
size. A tile that does not exist is filled with the UsdUVTexture's ``fallback``, used as
authored (no colour decoding), as the spec says for textures that cannot be read.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from . import image_io
from .errors import InputError, quote_path
from .model import Image, TextureRef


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


TILE_TOKEN = "<UDIM>"


def udim_layout(tiles) -> tuple[int, int]:
    """(columns, rows) of the mosaic that holds ``tiles`` (10 a row, up to the highest)."""
    tiles = list(tiles) or [1001]
    return max((t - 1001) % 10 for t in tiles) + 1, max((t - 1001) // 10 for t in tiles) + 1


def tile_files(name: str, tiles) -> list[str]:
    """The files of a ``<UDIM>`` name for ``tiles``; ``[name]`` when it names one file."""
    if TILE_TOKEN not in name or not tiles:
        return [name]
    return [name.replace(TILE_TOKEN, str(t)) for t in tiles]


def tiles_used(tri_st: np.ndarray) -> tuple[int, ...]:
    """The UDIM tiles (1001-1100) the triangles (t, 3, 2) lie in, by their centroids."""
    c = np.asarray(tri_st, dtype=np.float64).mean(axis=1)
    c = c[np.all(np.isfinite(c), axis=1)]
    u = np.clip(np.floor(c[:, 0]), 0, 9).astype(int)
    v = np.clip(np.floor(c[:, 1]), 0, 9).astype(int)
    return tuple(sorted(set((1001 + u + 10 * v).tolist())))


def read_mosaic(ref: TextureRef, color_space: str = "auto", data: bool = False, used: tuple[int, ...] = ()) -> Mosaic:
    """Every tile of ``ref.udim_tiles`` decoded (``image_io.read_texture``) into one mosaic
    wide and high enough for the tiles that exist and the tiles the UVs use (``used``)."""
    tiles = [(t, image_io.read_texture(path, ref.origin, color_space, data=data)) for t, path in ref.udim_tiles]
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
        u, v = (t - 1001) % 10, (t - 1001) // 10
        top = (rows - 1 - v) * h  # tile row v counts up from the bottom of the mosaic
        pixels[top : top + h, u * w : (u + 1) * w] = img.pixels
    missing = tuple(t for t in sorted(set(used)) if t not in have)  # tiles the UVs use that do not exist
    image = replace(first, path=ref.resolved, pixels=pixels, metadata={**first.metadata, "udim_tiles": len(tiles)})
    return Mosaic(image=image, columns=columns, rows=rows, tile_size=(w, h), missing=missing)
