"""Issue 16's goal: the whole ``usdmorph`` command against the OpenCV per-triangle recipe's two
warps alone, on the Spot case (``benchmarks/spot_case.py``: 93,696 triangles, 2048² PNGs),
alternated in one run so the machine's noise hits both alike.

Run by hand (needs ../shared/assets and the bench extra: ``pip install -e ".[bench]"``):

    python benchmarks/bench_run.py [--case DIR] [--runs 5]

usdmorph's side is the command as a user runs it (a fresh process: start-up, reading in a
child, the shared map, the warps, writing five EXRs and the stage, verifying them in another
process). The peer's side is only what the recipe does given everything else for free: both
textures decoded and the shared map made (read from usdmorph's output), then each texture
warped into it triangle by triangle (``peers.opencv_recipe``, careful variant) in this process.
Printed: one JSON object, medians and the median of the per-run ratios, with usdmorph's step
timings from its report.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)
sys.path.insert(0, os.path.join(ROOT, "benchmarks"))

from peers import opencv_recipe  # noqa: E402

from usdmorph.mesh import triangulate  # noqa: E402
from usdmorph.raster import uv_to_pixel  # noqa: E402
from usdmorph.read import image_read  # noqa: E402


def _stage_uvs(path: str):
    """(face counts, st per face-vertex corner) of the first mesh of a stage."""
    from pxr import Usd, UsdGeom

    stage = Usd.Stage.Open(path)
    mesh = next(p for p in stage.Traverse() if p.GetTypeName() == "Mesh")
    counts = np.asarray(UsdGeom.Mesh(mesh).GetFaceVertexCountsAttr().Get())
    st = np.asarray(UsdGeom.PrimvarsAPI(mesh).GetPrimvar("st").ComputeFlattened(), dtype=np.float64)
    return counts, st


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--case", default=os.path.join(ROOT, "out", "spot_case"),
                    help="the folder spot_case.py wrote (built there when missing)")
    ap.add_argument("--runs", type=int, default=5)
    args = ap.parse_args()
    source, target = os.path.join(args.case, "spot.usda"), os.path.join(args.case, "spot_xatlas.usda")
    if not os.path.isfile(target):
        subprocess.run([sys.executable, os.path.join(ROOT, "benchmarks", "spot_case.py"), args.case], check=True)
    work = tempfile.mkdtemp(prefix="bench-run-")
    out, report = os.path.join(work, "m.usdc"), os.path.join(work, "r.json")
    command = [sys.executable, "-m", "usdmorph", source, target, "-o", out, "--force", "--report", report, "-q"]
    subprocess.run(command, check=True)  # once to warm the disk cache

    counts, shared = _stage_uvs(out)
    tris = triangulate(counts)
    decoded = {}
    for role, layer, texture in (("source", source, "spot_2k.png"), ("target", target, "spot_xatlas.png")):
        _c, st = _stage_uvs(layer)
        decoded[role] = (image_read.read_texture(os.path.join(args.case, texture)).pixels, st)
    size = 2048

    def peer(careful: bool):
        for tex, st in decoded.values():
            th, tw = tex.shape[:2]
            src_px = uv_to_pixel(st[tris.corners].reshape(-1, 2), tw, th).reshape(-1, 3, 2)
            dst_px = uv_to_pixel(shared[tris.corners].reshape(-1, 2), size, size).reshape(-1, 3, 2)
            opencv_recipe(tex, src_px, dst_px, size, careful=careful)

    times = {"usdmorph": [], "recipe": [], "recipe_careful": []}
    steps = []
    for _ in range(args.runs):
        t0 = time.perf_counter()
        subprocess.run(command, check=True)
        times["usdmorph"].append(time.perf_counter() - t0)
        with open(report) as f:
            steps.append(json.load(f)["timings_s"])
        for name, careful in (("recipe", False), ("recipe_careful", True)):
            t0 = time.perf_counter()
            peer(careful)
            times[name].append(time.perf_counter() - t0)
    t = {k: np.array(v) for k, v in times.items()}
    print(json.dumps({
        "case": "Spot 93,696 triangles, 2048² PNGs (benchmarks/spot_case.py)",
        "runs": args.runs,
        "usdmorph_whole_command_median_s": round(float(np.median(t["usdmorph"])), 2),
        "opencv_recipe_two_warps_median_s": round(float(np.median(t["recipe"])), 2),
        "opencv_careful_recipe_two_warps_median_s": round(float(np.median(t["recipe_careful"])), 2),
        # the goal: 1.5 or more against the recipe
        "recipe / usdmorph (median of ratios)": round(float(np.median(t["recipe"] / t["usdmorph"])), 2),
        "careful recipe / usdmorph (median of ratios)": round(float(np.median(t["recipe_careful"] / t["usdmorph"])), 2),
        "usdmorph_steps_median_s": {k: round(float(np.median([s[k] for s in steps])), 2) for k in steps[0]},
        "runs_s": {k: [round(x, 2) for x in v] for k, v in times.items()},
    }, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
