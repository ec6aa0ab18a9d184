"""Pictures for people: UV layouts drawn over their textures (numpy only)."""

from __future__ import annotations

import numpy as np

from ..channels import has_alpha
from ..raster import uv_to_pixel
from ..triangles import flipped_mask
from ..warp.gutter import unpremultiply

WIRE = np.array([0.0, 0.0, 0.0], dtype=np.float32)
FLIPPED = np.array([1.0, 0.0, 0.0], dtype=np.float32)


def _resize_nearest(img: np.ndarray, width: int, height: int) -> np.ndarray:
    h, w = img.shape[:2]
    ys = np.minimum((np.arange(height) + 0.5) * h / height, h - 1).astype(int)
    xs = np.minimum((np.arange(width) + 0.5) * w / width, w - 1).astype(int)
    return img[ys][:, xs]


def draw_uv_layout(texture: np.ndarray, tri_st: np.ndarray, size: int = 512, tri_values: np.ndarray | None = None,
                   aspect: float = 1.0) -> np.ndarray:
    """The UV triangles ``tri_st`` (t, 3, 2) drawn as a wireframe over ``texture`` (linear
    float, any size), ``size`` high and ``size`` x ``aspect`` wide (UDIM tiles side by side).
    Triangles turned over inside their island (``tri_values``: the UV value of each corner, see
    ``triangles.count_orientation``) are red."""
    width = max(1, round(size * aspect))
    img = _resize_nearest(np.asarray(texture, dtype=np.float32)[..., :3], width, size).copy()
    flipped = flipped_mask(tri_st, tri_values)
    px = uv_to_pixel(tri_st.reshape(-1, 2), width, size).reshape(-1, 3, 2)
    for mask, colour in ((~flipped, WIRE), (flipped, FLIPPED)):
        edges = np.concatenate([px[mask][:, [0, 1]], px[mask][:, [1, 2]], px[mask][:, [2, 0]]])
        if not len(edges):
            continue
        length = np.ceil(np.linalg.norm(edges[:, 1] - edges[:, 0], axis=1)).astype(int) + 1
        length = np.minimum(length, 4 * max(width, size))
        seg = np.repeat(np.arange(len(edges)), length)
        u = (np.arange(len(seg)) - np.repeat(np.cumsum(length) - length, length)) / np.repeat(np.maximum(length - 1, 1), length)
        pts = edges[seg, 0] + (edges[seg, 1] - edges[seg, 0]) * u[:, None]
        ix, iy = np.round(pts[:, 0]).astype(int), np.round(pts[:, 1]).astype(int)
        ok = (ix >= 0) & (ix < width) & (iy >= 0) & (iy < size)
        img[iy[ok], ix[ok]] = colour
    return img


def side_by_side(images: list[np.ndarray], gap: int = 8) -> np.ndarray:
    """Images of one height in a row, separated by white gaps."""
    h = max(i.shape[0] for i in images)
    parts = []
    for k, img in enumerate(images):
        if k:
            parts.append(np.ones((h, gap, 3), dtype=np.float32))
        pad = np.ones((h, img.shape[1], 3), dtype=np.float32)
        pad[: img.shape[0]] = img[..., :3]
        parts.append(pad)
    return np.concatenate(parts, axis=1)


def display_rgb(pixels: np.ndarray, layout: str, premultiplied: bool = True) -> np.ndarray:
    """(h, w, 3) straight colour for a picture (alpha dropped, grey repeated)."""
    if has_alpha(layout):
        pixels = (unpremultiply(pixels, layout) if premultiplied else pixels)[..., :-1]
    return np.repeat(pixels, 3, axis=2) if pixels.shape[2] == 1 else pixels[..., :3]


def heat(values: np.ndarray, tolerance: float) -> np.ndarray:
    """(..., 3) linear colours of distances: black at 0, blue up to ``tolerance``, then yellow at
    twice it, red from five times on."""
    x = np.asarray(values, dtype=np.float64) / max(float(tolerance), 1e-300)
    stops = np.array([0.0, 1.0, 2.0, 5.0])
    colours = np.array([[0.0, 0.0, 0.0], [0.05, 0.15, 0.6], [0.9, 0.8, 0.05], [0.85, 0.05, 0.02]])
    out = np.stack([np.interp(x, stops, colours[:, k]) for k in range(3)], axis=-1)
    return out.astype(np.float32)


def heat_over_uv(tri_st: np.ndarray, tri_points: np.ndarray, distance_of, tolerance: float, size: int = 512,
                 aspect: float = 1.0) -> np.ndarray:
    """A UV map (``tri_st`` (t, 3, 2)) filled with a distance at every texel: the surface point
    there (``tri_points`` (t, 3, 3)) handed to ``distance_of`` ((m, 3) -> (m,)), coloured by
    ``heat``; grey where no triangle is, the wireframe over it."""
    from ..raster import rasterize

    width = max(1, round(size * aspect))
    tri_id, bary, inside = rasterize(tri_st, width, size, ring=0.0)
    img = np.full((size, width, 3), 0.5, dtype=np.float32)
    ys, xs = np.nonzero(inside)
    if len(ys):
        t = tri_id[ys, xs]
        points = np.einsum("mk,mkd->md", bary[ys, xs].astype(np.float64), tri_points[t])
        img[ys, xs] = heat(distance_of(points), tolerance)
    return draw_uv_layout(img, tri_st, size, None, aspect)
