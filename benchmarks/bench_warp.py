"""Warp fidelity and speed per filter, against peers measured in the same run.

Run by hand (not in CI):  python benchmarks/bench_warp.py [--sizes 512 2048 4096] [--cells 16 64 256] [--repeat 3]
Optional peer: pip install opencv-python-headless  (its cv2.remap is the memory-bound floor).

A bumpy sheet whose shared map is its own map turned 33 degrees (equal resolution: the
Jacobian is a rotation), cut into 2 * cells² triangles; the texture is ``fidelity.sharp_pattern``
(detail every ~20 texels at 2048²) sampled at texel centres, so every output texel has an exact
answer. PSNR is over interior texels (4 texels inside the islands). Peers get the per-texel
lookup map for free (usdmorph makes it in its own raster step, timed separately):
  - OpenImageIO ImageBufAlgo.st_warp with lanczos3 and with its bilinear ("triangle") filter
  - cv2.remap, INTER_LINEAR and INTER_CUBIC, over the same map (when opencv is installed)
The machine is shared and noisy: read the ratios within a row.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)
sys.path.insert(0, os.path.join(ROOT, "tests"))

import uv_cases  # noqa: E402
from fidelity import at_texel_centres, psnr, sharp_pattern  # noqa: E402

from usdmorph.mesh import triangulate  # noqa: E402
from usdmorph.raster import texel_centres, uv_to_pixel  # noqa: E402
from usdmorph.warp import compute_coverage, warp_texture  # noqa: E402


def best(fn, repeat):
    out, t = None, float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        t = min(t, time.perf_counter() - t0)
    return t, out


def bench(size: int, cells: int, repeat: int) -> dict:
    import OpenImageIO as oiio

    _p, counts, _indices, xy = uv_cases.grid(cells, cells)
    tris = triangulate(counts)
    corner_src = xy * 0.9 + 0.05
    a = np.radians(33.0)
    rot = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
    corner_shared = (xy - 0.5) @ rot.T * 0.6 + 0.5
    src = corner_src[tris.corners]
    shared = corner_shared[tris.corners]
    # the shared map is 0.6 of the sheet, the source 0.9: scale the texture so that one output
    # texel spans one input texel (equal resolution)
    in_size = int(round(size * 0.6 / 0.9))
    cycles = 100.0 * in_size / 2048.0
    tex = sharp_pattern(texel_centres(in_size, in_size), cycles).astype(np.float32)

    raster_s, cov = best(lambda: compute_coverage(shared, (size, size)), repeat)
    mask, st_in = at_texel_centres(cov, src)
    exact = sharp_pattern(st_in, cycles)
    row = {"size": size, "triangles": int(len(tris.corners)), "raster_s": round(raster_s, 3)}
    for f in ("bicubic", "lanczos3", "bilinear", "nearest"):
        t, out = best(lambda f=f: warp_texture(tex, cov, src, filter=f), repeat)
        row[f"{f}_s"] = round(t, 3)
        row[f"{f}_db"] = round(psnr(out[mask], exact), 1)
        row[f"{f}_mtexel_s"] = round(size * size / (t + raster_s) / 1e6, 1)

    # the lookup map the peers are given
    tri = np.maximum(cov.tri_id, 0)
    st_map = np.einsum("hwk,hwkc->hwc", cov.bary, src[tri]).astype(np.float32)
    st_buf = oiio.ImageBuf(np.ascontiguousarray(st_map))
    src_buf = oiio.ImageBuf(np.ascontiguousarray(tex))
    roi = oiio.ROI(0, size, 0, size, 0, 1, 0, 3)
    for name, filt in (("oiio_lanczos3", "lanczos3"), ("oiio_bilinear", "triangle")):
        t, out = best(lambda filt=filt: np.asarray(oiio.ImageBufAlgo.st_warp(src_buf, st_buf, filtername=filt, flip_t=True, roi=roi)
                                                    .get_pixels(oiio.FLOAT)).reshape(size, size, -1)[..., :3], repeat)
        row[f"{name}_s"] = round(t, 3)
        row[f"{name}_db"] = round(psnr(out[mask], exact), 1)
    try:
        import cv2
    except ImportError:
        row["cv2"] = "not installed"
    else:
        px = uv_to_pixel(st_map.reshape(-1, 2).astype(np.float64), in_size, in_size).reshape(size, size, 2).astype(np.float32)
        for name, interp in (("cv2_remap_linear", cv2.INTER_LINEAR), ("cv2_remap_cubic", cv2.INTER_CUBIC)):
            t, out = best(lambda interp=interp: cv2.remap(tex, px[..., 0], px[..., 1], interp, borderMode=cv2.BORDER_REFLECT), repeat)
            row[f"{name}_s"] = round(t, 3)
            row[f"{name}_db"] = round(psnr(out[mask], exact), 1)
    ours = row["raster_s"] + row["bicubic_s"]
    row["oiio_lanczos3 / ours (raster + bicubic)"] = round(row["oiio_lanczos3_s"] / ours, 1)
    if "cv2_remap_linear_s" in row:
        row["ours bilinear sample / cv2 remap linear"] = round(row["bilinear_s"] / row["cv2_remap_linear_s"], 2)
    return row


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sizes", type=int, nargs="+", default=[512, 2048, 4096])
    ap.add_argument("--cells", type=int, nargs="+", default=[16, 64, 256], help="2 x cells² triangles")
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    for size in args.sizes:
        for cells in args.cells:
            print(json.dumps(bench(size, cells, args.repeat)), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
