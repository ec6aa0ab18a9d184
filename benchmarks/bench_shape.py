"""The shape's path (issue 17): rotation-aware interpolation against linear blending.

    python benchmarks/bench_shape.py [--long 400] [--side 60] [--frames 48]

A closed bar (tests/helpers/shapes.py), twisted 180 and 270 degrees, bent 120 degrees and turned
rigidly 170 degrees about a tilted axis. Per case and method: the worst frame's volume and area
against the linear interpolation of the ends' values, edge-length deviation against lerped
lengths (mean, p95), inverted faces; and the seconds the whole arap path takes (set-up,
factorisation and every frame), which the linear path does not need (two samples).
"""

from __future__ import annotations

import argparse
import os
import sys
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)
sys.path.insert(0, os.path.join(ROOT, "tests", "helpers"))

from shapes import bar, bend, rotation, twist

from usdmorph.shape.path import arap_samples, path_figures, thin_samples


def worst(fig: dict) -> str:
    r = fig["frames"]
    def far(key):  # the ratio farthest from 1 over the frames (a gain counts as a loss does)
        return max((x[key] for x in r), key=lambda v: abs(v - 1))

    return (f"volume {far('volume_ratio'):.4f}  area {far('area_ratio'):.4f}  "
            f"edge mean {max(x['edge_deviation_mean'] for x in r):.4f} p95 {max(x['edge_deviation_p95'] for x in r):.4f}  "
            f"inverted {max(x['inverted_faces'] for x in r)}")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--long", type=int, default=400)
    ap.add_argument("--side", type=int, default=60)
    ap.add_argument("--frames", type=int, default=48)
    args = ap.parse_args()
    points, tris = bar(n_long=args.long, n_side=args.side)
    print(f"bar: {len(points):,} points, {len(tris):,} triangles, {args.frames} frames")
    cases = {"twist 180": twist(points, 180), "twist 270": twist(points, 270), "bend 120": bend(points, 120),
             "rigid 170": points @ rotation([1, 2, 0.5], 170).T + 3.0}
    for name, target in cases.items():
        t0 = time.perf_counter()
        samples = arap_samples(points, target, tris, 1.0, float(args.frames))
        seconds = time.perf_counter() - t0
        kept = thin_samples(samples, 1e-4 * np.linalg.norm(np.ptp(points, axis=0)))
        linear = [(f, points + (f - 1) / (args.frames - 1) * (target - points)) for f, _ in samples]
        print(f"{name:10s} arap   {worst(path_figures(samples, tris, True))}  {seconds:.2f} s, {len(kept)} samples kept")
        print(f"{'':10s} linear {worst(path_figures(linear, tris, True))}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
