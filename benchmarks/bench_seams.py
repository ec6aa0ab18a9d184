"""Seam agreement of a warped texture at MIP levels 0-4, measured.

Run by hand (not in CI):  python benchmarks/bench_seams.py [--size 1024] [--filter bicubic] [--padding N]

The differently-cut sphere of tests/uv_cases.py (six artist islands against an xatlas unwrap);
the source texture is painted from a smooth colour field of the 3D surface point, so both sides
of every seam of the shared map show the same surface. At points along every seam edge (a mesh
edge whose two triangles use different shared-map values) the warped texture's box-filtered MIP
level k is looked up (bilinear) on both sides; the figure is the difference, in 8-bit steps
(1 = 1/255), as 95th percentile and max.
"""

from __future__ import annotations

import argparse
import json
import os
import sys

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)
sys.path.insert(0, os.path.join(ROOT, "tests"))

import uv_cases  # noqa: E402
from fidelity import bilinear  # noqa: E402

from usdmorph.shared_map import build_shared_map  # noqa: E402
from usdmorph.warp import compute_coverage, dilate_gutter, warp_texture  # noqa: E402


def mip_box(img: np.ndarray) -> np.ndarray:
    """The next MIP level: 2x2 box average (what maketx --tiled writes, for even sizes)."""
    h, w = img.shape[0] // 2 * 2, img.shape[1] // 2 * 2
    return img[:h, :w].reshape(h // 2, 2, w // 2, 2, -1).mean(axis=(1, 3))


def surface_colour(p: np.ndarray) -> np.ndarray:
    """A smooth colour field of points on the unit sphere (..., 3) -> (..., 3) in [0.1, 0.9]."""
    return 0.5 + 0.4 * np.stack([np.sin(3 * p[..., 0] + 1), np.cos(2 * p[..., 1] - p[..., 2]), np.sin(2.5 * p[..., 2])], -1)


def paint(uv, tris, points, indices, size: int) -> np.ndarray:
    """The texture of a UV map showing ``surface_colour``: islands painted, and 4 texels around
    them with the colour of their nearest border point (as painters bleed past the seams), the
    rest of the gutter dilated."""
    tri_st = uv.corners()[tris.corners]
    cov = compute_coverage(tri_st, (size, size), ring=4)
    img = np.zeros((size, size, 3), np.float32)
    hit = cov.tri_id >= 0
    k = cov.tri_id[hit]
    p = np.einsum("nj,njc->nc", cov.bary[hit].astype(np.float64), points[indices[tris.corners]][k])
    img[hit] = surface_colour(p / np.linalg.norm(p, axis=1, keepdims=True))
    dilate_gutter(img, hit)
    return img


def seam_points(shared, tris, indices, samples=(0.25, 0.5, 0.75)):
    """(n, 2) st on one side and (n, 2) on the other of every seam edge, at ``samples``."""
    corner_val = shared.corner_index[tris.corners]  # (t, 3)
    corner_pt = indices[tris.corners]
    rows = []
    for a, b in ((0, 1), (1, 2), (2, 0)):
        pa, pb = corner_pt[:, a], corner_pt[:, b]
        flip = pa > pb
        key = np.where(flip, pb, pa) * (indices.max() + 1) + np.where(flip, pa, pb)
        va, vb = np.where(flip, corner_val[:, b], corner_val[:, a]), np.where(flip, corner_val[:, a], corner_val[:, b])
        rows.append(np.stack([key, va, vb], axis=1))
    e = np.concatenate(rows)
    order = np.argsort(e[:, 0], kind="stable")
    e = e[order]
    same = e[1:, 0] == e[:-1, 0]
    first, second = e[:-1][same], e[1:][same]
    seam = (first[:, 1] != second[:, 1]) | (first[:, 2] != second[:, 2])
    first, second = first[seam], second[seam]
    v = shared.values
    side_a, side_b = [], []
    for s in samples:
        side_a.append((1 - s) * v[first[:, 1]] + s * v[first[:, 2]])
        side_b.append((1 - s) * v[second[:, 1]] + s * v[second[:, 2]])
    return np.concatenate(side_a), np.concatenate(side_b)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--size", type=int, default=1024)
    ap.add_argument("--filter", default="bicubic")
    ap.add_argument("--padding", type=int, help="texels between charts (default: usdmorph's for the size)")
    args = ap.parse_args()
    case = uv_cases.differently_cut(40, 80)
    tex = paint(case.source, case.tris, case.points, case.indices, args.size)
    shared = build_shared_map(case.source, case.target, case.tris, case.points, case.points, case.indices,
                              size=args.size, padding=args.padding)
    cov = compute_coverage(shared.corners()[case.tris.corners], (args.size, args.size))
    warped = warp_texture(tex, cov, case.source.corners()[case.tris.corners], filter=args.filter)
    side_a, side_b = seam_points(shared, case.tris, case.indices)
    level = warped
    for k in range(5):
        diff = np.abs(bilinear(level, side_a) - bilinear(level, side_b)).max(axis=1) * 255.0
        print(json.dumps({"mip_level": k, "size": level.shape[0], "seam_points": int(len(diff)),
                          "p95_8bit_steps": round(float(np.percentile(diff, 95)), 3),
                          "max_8bit_steps": round(float(diff.max()), 3),
                          "padding_texels": shared.quality.get("padding_texels")}), flush=True)
        level = mip_box(level)
    return 0


if __name__ == "__main__":
    sys.exit(main())
