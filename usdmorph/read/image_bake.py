"""A colour that no texture holds, baked into one for the morph: a material's constant colour,
or a primvar (``displayColor`` through a ``UsdPrimvarReader_float3``) of any interpolation,
rasterised over the mesh's own UV map and written as a float EXR into the run's scratch folder.

The morph then reads it like any colour texture (float, so linear: primvar and shader colours
are linear). Texels outside every triangle take the nearest covered texel's colour, so filtering
at the map's borders reads the surface's colour, not black. With ``read/image_read`` the only
modules of ``read/`` that touch OpenImageIO.
"""

from __future__ import annotations

import os

import numpy as np
import OpenImageIO as oiio

from .._kernels import gutter
from ..errors import OutputError, quote_path
from ..mesh import triangulate
from ..raster import rasterize

#: texels a side of a baked primvar (a constant colour needs 4)
BAKE_SIZE = 1024


def bake_constant(colour, folder: str, name: str) -> str:
    """A 4 x 4 float EXR of one linear RGB ``colour`` in ``folder``; returns its path."""
    pixels = np.broadcast_to(np.asarray(colour, dtype=np.float32)[:3], (4, 4, 3))
    return write_float_exr(os.path.join(folder, name), pixels)


def bake_corners(corner_st: np.ndarray, corner_rgb: np.ndarray, face_counts: np.ndarray, folder: str, name: str,
                 size: int = BAKE_SIZE) -> str:
    """``corner_rgb`` (c, 3), one linear colour per face corner, interpolated over each triangle
    of the fan-triangulated faces at its corners' ``corner_st`` (c, 2), into a ``size``² float
    EXR in ``folder`` (gutter: the nearest covered texel's colour); returns its path."""
    tris = triangulate(face_counts).corners
    tri_id, bary, _inside = rasterize(corner_st[tris], size, size, ring=2.0)
    hit = tri_id >= 0
    pixels = np.zeros((size, size, 3), dtype=np.float32)
    if hit.any():
        rgb = np.asarray(corner_rgb, dtype=np.float64)[tris[tri_id[hit]]]  # (k, 3 corners, 3)
        pixels[hit] = np.einsum("kj,kjc->kc", bary[hit].astype(np.float64), rgb).astype(np.float32)
        if not hit.all():
            gutter.dilate(pixels, gutter.nearest_known(hit))
    return write_float_exr(os.path.join(folder, name), pixels)


def write_float_exr(path: str, pixels: np.ndarray) -> str:
    """``pixels`` (h, w, c) as a zip-compressed float EXR at ``path`` (its folder made); returns
    the path."""
    os.makedirs(os.path.dirname(path), exist_ok=True)
    h, w, c = pixels.shape
    out = oiio.ImageOutput.create(path)
    spec = oiio.ImageSpec(w, h, c, "float")
    spec.attribute("compression", "zip")
    if out is None or not out.open(path, spec) or not out.write_image(np.ascontiguousarray(pixels, dtype=np.float32)):
        detail = out.geterror() if out is not None else oiio.geterror()
        raise OutputError(f"cannot write the baked colour {quote_path(path)} in the run's scratch folder: {detail}; "
                          "free some space in the temp folder (TMPDIR).")
    out.close()
    return path
