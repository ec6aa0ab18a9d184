"""Spot (a cow) into Blub (a fish): two meshes of different topology and shape, by one author,
morphed with landmarks, as the README's picture shows.

Writes both models (../shared/assets, public domain) as USD layers with their textures, a
landmarks file, the morph and its contact sheet. The landmarks are the parts the two animals
share, found on each model by its extremes (both are modelled Y-up; Spot faces -Z, Blub +Z):
the nose and the mouth, the tail's tip and the tail fin's, the ears and the side fins, the top
of the back and of the dorsal fin, the middle of the belly. Positions are given as
``{"vertex": N}``.

Run by hand:  python tools/spot_blub.py [--out DIR] [--no-preview]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
ASSETS = os.path.abspath(os.path.join(ROOT, "..", "shared", "assets"))
sys.path.insert(0, os.path.join(ROOT, "tools"))

from try_assets import read_obj, write_layer  # noqa: E402


def _midline(v: np.ndarray, band: float = 0.03) -> np.ndarray:
    return np.nonzero(np.abs(v[:, 0]) < band)[0]


def features(v: np.ndarray, facing: float) -> dict:
    """Vertex indices of the shared parts; ``facing`` +1 when the head is at +Z, -1 at -Z."""
    mid = _midline(v)
    z = v[:, 2] * facing
    body = mid[np.abs(v[mid, 2]) < 0.3]
    # the animal's left side: +X when it faces +Z
    return {
        "nose": int(np.argmax(z)),
        "tail_tip": int(np.argmin(z)),
        "left_side": int(np.argmax(v[:, 0] * facing)),
        "right_side": int(np.argmin(v[:, 0] * facing)),
        "top_of_back": int(body[np.argmax(v[body, 1])]),
        "belly": int(body[np.argmin(v[body, 1])]),
    }


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=os.path.join(ROOT, "out", "spot_blub"))
    ap.add_argument("--no-preview", action="store_true")
    a = ap.parse_args()
    if not os.path.isdir(ASSETS):
        print(f"no {ASSETS}: nothing to try", file=sys.stderr)
        return 1
    os.makedirs(a.out, exist_ok=True)
    layers, picks = {}, {}
    for name, facing in (("spot", -1.0), ("blub", 1.0)):
        v, f, vt, ft = read_obj(os.path.join(ASSETS, name, f"{name}_triangulated.obj"))
        layers[name] = write_layer(os.path.join(a.out, f"{name}.usda"), v, np.full(len(f), 3), f.reshape(-1), vt,
                                   ft.reshape(-1), texture=os.path.join(ASSETS, name, f"{name}_texture.png"))
        picks[name] = features(v, facing)
    landmarks = {"landmarks": [{"name": k, "source": {"vertex": picks["spot"][k]}, "target": {"vertex": picks["blub"][k]}}
                               for k in picks["spot"]]}
    pairs = os.path.join(a.out, "pairs.json")
    with open(pairs, "w") as fh:
        json.dump(landmarks, fh, indent=1)
    out = os.path.join(a.out, "spot_blub.usdc")
    cmd = [sys.executable, "-m", "usdmorph", layers["spot"], layers["blub"], "-o", out, "--force", "--landmarks", pairs,
           "--interpolation", "arap", "--report", os.path.join(a.out, "report.json"),
           "--debug-images", os.path.join(a.out, "pictures")]
    print(" ".join(cmd), flush=True)
    code = subprocess.call(cmd)
    if code == 0 and not a.no_preview:
        code = subprocess.call([sys.executable, "-m", "usdmorph", "preview", out, "-o",
                                os.path.join(a.out, "sheet.png"), "--lighting", "studio", "--view", "side"])
    return code


if __name__ == "__main__":
    sys.exit(main())
