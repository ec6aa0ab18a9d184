"""The surface correspondence: speed and accuracy on pairs with an exact truth.

Pairs (``tests/helpers/pairs.py``): one smooth asymmetric surface tessellated twice (a
latitude-longitude source, a subdivided-icosahedron target with six cube charts), the target
turned 130 degrees about a tilted axis, scaled 2.5 and moved, and bent by a known map. Each
source vertex's true place on the target is known, so the error of every end position is
measured: mean and p95 as shares of the target's diagonal, and the error curve (share of
points within epsilon). The peer, measured in the same run: the same alignment followed by
closest-point projection alone (the baseline of ../shared/correspondence.md).

Run by hand:  python benchmarks/bench_correspond.py [--rings 158] [--levels 6] [--landmarks 32]
(rings 158 gives a 49,614-point source; levels 6 a 40,962-point target, 7 a 163,842-point one.)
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
sys.path.insert(0, ROOT)

from tests.helpers.pairs import pair_meshes  # noqa: E402
from usdmorph.correspond import align  # noqa: E402
from usdmorph.correspond.match import surface_match  # noqa: E402
from usdmorph.correspond.surface import Surface  # noqa: E402
from usdmorph.mesh import triangulate  # noqa: E402
from usdmorph.model import MeshData, UVSet  # noqa: E402

EPSILONS = (0.0025, 0.005, 0.01, 0.02, 0.05)


def _mesh(points, tris, st, layer):
    uv = UVSet("st", st, np.arange(len(st)), "faceVarying")
    return MeshData(layer=layer, prim_path="/World/Mesh", points=points, face_counts=np.full(len(tris), 3),
                    face_indices=tris.reshape(-1), orientation="rightHanded", subdivision_scheme="none", uv=uv,
                    texture=None, up_axis="Y", meters_per_unit=1.0)


def _errors(end, truth, diag):
    e = np.linalg.norm(end - truth, axis=1) / diag
    return {"mean": round(float(e.mean()), 5), "p95": round(float(np.percentile(e, 95)), 5),
            "within": {f"{eps:g}": round(float((e <= eps).mean()), 4) for eps in EPSILONS}}


def one(name, rings, levels, amount, landmarks):
    source, target, truth = pair_meshes(rings=rings, levels=levels, amount=amount)
    src, tgt = _mesh(source[1], source[2], source[3], "source"), _mesh(target[1], target[2], target[3], "target")
    t_surf = Surface(target[1], target[2])
    diag = t_surf.diagonal
    path = None
    if landmarks:
        picks = np.random.default_rng(0).choice(len(source[1]), size=landmarks, replace=False)
        path = os.path.join(tempfile.mkdtemp(), "pairs.json")
        with open(path, "w") as f:
            json.dump({"landmarks": [{"name": f"p{k}", "source": {"vertex": int(v)}, "target": truth[v].tolist()}
                                     for k, v in enumerate(picks)]}, f)
    started = time.perf_counter()
    wrapped, match = surface_match(src, tgt, triangulate(src.face_counts).corners, path)
    ours_s = time.perf_counter() - started
    # the peer: the same alignment, then closest points alone
    started = time.perf_counter()
    s_surf = Surface(source[1], source[2])
    if landmarks:
        sim = align.from_landmarks(source[1][picks], truth[picks], s_surf, t_surf)
    else:
        sim = align.automatic(s_surf, t_surf)
    peer_end = t_surf.closest(sim.apply(source[1])).point
    peer_s = time.perf_counter() - started
    f = match.figures
    return {"pair": name, "source_points": len(source[1]), "target_points": len(target[1]), "landmarks": landmarks,
            "usdmorph": {"seconds": round(ours_s, 2), **_errors(wrapped.points, truth, diag),
                         "target_to_end": {k: round(v, 5) for k, v in f["target_to_end"].items()},
                         "inverted_share": round(f["inverted_share"], 5),
                         "landmark_residual_max": max((lm["residual"] for lm in f.get("landmarks", ())), default=None)},
            "peer_align_then_closest": {"seconds": round(peer_s, 2), **_errors(peer_end, truth, diag)}}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rings", type=int, default=158)
    ap.add_argument("--levels", type=int, default=6)
    ap.add_argument("--landmarks", type=int, default=32)
    a = ap.parse_args()
    cases = [("level of detail, posed", 0.0, 0), ("similar, bent 0.05, posed", 0.05, 0),
             (f"strongly bent 0.3, {a.landmarks} landmarks", 0.3, a.landmarks)]
    for name, amount, lm in cases:
        print(json.dumps(one(name, a.rings, a.levels, amount, lm)), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
