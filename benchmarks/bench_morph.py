"""End-to-end and warp-alone timings on a ~100k-face mesh, against peers in the same run.

Run by hand (not in CI):  python benchmarks/bench_morph.py [--sizes 2048 4096] [--repeat 3]

Peers for the warp (each given the same per-texel lookup map, so they time only the
resampling that usdmorph fuses with its rasteriser):
  - OpenImageIO ImageBufAlgo.st_warp, "triangle" filter (its bilinear)
  - scipy.ndimage.map_coordinates, order=1 (bilinear)
The machine is shared and noisy: read the ratios, not the seconds.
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
sys.path.insert(0, os.path.join(ROOT, "sample_stages"))

import build as samples  # noqa: E402  (sample_stages/build.py: lat-long mesh and painter)

import usdmorph  # noqa: E402
from usdmorph.mesh import triangulate
from usdmorph.model import UVSet
from usdmorph.raster import uv_to_pixel
from usdmorph.read import image_read
from usdmorph.uv.rotate import build_shared_uv
from usdmorph.warp.coverage import compute_coverage
from usdmorph.warp.resample import warp_texture
from usdmorph.write import image_write


def write_pair(folder: str, rings: int, segments: int, size: int):
    from pxr import Sdf, Usd, UsdGeom, UsdShade, Vt

    pts, counts, idx, uv, uv_idx = samples.latlong_sphere(rings, segments)
    sides = {}
    for name, angle, scale, palette, shape in (("src", -15.0, 0.7, "cat", 1.0), ("tgt", 200.0, 0.66, "elephant", 1.4)):
        tex = os.path.join(folder, f"{name}_{size}.exr")
        image_write.write_exr(tex, samples.paint(size, angle, scale, palette), half=True)
        path = os.path.join(folder, f"{name}_{size}.usdc")
        stage = Usd.Stage.CreateNew(path)
        root = UsdGeom.Xform.Define(stage, "/Root")
        stage.SetDefaultPrim(root.GetPrim())
        m = UsdGeom.Mesh.Define(stage, "/Root/Mesh")
        m.CreatePointsAttr(Vt.Vec3fArray.FromNumpy((pts * np.array([shape, 1.0, 1.0])).astype(np.float32)))
        m.CreateFaceVertexCountsAttr(Vt.IntArray.FromNumpy(counts.astype(np.int32)))
        m.CreateFaceVertexIndicesAttr(Vt.IntArray.FromNumpy(idx.astype(np.int32)))
        pv = UsdGeom.PrimvarsAPI(m).CreatePrimvar("st", Sdf.ValueTypeNames.TexCoord2fArray, "faceVarying")
        pv.Set(Vt.Vec2fArray.FromNumpy(samples.similarity(uv, angle, scale).astype(np.float32)))
        pv.SetIndices(Vt.IntArray.FromNumpy(uv_idx.astype(np.int32)))
        mat = UsdShade.Material.Define(stage, "/Root/M")
        surf = UsdShade.Shader.Define(stage, "/Root/M/S")
        surf.CreateIdAttr("UsdPreviewSurface")
        t = UsdShade.Shader.Define(stage, "/Root/M/T")
        t.CreateIdAttr("UsdUVTexture")
        t.CreateInput("file", Sdf.ValueTypeNames.Asset).Set("./" + os.path.basename(tex))
        surf.CreateInput("diffuseColor", Sdf.ValueTypeNames.Color3f).ConnectToSource(t.CreateOutput("rgb", Sdf.ValueTypeNames.Float3))
        mat.CreateSurfaceOutput().ConnectToSource(surf.CreateOutput("surface", Sdf.ValueTypeNames.Token))
        UsdShade.MaterialBindingAPI.Apply(m.GetPrim()).Bind(mat)
        stage.GetRootLayer().Save()
        sides[name] = (path, tex, samples.similarity(uv, angle, scale), uv_idx)
    return sides, counts


def best(fn, repeat):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return min(times), out


def bench_size(folder: str, size: int, repeat: int, rings: int, segments: int) -> dict:
    import OpenImageIO as oiio
    from scipy import ndimage

    sides, counts = write_pair(folder, rings, segments, size)
    tris = triangulate(counts)
    s_uv = UVSet("st", sides["src"][2], sides["src"][3], "faceVarying")
    t_uv = UVSet("st", sides["tgt"][2], sides["tgt"][3], "faceVarying")
    shared = build_shared_uv(s_uv, t_uv, tris)
    u_tri = shared.corners()[tris.corners]
    s_tri = s_uv.corners()[tris.corners]
    tex = image_read.read_texture(sides["src"][1]).pixels

    warp_alone, _ = best(lambda: warp_texture(tex, compute_coverage(u_tri, (size, size)), s_tri, wrap=("clamp", "clamp")), repeat)
    cov = compute_coverage(u_tri, (size, size))
    sample_only, _ = best(lambda: warp_texture(tex, cov, s_tri, wrap=("clamp", "clamp")), repeat)

    # the per-texel lookup map the peers need (source st of every texel centre)
    tri = np.maximum(cov.tri_id, 0)
    st_map = np.einsum("hwk,hwkc->hwc", cov.bary, s_tri[tri]).astype(np.float32)
    st_buf = oiio.ImageBuf(np.ascontiguousarray(st_map))
    src_buf = oiio.ImageBuf(np.ascontiguousarray(tex))

    def oiio_warp():
        dst = oiio.ImageBufAlgo.st_warp(src_buf, st_buf, filtername="triangle", flip_t=True)
        return dst.get_pixels(oiio.FLOAT)

    oiio_time, _ = best(oiio_warp, repeat)
    px = uv_to_pixel(st_map.reshape(-1, 2).astype(np.float64), tex.shape[1], tex.shape[0])

    def scipy_warp():
        return np.stack([ndimage.map_coordinates(tex[..., c], [px[:, 1], px[:, 0]], order=1, mode="nearest") for c in range(3)], -1)

    scipy_time, _ = best(scipy_warp, repeat)

    out = os.path.join(folder, f"morph_{size}", "m.usdc")
    e2e, result = best(lambda: usdmorph.morph(sides["src"][0], sides["tgt"][0], out, force=True), repeat)
    return {
        "size": size,
        "triangles": int(len(tris.corners)),
        "end_to_end_s": round(e2e, 3),
        "end_to_end_steps_s": result.report["timings_s"],
        "warp_alone_s (raster + sample, one texture)": round(warp_alone, 3),
        "sample_only_s (given coverage)": round(sample_only, 3),
        "peer_oiio_st_warp_bilinear_s (given the lookup map)": round(oiio_time, 3),
        "peer_scipy_map_coordinates_s (given the lookup map)": round(scipy_time, 3),
        "ratio oiio/usdmorph sample": round(oiio_time / sample_only, 2),
        "ratio scipy/usdmorph sample": round(scipy_time / sample_only, 2),
        "ratio oiio/usdmorph warp incl. raster": round(oiio_time / warp_alone, 2),
    }


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sizes", type=int, nargs="+", default=[2048, 4096])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--rings", type=int, default=224)
    ap.add_argument("--segments", type=int, default=224)
    ap.add_argument("--json", help="also write the figures here")
    args = ap.parse_args()
    results = []
    with tempfile.TemporaryDirectory() as folder:
        for size in args.sizes:
            r = bench_size(folder, size, args.repeat, args.rings, args.segments)
            print(json.dumps(r, indent=2))
            results.append(r)
    if args.json:
        with open(args.json, "w") as f:
            json.dump(results, f, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
