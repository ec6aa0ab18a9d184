"""Issue 16's case for the whole run: Spot subdivided twice (93,696 triangles, its artist UVs)
against a copy twisted 90 degrees about its long axis and re-unwrapped by xatlas (its texture
baked into that map), both with 2048² PNG textures. Needs ../shared/assets.

Run by hand:  python benchmarks/spot_case.py OUT_DIR
then e.g.     usdmorph OUT_DIR/spot.usda OUT_DIR/spot_xatlas.usda -o OUT_DIR/out/m.usdc --report r.json
"""

from __future__ import annotations

import os
import sys

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)
sys.path.insert(0, os.path.join(ROOT, "tools"))

import try_assets  # noqa: E402
from try_assets import ASSETS, read_obj, write_layer, xatlas_copy  # noqa: E402

from usdmorph.read import image_read  # noqa: E402
from usdmorph.write import image_write  # noqa: E402


def split(points: np.ndarray, faces: np.ndarray):
    """Midpoint subdivision: each triangle into four (points and UVs are indexed apart)."""
    edges, pts, out = {}, list(points), []

    def mid(a, b):
        key = (min(a, b), max(a, b))
        if key not in edges:
            edges[key] = len(pts)
            pts.append((points[a] + points[b]) / 2)
        return edges[key]

    for a, b, c in faces:
        ab, bc, ca = mid(a, b), mid(b, c), mid(c, a)
        out += [[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]
    return np.array(pts), np.array(out)


def twisted(points: np.ndarray) -> np.ndarray:
    """Turned up to 90 degrees about the long (z) axis along its length."""
    p = np.asarray(points, dtype=np.float64)
    lo, hi = p.min(axis=0), p.max(axis=0)
    c = (lo + hi) / 2
    a = np.radians(90.0) * (p[:, 2] - c[2]) / (hi[2] - lo[2])
    x, y = p[:, 0] - c[0], p[:, 1] - c[1]
    return np.stack([c[0] + x * np.cos(a) - y * np.sin(a), c[1] + x * np.sin(a) + y * np.cos(a), p[:, 2]], axis=1)


def main() -> int:
    import OpenImageIO as oiio

    out = sys.argv[1] if len(sys.argv) > 1 else os.path.join(ROOT, "out", "spot_case")
    os.makedirs(out, exist_ok=True)
    v, f, vt, ft = read_obj(os.path.join(ASSETS, "spot", "spot_triangulated.obj"))
    for _ in range(2):
        v, f = split(v, f)
        vt, ft = split(vt, ft)
    texture = os.path.join(out, "spot_2k.png")
    buf = oiio.ImageBuf(os.path.join(ASSETS, "spot", "spot_texture.png"))
    oiio.ImageBufAlgo.resize(buf, roi=oiio.ROI(0, 2048, 0, 2048, 0, 1, 0, buf.nchannels)).write(texture)
    source = write_layer(os.path.join(out, "spot.usda"), v, np.full(len(f), 3), f.ravel(), vt, ft.ravel(), texture)
    try_assets.deform = twisted  # xatlas_copy moves the copy's points with it
    layer, baked, _split = xatlas_copy(out, "spot", (v, np.full(len(f), 3), f.ravel(), vt, ft.ravel(), "rightHanded"),
                                       texture, 2048)
    png = os.path.join(out, "spot_xatlas.png")
    image_write.write_png(png, np.clip(image_read.read_texture(baked).pixels, 0, 1), linear=True)
    with open(layer) as fh:
        text = fh.read().replace(os.path.basename(baked), os.path.basename(png))
    with open(layer, "w") as fh:
        fh.write(text)
    print(f"{len(f):,} triangles: {source} {layer}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
