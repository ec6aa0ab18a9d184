"""usdmorph batch against its peer, a shell loop of `usdmorph morph` (what a farm wrapper does
without the batch), in the same run: the same K rows, serially, on the local pool, and on a Dask
LocalCluster; then the same batch again, when every row is up to date.

Run by hand (not in CI):  python benchmarks/bench_batch.py [--rows 8] [--size 1024]
The machine is shared and noisy (2 cores): read the ratios, not the seconds.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PAIRS = [("box_to_sphere/box.usda", "box_to_sphere/sphere.usda"), ("blob_to_peanut/blob.usda", "blob_to_peanut/peanut.usda")]


def manifest(folder: str, rows: int, size: int) -> str:
    data = []
    for k in range(rows):
        s, t = PAIRS[k % 2]
        data.append({"source": os.path.join(ROOT, "sample_stages", s), "target": os.path.join(ROOT, "sample_stages", t),
                     "output": f"out/row{k:02d}.usdc", "texture_size": size})
    path = os.path.join(folder, "jobs.json")
    with open(path, "w") as f:
        json.dump(data, f)
    return path


def timed(argv: list[str]) -> float:
    t0 = time.perf_counter()
    proc = subprocess.run(argv, capture_output=True, text=True)
    if proc.returncode != 0:
        raise SystemExit(f"{' '.join(argv)} failed: {proc.stderr[-500:]}")
    return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--rows", type=int, default=8)
    ap.add_argument("--size", type=int, default=1024)
    args = ap.parse_args()
    exe = [sys.executable, "-m", "usdmorph"]
    with tempfile.TemporaryDirectory(prefix="bench-batch-") as tmp:
        path = manifest(tmp, args.rows, args.size)
        rows = json.load(open(path))
        results = {}
        # the peer: one morph after another, as a shell loop runs them
        t0 = time.perf_counter()
        for r in rows:
            timed([*exe, r["source"], r["target"], "-o", os.path.join(tmp, r["output"]), "--texture-size",
                   str(args.size), "-q"])
        results["shell loop of usdmorph morph"] = time.perf_counter() - t0
        for label, extra in (("batch --workers 1", ["--workers", "1"]), ("batch --workers 2", ["--workers", "2"]),
                             ("batch --local-cluster 2 (Dask)", ["--local-cluster", "2"])):
            shutil.rmtree(os.path.join(tmp, "out"), ignore_errors=True)
            results[label] = timed([*exe, "batch", path, "-q", *extra])
        results["batch --workers 2, every row up to date"] = timed([*exe, "batch", path, "-q", "--workers", "2"])
        peer = results["shell loop of usdmorph morph"]
        print(f"{args.rows} rows, {args.size}² textures, {os.cpu_count()} cores\n")
        print("| run | seconds | vs the shell loop |\n|---|---|---|")
        for label, seconds in results.items():
            print(f"| {label} | {seconds:.1f} | {seconds / peer:.2f}× |")


if __name__ == "__main__":
    main()
