"""A first run on a fresh farm node against the hundredth, alternated in one run (issue 24).

Run by hand (not in CI):

    python benchmarks/bench_cold.py [--runs 3] [--spot DIR] [--tree OTHER --path EXTRA]

Each case is the whole command (``python -m usdmorph SOURCE TARGET -o OUT --force``) in a fresh
process, timed from start to exit: *cold* with HOME and XDG_CACHE_HOME set to a new empty folder
(as a fresh container, node or user has: no cache of any kind), *warm* with one folder kept
across the runs (warmed once before timing). Cold and warm alternate, run after run, so the
machine's noise hits both alike; the figure is the median of cold / warm per case. The cases:
the two bundled samples and, with ``--spot DIR`` (``benchmarks/spot_case.py DIR`` builds it;
needs ../shared/assets), the 94k-triangle Spot case. ``--tree`` times another source tree
instead (``--path``: extra import path for it, e.g. where its numba is), to measure what a
release with run-time compilation paid.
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
SAMPLES = os.path.join(ROOT, "sample_stages")


def cases(spot: str | None) -> dict[str, list[str]]:
    out = {
        "box_to_sphere": [os.path.join(SAMPLES, "box_to_sphere", n) for n in ("box.usda", "sphere.usda")],
        "blob_to_peanut": [os.path.join(SAMPLES, "blob_to_peanut", n) for n in ("blob.usda", "peanut.usda")],
    }
    if spot:
        out["spot_94k"] = [os.path.join(spot, "spot.usda"), os.path.join(spot, "spot_xatlas.usda")]
    return out


def once(tree: str, extra: str | None, args: list[str], out: str, home: str) -> float:
    env = dict(os.environ, HOME=home, XDG_CACHE_HOME=os.path.join(home, ".cache"))
    env.pop("NUMBA_CACHE_DIR", None)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (tree, extra, os.environ.get("PYTHONPATH")) if p)
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-m", "usdmorph", *args, "-o", out, "--force", "--no-progress", "-q"], env=env, check=True,
                   cwd=tree)
    return time.perf_counter() - t0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--spot", metavar="DIR", help="the Spot case built by benchmarks/spot_case.py DIR")
    ap.add_argument("--tree", default=ROOT, help="the source tree to time (default: this one)")
    ap.add_argument("--path", help="extra import path for --tree")
    args = ap.parse_args()
    import statistics

    work = tempfile.mkdtemp(prefix="usdmorph-cold-")
    warm_home = os.path.join(work, "warm-home")
    os.makedirs(warm_home)
    summary = {}
    try:
        for name, pair in cases(args.spot).items():
            out = os.path.join(work, name, "m.usdc")
            once(args.tree, args.path, pair, out, warm_home)  # the warm home's caches filled
            cold, warm = [], []
            for r in range(args.runs):
                home = tempfile.mkdtemp(prefix="home-", dir=work)
                cold.append(once(args.tree, args.path, pair, out, home))
                shutil.rmtree(home)
                warm.append(once(args.tree, args.path, pair, out, warm_home))
                print(json.dumps({"case": name, "run": r, "cold_s": round(cold[-1], 2), "warm_s": round(warm[-1], 2)}),
                      flush=True)
            summary[name] = {"cold_median_s": round(statistics.median(cold), 2), "warm_median_s": round(statistics.median(warm), 2),
                             "cold / warm (median of ratios)": round(statistics.median(c / w for c, w in zip(cold, warm)), 2)}
    finally:
        shutil.rmtree(work, ignore_errors=True)
    print(json.dumps({"tree": args.tree, "runs": args.runs, "cases": summary}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
