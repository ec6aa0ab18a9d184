"""The shared-map corpus: rotate (the thesis) against arap, case by case, in the same run.

Run by hand (not in CI):  python benchmarks/bench_uv.py [--cases opposite twisted ...] [--size 1024]

For each case (tests/helpers/uv_cases.py) and method: flipped and degenerate triangles, boundary
crossings, overlap (share of covered texels covered twice, at --size), the worse of the two
95th-percentile angle and area distortions against the input maps, texel density retained,
space used, and the time to build the map (best of --repeat) and to measure it. Prints one
JSON line per row and a Markdown table at the end. The machine is shared: compare the two
methods' times within a row, not across runs.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)
sys.path.insert(0, os.path.join(ROOT, "tests", "helpers"))

import uv_cases  # noqa: E402

from usdmorph.triangles import weld
from usdmorph.uv import shared_map


def measure(case, method: str, size: int, repeat: int) -> dict:
    source, target = weld(case.source, case.indices), weld(case.target, case.indices)
    build = shared_map.build_shared_uv if method == "rotate" else None
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        if build is not None:
            shared, facts = build(source, target, case.tris), {}
        else:
            shared, facts = shared_map.build_arap(source, target, case.tris, case.points, case.points, case.indices,
                                                  0.5, size)
        best = min(best, time.perf_counter() - t0)
    t0 = time.perf_counter()
    q = shared_map.assess(shared, source, target, case.tris, case.points, case.indices, size,
                          ((size, size), (size, size)), facts)
    assess_s = time.perf_counter() - t0
    worse = {kind: max(q["inputs"][r]["distortion"][kind]["p95"] for r in ("source", "target")) for kind in ("angle", "area")}
    return {
        "case": case.name, "method": method, "triangles": int(len(case.tris.corners)), "charts": q["charts"],
        "flipped": q["flipped_triangles"], "degenerate": q["degenerate_triangles"],
        "crossings": q["boundary_crossings"], "overlap": q["overlap"],
        "input_flipped": [q["inputs"][r]["flipped_triangles"] for r in ("source", "target")],
        "input_overlap": [q["inputs"][r]["overlap"] for r in ("source", "target")],
        "angle_p95": round(worse["angle"], 3), "area_p95": round(worse["area"], 3),
        "density": [q["inputs"][r]["texel_density_retained"]["mean"] for r in ("source", "target")],
        "space_used": q["space_used"], "map_s": round(best, 3), "report_s": round(assess_s, 3),
        "repaired": q.get("repaired_charts", {}).get("count", 0),
    }


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--cases", nargs="+", default=list(uv_cases.CORPUS), choices=list(uv_cases.CORPUS))
    ap.add_argument("--size", type=int, default=1024)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    rows = []
    for name in args.cases:
        case = uv_cases.CORPUS[name]()
        for method in ("rotate", "arap"):
            measure(case, method, args.size, 1)  # compile and warm the caches
            row = measure(case, method, args.size, args.repeat)
            rows.append(row)
            print(json.dumps(row), flush=True)
    print("\n| case | method | flipped | overlap | angle p95 | area p95 | density kept (src/tgt) | map s |")
    print("|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['case']} ({r['triangles']:,} tris) | {r['method']} | {r['flipped']} | {100 * r['overlap']:.2f} % | "
              f"{r['angle_p95']:.3f} | {r['area_p95']:.3f} | {r['density'][0]:.2f} / {r['density'][1]:.2f} | {r['map_s']:.2f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
