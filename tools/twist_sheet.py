"""The README's twisted-limb picture: one bar twisted 180 degrees, morphed with --interpolation
linear and arap, each rendered by usdmorph preview, one contact sheet above the other.

    python tools/twist_sheet.py [--out docs/images/twist_linear_vs_arap.png] [--size 200]

The bar (tests/helpers/shapes.py) gets one UV cell per triangle, painted from a solid texture
of the 3D surface (bands along the bar, one side dark), so the twist shows in the paint.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)
sys.path.insert(0, os.path.join(ROOT, "tests", "helpers"))

from builders import write_mesh_layer, write_texture
from shapes import bar, cell_uvs, twist


def painted_layers(folder: str):
    points, tris = bar(n_long=16, n_side=3)
    grid = int(np.ceil(np.sqrt(len(tris))))
    cell = 12
    image = np.ones((grid * cell, grid * cell, 3), np.float32)
    centre = points[tris].mean(axis=1)
    for i, c in enumerate(centre):
        band = int(np.floor((c[0] + 2.0) * 2)) % 2
        colour = np.array([0.85, 0.2, 0.15]) if band else np.array([0.95, 0.9, 0.8])
        if c[1] > 0.49:  # one long side dark: the twist turns it round the bar
            colour = np.array([0.1, 0.2, 0.6])
        u, v = i % grid, i // grid
        image[(grid - 1 - v) * cell:(grid - v) * cell, u * cell:(u + 1) * cell] = colour
    tex = write_texture(os.path.join(folder, "paint.png"), image)
    uv = cell_uvs(len(tris), margin=0.15)  # the cells painted above
    counts = np.full(len(tris), 3)
    layers = []
    for name, p in (("straight", points), ("twisted", twist(points, 180.0))):
        layers.append(write_mesh_layer(os.path.join(folder, f"{name}.usda"), p, counts, tris.ravel(), uv,
                                       np.arange(len(uv)), "faceVarying", tex, root=name.capitalize()))
    return layers


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default=os.path.join(ROOT, "docs", "images", "twist_linear_vs_arap.png"))
    ap.add_argument("--size", type=int, default=200)
    args = ap.parse_args()
    import OpenImageIO as oiio

    with tempfile.TemporaryDirectory() as tmp:
        src, tgt = painted_layers(tmp)
        sheets = []
        for interp in ("linear", "arap"):
            stage = os.path.join(tmp, f"{interp}.usdc")
            subprocess.run([sys.executable, "-m", "usdmorph", src, tgt, "-o", stage, "--interpolation", interp,
                            "--frames", "1:24", "-q"], check=True)
            sheet = os.path.join(tmp, f"{interp}.png")
            subprocess.run([sys.executable, "-m", "usdmorph", "preview", stage, "-o", sheet, "--size", str(args.size),
                            "--lighting", "studio", "--view", "three-quarter", "-q"], check=True)
            sheets.append(oiio.ImageBuf(sheet))
        w = max(b.spec().width for b in sheets)
        h = sum(b.spec().height for b in sheets)
        out = oiio.ImageBuf(oiio.ImageSpec(w, h, 3, "uint8"))
        oiio.ImageBufAlgo.fill(out, (1, 1, 1))
        y = 0
        for b in sheets:
            oiio.ImageBufAlgo.paste(out, 0, y, 0, 0, b)
            y += b.spec().height
        out.write(args.out)
    print(args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
