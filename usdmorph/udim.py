"""UDIM tile arithmetic: which tile a UV lies in, the files of a ``<UDIM>`` name, and where
a tile sits in a mosaic image. Pure numpy: the shared-UV code uses it without loading any
image library (decoding tiles is ``read/textures.py``).

Tile 1001 + u + 10 v covers st in [u, u + 1] x [v, v + 1]. A mosaic puts the tiles side by
side, ``columns`` wide and ``rows`` high (as many as the highest tile needs), so a lookup at st
in UDIM space is a lookup at (s / columns, t / rows) in the mosaic, and tile row v counts up
from the bottom of the mosaic (image rows start at the top).
"""

from __future__ import annotations

import numpy as np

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


def tile_uv(tile: int) -> tuple[int, int]:
    """(u, v): the tile's column and row in UDIM space (1001 is (0, 0), 1012 is (1, 1))."""
    return (tile - 1001) % 10, (tile - 1001) // 10


def tile_box(tile: int, rows: int, size: tuple[int, int]) -> tuple[int, int]:
    """(top, left) pixel of ``tile`` in a mosaic of ``rows`` tile rows of ``size`` = (w, h)."""
    u, v = tile_uv(tile)
    return (rows - 1 - v) * size[1], u * size[0]
