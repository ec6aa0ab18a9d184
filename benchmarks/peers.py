"""The ways a user would warp a texture between two UV maps without usdmorph, for the benchmarks.

Each takes the input texture (h, w, c) float32 (rows from the top) and the triangles in input
and output pixel coordinates (texel centres on integers, usdmorph's convention), and returns the
output image (size, size, c). They are written from the published descriptions of each method,
not copied: the per-triangle OpenCV recipe (bounding rectangles, getAffineTransform, warpAffine,
a filled-polygon mask, a blend into the output) as it is taught in tutorials, the same recipe
written carefully, and scikit-image's PiecewiseAffineTransform with its warp.
"""

from __future__ import annotations

import numpy as np


def opencv_recipe(tex: np.ndarray, src_px: np.ndarray, dst_px: np.ndarray, size: int, careful: bool = False) -> np.ndarray:
    """The widely copied per-triangle recipe: for each triangle, crop the source's bounding
    rectangle, warpAffine it onto the destination's rectangle, and blend it in through a mask
    drawn by fillConvexPoly at whole-pixel corners. ``careful``: crops padded by the filter's
    reach, masks drawn at 1/16-pixel precision (fillConvexPoly's ``shift``), so triangles meet
    without cracks or double-covered edges."""
    import cv2

    out = np.zeros((size, size, tex.shape[2]), np.float32)
    th, tw = tex.shape[:2]
    pad = 2 if careful else 0
    shift = 4 if careful else 0
    for s_tri, d_tri in zip(src_px.astype(np.float32), dst_px.astype(np.float32)):
        sx, sy, sw, sh = cv2.boundingRect(s_tri)
        dx, dy, dw, dh = cv2.boundingRect(d_tri)
        sx0, sy0 = max(sx - pad, 0), max(sy - pad, 0)
        sx1, sy1 = min(sx + sw + pad, tw), min(sy + sh + pad, th)
        dx0, dy0 = max(dx, 0), max(dy, 0)
        dx1, dy1 = min(dx + dw, size), min(dy + dh, size)
        if sx1 <= sx0 or sy1 <= sy0 or dx1 <= dx0 or dy1 <= dy0:
            continue
        crop = tex[sy0:sy1, sx0:sx1]
        m = cv2.getAffineTransform((s_tri - [sx0, sy0]).astype(np.float32), (d_tri - [dx0, dy0]).astype(np.float32))
        patch = cv2.warpAffine(crop, m, (dx1 - dx0, dy1 - dy0), flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_REFLECT_101)
        if patch.ndim == 2:
            patch = patch[..., None]
        mask = np.zeros((dy1 - dy0, dx1 - dx0), np.float32)
        corners = (d_tri - [dx0, dy0]) * float(1 << shift)
        cv2.fillConvexPoly(mask, np.round(corners).astype(np.int32), 1.0, cv2.LINE_AA if not careful else cv2.LINE_8, shift)
        region = out[dy0:dy1, dx0:dx1]
        region *= 1.0 - mask[..., None]
        region += patch * mask[..., None]
    return out


def skimage_piecewise(tex: np.ndarray, src_points_px: np.ndarray, dst_points_px: np.ndarray, size: int) -> np.ndarray:
    """scikit-image: PiecewiseAffineTransform fitted from output to input control points (it
    triangulates them itself, by Delaunay), then ``warp`` with bilinear interpolation."""
    from skimage.transform import PiecewiseAffineTransform, warp

    # (x, y) = (col, row): from output to input
    if hasattr(PiecewiseAffineTransform, "from_estimate"):  # scikit-image 0.26 and later
        tform = PiecewiseAffineTransform.from_estimate(dst_points_px, src_points_px)
    else:
        tform = PiecewiseAffineTransform()
        tform.estimate(dst_points_px, src_points_px)
    return warp(tex, tform, output_shape=(size, size), order=1, mode="reflect", preserve_range=True).astype(np.float32)
