"""The last frame against the target (issue 26), on the published pairs, with 0.7's fit as the
peer in the same run.

Pairs: the Open Chess Set's King into its Queen, the Teapot asset's Utah variant into its Fancy
one, Spot into Blub with the six landmarks of ``tools/spot_blub.py`` (../shared/assets; skipped
when absent). Each is read as the CLI reads it, then matched twice: by today's correspondence
(the proxy's fit, then the dense bend and the pull of ``correspond/reach.py``) and by 0.7's (the
proxy's fit annealed to its softest, then each vertex projected; no regions). Measured on each end surface
(the source's triangles at their end points) against the target's triangles, as shares of the
target's diagonal, with 20,000 area-weighted samples each way:

- ``end_to_target`` and ``target_to_end``: p99 and max of the distances (the issue's goals: p99 at
  most 0.2 %, max at most 1 %);
- ``against_area``: the share of the end surface's area facing against every target triangle
  within 0.2 % of the diagonal of the target's point under it (goal: at most 0.5 %);
- ``seconds``: the correspondence's time (the goal for King -> Queen: at most 5 s).

Run by hand:  python benchmarks/bench_end.py [--pairs kq,uf,sb] [--out DIR]
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
ASSETS = os.path.abspath(os.path.join(ROOT, "..", "shared", "assets"))
sys.path.insert(0, ROOT)
sys.path.insert(0, os.path.join(ROOT, "tools"))

from usdmorph.correspond import fit, match, reach  # noqa: E402
from usdmorph.correspond.surface import Surface  # noqa: E402
from usdmorph.mesh import triangulate  # noqa: E402
from usdmorph.read.usd_mesh import read_inputs  # noqa: E402

#: 0.7's proxy annealing, the peer's
STIFFNESS_0_7 = (50.0, 20.0, 8.0, 3.0, 1.5, 0.8, 0.4, 0.2)


def _spot_blub(folder: str):
    from spot_blub import features
    from try_assets import read_obj, write_layer

    layers, picks = {}, {}
    for name, facing in (("spot", -1.0), ("blub", 1.0)):
        v, f, vt, ft = read_obj(os.path.join(ASSETS, name, f"{name}_triangulated.obj"))
        layers[name] = write_layer(os.path.join(folder, f"{name}.usda"), v, np.full(len(f), 3), f.reshape(-1), vt,
                                   ft.reshape(-1), texture=os.path.join(ASSETS, name, f"{name}_texture.png"))
        picks[name] = features(v, facing)
    pairs = os.path.join(folder, "pairs.json")
    with open(pairs, "w") as fh:
        json.dump({"landmarks": [{"name": k, "source": {"vertex": picks["spot"][k]}, "target": {"vertex": picks["blub"][k]}}
                                 for k in picks["spot"]]}, fh)
    return layers["spot"], layers["blub"], (), (), pairs


def _pairs(folder: str) -> dict:
    chess = os.path.join(ASSETS, "usdwg_openchessset")
    teapot = os.path.join(ASSETS, "usdwg_teapot_asset", "Teapot.usd")
    return {
        "kq": ("King -> Queen", lambda: (os.path.join(chess, "King", "King.usd"), os.path.join(chess, "Queen", "Queen.usd"),
                                         (), (), None)),
        "uf": ("Utah -> Fancy", lambda: (teapot, teapot, (("modelVariant", "Utah"),), (("modelVariant", "Fancy"),), None)),
        "sb": ("Spot -> Blub, 6 landmarks", lambda: _spot_blub(folder)),
    }


def _both_ways(end: Surface, target: Surface) -> dict:
    out = {}
    for name, a, b in (("end_to_target", end, target), ("target_to_end", target, end)):
        pts, _w = a.samples(20000, seed=11)
        d = b.closest(pts).distance / target.diagonal
        out[name] = {"p99": round(float(np.percentile(d, 99)), 5), "max": round(float(d.max()), 5)}
    return out


def _one(src, tgt, landmarks, peer: bool) -> dict:
    tris = triangulate(src.face_counts).corners
    saved = (match.DENSE, fit.STIFFNESS)
    if peer:
        match.DENSE, fit.STIFFNESS = False, STIFFNESS_0_7
    try:
        started = time.perf_counter()
        wrapped, m = match.surface_match(src, tgt, tris, landmarks, poor="warn", regions="off" if peer else "auto")
        seconds = time.perf_counter() - started
    finally:
        match.DENSE, fit.STIFFNESS = saved
    vt = src.face_indices[tris]
    end = Surface(m.end, vt)
    against = reach.against_target(end, m.surface)
    return {"seconds": round(seconds, 2), **_both_ways(end, m.surface),
            "against_area": round(float(end.areas @ against / max(end.area, 1e-300)), 5),
            "landmark_residual_max": max((lm["residual"] for lm in m.figures.get("landmarks", ())), default=None)}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--pairs", default="kq,uf,sb")
    ap.add_argument("--out", default=None, help="where Spot's and Blub's layers are written (default: a temporary folder)")
    a = ap.parse_args()
    if not os.path.isdir(ASSETS):
        print(f"no {ASSETS}: nothing to measure", file=sys.stderr)
        return 1
    folder = a.out or tempfile.mkdtemp(prefix="bench_end_")
    os.makedirs(folder, exist_ok=True)
    table = _pairs(folder)
    for key in a.pairs.split(","):
        name, make = table[key]
        source, target, sv, tv, landmarks = make()
        scratch = tempfile.mkdtemp(prefix="bench_end_scratch_")
        src, tgt, _notes = read_inputs(source, target, None, None, None, "st", None, None, None, None, scratch, sv, tv)
        row = {"pair": name, "source_points": len(src.points), "target_points": len(tgt.points)}
        row["usdmorph"] = _one(src, tgt, landmarks, peer=False)
        row["peer_0_7_fit"] = _one(src, tgt, landmarks, peer=True)
        print(json.dumps(row), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
