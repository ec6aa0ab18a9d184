"""What a whole asset of another shape costs, against the same asset morphed onto itself (issue 25's
goal: at most 3x), alternated in one run so the machine's noise hits both alike.

Run by hand (needs ../shared/assets):

    python benchmarks/bench_whole_asset.py [--runs 3] [--pair ambulance:sedan]

Each case is ``usdmorph.morph`` in this process (the reader and verifier children included),
timed from call to return: the *pair* (the source's five meshes onto the target's, a surface
correspondence mesh by mesh) and the *self* morph (the source onto itself: one topology, index
correspondence; both sides are still baked). The pair runs with ``accept_poor_match`` (the
sedan -> formula pair is refused as too loose a fit; ambulance -> sedan passes since 0.8): what
is timed is the work a successful run does. Printed: the median of each, their ratio, and the
steps' times of the last run of each.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CARS = os.path.join(ROOT, "..", "shared", "assets", "usdwg_mini_car_kit", "assets", "vehicles")


def _car(name: str) -> str:
    return os.path.join(CARS, name, "asset", f"{name}FullAsset.usda")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--pair", default="ambulance:sedan", help="SOURCE:TARGET vehicles of the kit")
    args = ap.parse_args()
    import usdmorph
    source, target = args.pair.split(":")
    times: dict[str, list[float]] = {"pair": [], "self": []}
    steps = {}
    with tempfile.TemporaryDirectory() as tmp:
        for run in range(args.runs):
            for case, (a, b) in (("pair", (source, target)), ("self", (source, source))):
                t0 = time.perf_counter()
                r = usdmorph.morph(_car(a), _car(b), os.path.join(tmp, f"{case}_{run}.usdc"), force=True,
                                   accept_poor_match=True)
                times[case].append(time.perf_counter() - t0)
                steps[case] = r.report["timings_s"]
    med = {k: statistics.median(v) for k, v in times.items()}
    print(json.dumps({"pair": args.pair, "runs": args.runs, "median_s": {k: round(v, 2) for k, v in med.items()},
                      "ratio_pair_to_self": round(med["pair"] / med["self"], 2), "goal": 3.0, "steps_s": steps}, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
