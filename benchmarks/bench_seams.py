"""Seam agreement of a warped texture at MIP levels 0-4, measured.

Run by hand (not in CI):  python benchmarks/bench_seams.py [--size 1024] [--filter bicubic] [--padding N]

The differently-cut sphere of tests/helpers/uv_cases.py (six artist islands against an xatlas unwrap);
the source texture is painted from a smooth colour field of the 3D surface point, so both sides
of every seam of the shared map show the same surface. At points along every seam edge (a mesh
edge whose two triangles use different shared-map values) the warped texture's box-filtered MIP
level k is looked up (bilinear) on both sides; the figure is the difference, in 8-bit steps
(1 = 1/255), as 95th percentile and max.

Four rows per level: the input texture's own gutter painted by a 'bleed' painter (its border
colours pushed outwards, as painting tools do) or 'seamless' (the surface continued across its
seams, as a baker would), and usdmorph's gutter by plain dilation or seam-aware (the default).
A bleed-painted input limits every filter wider than one texel near the input's own seams.
"""

from __future__ import annotations

import argparse
import json
import os
import sys

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)
sys.path.insert(0, os.path.join(ROOT, "tests", "helpers"))

import uv_cases  # noqa: E402
from fidelity import bilinear, mip_box, paint, seam_points  # noqa: E402

from usdmorph.uv.shared_map import build_shared_map
from usdmorph.warp.coverage import compute_coverage
from usdmorph.warp.resample import warp_texture
from usdmorph.warp.seams import find_seams


def measure(case, shared, tex, size: int, filt: str, seams: bool) -> list[dict]:
    tri_values = shared.corner_index[case.tris.corners]
    found = find_seams(case.indices[case.tris.corners], tri_values) if seams else None
    cov = compute_coverage(shared.corners()[case.tris.corners], (size, size), seams=found,
                           reach=shared.quality["padding_texels"])
    warped = warp_texture(tex, cov, case.source.corners()[case.tris.corners], filter=filt)
    side_a, side_b = seam_points(shared, case.tris, case.indices)
    rows, level = [], warped
    for k in range(5):
        diff = np.abs(bilinear(level, side_a) - bilinear(level, side_b)).max(axis=1) * 255.0
        rows.append({"mip_level": k, "size": level.shape[0], "p95": round(float(np.percentile(diff, 95)), 3),
                     "max": round(float(diff.max()), 3)})
        level = mip_box(level)
    return rows


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--size", type=int, default=1024)
    ap.add_argument("--filter", default="bicubic")
    ap.add_argument("--padding", type=int, help="texels between charts (default: usdmorph's for the size)")
    args = ap.parse_args()
    case = uv_cases.differently_cut(40, 80)
    shared = build_shared_map(case.source, case.target, case.tris, case.points, case.points, case.indices,
                              size=args.size, padding=args.padding)
    print(json.dumps({"size": args.size, "filter": args.filter, "padding_texels": shared.quality["padding_texels"],
                      "seam_points": len(seam_points(shared, case.tris, case.indices)[0])}), flush=True)
    for painter in ("bleed", "seamless"):
        tex = paint(case.source, case.tris, case.points, case.indices, args.size, seamless=painter == "seamless")
        for gutter, seams in (("dilate", False), ("seams", True)):
            for row in measure(case, shared, tex, args.size, args.filter, seams):
                print(json.dumps({"input_painter": painter, "gutter": gutter, **row}), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
