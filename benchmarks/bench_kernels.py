"""The compiled kernels against another build of them, alternated in one run (issue 24: no
kernel slower than the numba kernels it replaced, warm).

Run by hand (not in CI):

    git worktree add /tmp/numba-kernels faabd35            # the last commit with numba's kernels
    pip install --target /tmp/numba-pkgs numba             # numba for that tree only
    python benchmarks/bench_kernels.py --against /tmp/numba-kernels --against-path /tmp/numba-pkgs

Each workload runs through the kernels' Python faces (``raster.rasterize``, ``coverage_count``,
``warp_texture`` bilinear / bicubic, ``to_half_planes``, ``gutter.nearest_known``,
``build_shared_map``), first once untimed (numba's kernels are then compiled or loaded: warm),
then ``--repeat`` times; the two trees take turns, process by process, ``--rounds`` times, so the
machine's noise hits both alike. Prints one JSON line per tree and round, then the medians and
the ratio (this tree / the other: below 1 is faster).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

WORK = r'''
import json, time
import numpy as np
from usdmorph.mesh import triangulate
from usdmorph.model import UVSet
from usdmorph.raster import rasterize, coverage_count
from usdmorph.warp.coverage import compute_coverage
from usdmorph.warp.resample import warp_texture
from usdmorph.warp.gutter import nearest_known
from usdmorph.write.half import to_half_planes
from usdmorph.uv.shared_map import build_shared_map

rng = np.random.default_rng(0)
n = 320
xy = np.stack(np.meshgrid(np.linspace(0.02, 0.98, n), np.linspace(0.02, 0.98, n)), -1).reshape(-1, 2)
quads = np.array([[i * n + j, i * n + j + 1, (i + 1) * n + j + 1, (i + 1) * n + j] for i in range(n - 1) for j in range(n - 1)])
counts = np.full(len(quads), 4)
indices = quads.reshape(-1)
tris = triangulate(counts)
a = np.radians(33.0)
rot = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
shared = ((xy - 0.5) @ rot.T * 0.9 + 0.5)[indices][tris.corners]
src = (xy * 0.9 + 0.05)[indices][tris.corners]
tex = rng.random((size, size, 3), dtype=np.float32)
points3 = np.column_stack([xy, 0.1 * np.sin(6 * xy[:, 0])])
uv_a = UVSet("st", xy.copy(), indices.copy(), "faceVarying")
uv_b = UVSet("st", (xy - 0.5) @ rot.T * 0.8 + 0.5, indices.copy(), "faceVarying")
cov = compute_coverage(shared, (size, size))
img = rng.random((size, size, 3), dtype=np.float32) * 2.0
known = rng.random((size, size)) < 0.3
cases = {
    "rasterize": lambda: rasterize(shared, size, size),
    "coverage_count": lambda: coverage_count(shared, size, size),
    "warp_bilinear": lambda: warp_texture(tex, cov, src, filter="bilinear"),
    "warp_bicubic": lambda: warp_texture(tex, cov, src, filter="bicubic"),
    "to_half_planes": lambda: to_half_planes(img, clamp=True),
    "nearest_known": lambda: nearest_known(known),
    "shared_map": lambda: build_shared_map(uv_a, uv_b, tris, points3, points3, indices, method="arap", blend=0.5,
                                           size=size, padding=None, input_sizes=((size, size), (size, size)), tiles=0),
}
out = {}
for name, fn in cases.items():
    fn()  # warm
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter(); fn(); times.append(time.perf_counter() - t0)
    out[name] = float(np.median(times))
print(json.dumps(out))
'''


def run(tree: str, extra_path: str | None, size: int, repeat: int) -> dict:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (tree, extra_path, env.get("PYTHONPATH")) if p)
    code = f"size, repeat = {size}, {repeat}\n" + WORK
    done = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, cwd=tree)
    if done.returncode:
        raise SystemExit(done.stderr[-3000:])
    return json.loads(done.stdout.strip().splitlines()[-1])


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--against", required=True, metavar="TREE", help="the other source tree (its usdmorph/ is imported)")
    ap.add_argument("--against-path", metavar="DIR", help="extra import path for that tree (e.g. where its numba is)")
    ap.add_argument("--size", type=int, default=4096)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--rounds", type=int, default=3)
    args = ap.parse_args()
    rows = {"this": [], "other": []}
    for r in range(args.rounds):
        for who, tree, extra in (("this", ROOT, None), ("other", args.against, args.against_path)):
            t0 = time.perf_counter()
            row = run(tree, extra, args.size, args.repeat)
            rows[who].append(row)
            print(json.dumps({"round": r, "tree": who, "wall_s": round(time.perf_counter() - t0, 1), **row}), flush=True)
    import numpy as np

    summary = {}
    for name in rows["this"][0]:
        mine = float(np.median([row[name] for row in rows["this"]]))
        theirs = float(np.median([row[name] for row in rows["other"]]))
        summary[name] = {"this_s": round(mine, 4), "other_s": round(theirs, 4), "ratio": round(mine / theirs, 2)}
    print(json.dumps({"size": args.size, "medians": summary}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
