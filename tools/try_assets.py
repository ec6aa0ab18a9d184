"""Try usdmorph as a new user would, on the public models in ../shared/assets.

Each model is paired with a copy of itself that has another shape (a smooth bend and bulge),
another UV map and another texture:

  --mode similar   the copy's UVs are the original's rotated by 150 degrees and scaled; its
                   texture is the original's image moved the same way by OpenImageIO's warp
                   and tinted. The maps differ by one rotation, as the thesis assumes, so the
                   two warped textures must agree (tint removed) wherever the surface is.
  --mode xatlas    the copy is re-unwrapped with xatlas (other cuts, other islands), its
                   texture baked into that map and tinted. The thesis's rotate method folds
                   here; arap (the default) must not.

Run by hand:  python tools/try_assets.py [--mode similar|xatlas|both] [--size 1024] [--out DIR]
              [--uv-methods arap rotate]
Prints one row per model and method: triangles, estimated rotation, flipped and degenerate
triangles (shared map and inputs), charts, overlap, distortion p95 and density kept against
each input, agreement of the two warped textures (PSNR over covered texels), validator and
MaterialX findings, seconds.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
ASSETS = os.path.abspath(os.path.join(ROOT, "..", "shared", "assets"))
sys.path.insert(0, ROOT)
sys.path.insert(0, os.path.join(ROOT, "tests", "helpers"))

TINT = np.array([0.55, 0.8, 1.25], dtype=np.float32)  # the copy's texture = original x TINT


def read_obj(path):
    """Positions, triangle indices and faceVarying (values, per-corner indices) UVs of an OBJ."""
    v, vt, f, ft = [], [], [], []
    with open(path, encoding="utf-8") as fh:
        for line in fh:
            parts = line.split()
            if not parts:
                continue
            if parts[0] == "v":
                v.append([float(x) for x in parts[1:4]])
            elif parts[0] == "vt":
                vt.append([float(x) for x in parts[1:3]])
            elif parts[0] == "f":
                corners = [p.split("/") for p in parts[1:]]
                f.append([int(c[0]) - 1 for c in corners])
                ft.append([int(c[1]) - 1 for c in corners])
    return np.array(v), np.array(f), np.array(vt), np.array(ft)


def write_layer(path, points, counts, indices, uv_values, uv_indices, texture=None, up="Y", orientation="rightHanded"):
    from pxr import Sdf, Usd, UsdGeom, UsdShade, Vt

    stage = Usd.Stage.CreateNew(path)
    UsdGeom.SetStageUpAxis(stage, up)
    UsdGeom.SetStageMetersPerUnit(stage, 1.0)
    root = UsdGeom.Xform.Define(stage, "/Asset")
    stage.SetDefaultPrim(root.GetPrim())
    m = UsdGeom.Mesh.Define(stage, "/Asset/Mesh")
    m.CreatePointsAttr(Vt.Vec3fArray.FromNumpy(np.asarray(points, dtype=np.float32)))
    m.CreateFaceVertexCountsAttr(Vt.IntArray.FromNumpy(np.asarray(counts, dtype=np.int32)))
    m.CreateFaceVertexIndicesAttr(Vt.IntArray.FromNumpy(np.asarray(indices, dtype=np.int32)))
    m.CreateOrientationAttr(orientation)
    m.CreateSubdivisionSchemeAttr("none")
    pv = UsdGeom.PrimvarsAPI(m).CreatePrimvar("st", Sdf.ValueTypeNames.TexCoord2fArray, "faceVarying")
    pv.Set(Vt.Vec2fArray.FromNumpy(np.asarray(uv_values, dtype=np.float32)))
    pv.SetIndices(Vt.IntArray.FromNumpy(np.asarray(uv_indices, dtype=np.int32)))
    if texture:
        mat = UsdShade.Material.Define(stage, "/Asset/Looks/M")
        surf = UsdShade.Shader.Define(stage, "/Asset/Looks/M/Surface")
        surf.CreateIdAttr("UsdPreviewSurface")
        tex = UsdShade.Shader.Define(stage, "/Asset/Looks/M/Tex")
        tex.CreateIdAttr("UsdUVTexture")
        tex.CreateInput("file", Sdf.ValueTypeNames.Asset).Set("./" + os.path.relpath(texture, os.path.dirname(path)))
        surf.CreateInput("diffuseColor", Sdf.ValueTypeNames.Color3f).ConnectToSource(tex.CreateOutput("rgb", Sdf.ValueTypeNames.Float3))
        mat.CreateSurfaceOutput().ConnectToSource(surf.CreateOutput("surface", Sdf.ValueTypeNames.Token))
        UsdShade.MaterialBindingAPI.Apply(m.GetPrim()).Bind(mat)
    stage.GetRootLayer().Save()
    return path


def read_usd_mesh(path, prim_path):
    from pxr import Usd, UsdGeom

    stage = Usd.Stage.Open(path)
    m = UsdGeom.Mesh(stage.GetPrimAtPath(prim_path))
    pv = UsdGeom.PrimvarsAPI(m).GetPrimvar("st")
    values = np.asarray(pv.Get(), dtype=np.float64)
    counts = np.asarray(m.GetFaceVertexCountsAttr().Get())
    indices = np.asarray(m.GetFaceVertexIndicesAttr().Get())
    uv_idx = np.asarray(pv.GetIndices()) if pv.IsIndexed() else np.arange(len(values))
    if pv.GetInterpolation() == "vertex":
        uv_idx = uv_idx[indices] if pv.IsIndexed() else indices
    return (np.asarray(m.GetPointsAttr().Get(), dtype=np.float64), counts, indices, values, uv_idx,
            str(m.GetOrientationAttr().Get()))


def pattern_texture(size):
    """A checker with bold marks, for a model that ships no texture (the teapot)."""
    x = (np.arange(size) + 0.5) / size
    s, t = np.meshgrid(x, 1 - x)
    check = ((np.floor(s * 16) + np.floor(t * 16)) % 2)[..., None]
    img = np.where(check > 0, np.array([0.8, 0.75, 0.6]), np.array([0.25, 0.35, 0.6]))
    for cx, cy in ((0.3, 0.3), (0.7, 0.6), (0.45, 0.8)):
        img[(s - cx) ** 2 + (t - cy) ** 2 < 0.004] = (0.9, 0.1, 0.1)
    return img.astype(np.float32)


def deform(points):
    """A smooth bend and bulge, so the morph moves."""
    p = np.asarray(points, dtype=np.float64)
    lo, hi = p.min(0), p.max(0)
    c, span = (lo + hi) / 2, float(max(hi - lo))
    q = (p - c) / span
    bend = 0.25 * q[:, 1:2] ** 2
    out = q * (1.0 + 0.3 * np.exp(-8 * (q[:, 1:2] ** 2))) + np.hstack([bend, np.zeros_like(bend), np.zeros_like(bend)])
    return out * span + c


def load_asset(name, work, size):
    from usdmorph.write import image_write

    if name == "spot":
        v, f, vt, ft = read_obj(os.path.join(ASSETS, "spot", "spot_triangulated.obj"))
        tex = os.path.join(ASSETS, "spot", "spot_texture.png")
        counts, indices, uv_idx = np.full(len(f), 3), f.ravel(), ft.ravel()
        src = write_layer(os.path.join(work, "spot.usda"), v, counts, indices, vt, uv_idx, tex)
        return src, "/Asset/Mesh", tex, (v, counts, indices, vt, uv_idx, "rightHanded")
    if name == "knight":
        path = os.path.join(ASSETS, "openchessset_knight", "Knight_geom.usd")
        return path, "/Knight/Geom/Render", os.path.join(ASSETS, "openchessset_knight", "knight_white_base_color.jpg"), read_usd_mesh(path, "/Knight/Geom/Render")
    if name == "teapot":
        path = os.path.join(ASSETS, "usdwg_teapot", "UtahTeapot.usd")
        tex = os.path.join(work, "teapot_pattern.png")
        image_write.write_png(tex, pattern_texture(size))
        return path, "/UtahTeapot/Geometry", tex, read_usd_mesh(path, "/UtahTeapot/Geometry")
    raise ValueError(name)


def similar_copy(work, name, mesh, texture, size, angle=150.0, scale=0.8):
    """The copy for --mode similar: UVs moved by a similarity, the image moved the same way
    by OpenImageIO (independent of usdmorph's warp), then tinted."""
    import OpenImageIO as oiio

    from usdmorph.read import image_read
    from usdmorph.write import image_write

    points, counts, indices, values, uv_idx, orientation = mesh
    a = np.radians(angle)
    r = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
    new_values = (values - 0.5) @ r.T * scale + 0.5
    img = image_read.read_texture(texture).pixels
    h, w = img.shape[:2]
    # pixel-space matrix of the same similarity (st y-up -> pixel y-down), as OIIO wants it
    flip = np.array([[w, 0, 0], [0, -h, h], [0, 0, 1]], dtype=np.float64)
    m_st = np.array([[r[0, 0] * scale, r[0, 1] * scale, 0], [r[1, 0] * scale, r[1, 1] * scale, 0], [0, 0, 1]])
    m_st[:2, 2] = 0.5 - m_st[:2, :2] @ np.array([0.5, 0.5])
    m_px = flip @ m_st @ np.linalg.inv(flip)
    # OIIO's warp takes M mapping source pixel -> destination pixel, row-vector convention
    buf = oiio.ImageBufAlgo.warp(oiio.ImageBuf(np.ascontiguousarray(img)), tuple(m_px.T.ravel()), filtername="lanczos3", wrap="black")
    moved = np.asarray(buf.get_pixels(oiio.FLOAT)).reshape(h, w, -1)[..., :3] * TINT
    tex = os.path.join(work, f"{name}_copy.exr")
    image_write.write_exr(tex, moved, half=False)
    return write_layer(os.path.join(work, f"{name}_copy.usda"), deform(points), counts, indices, new_values, uv_idx, tex,
                       orientation=orientation), tex


def xatlas_copy(work, name, mesh, texture, size):
    """The copy for --mode xatlas: re-unwrapped by xatlas, the texture baked into that map."""
    import xatlas

    from usdmorph.mesh import triangulate
    from usdmorph.read import image_read
    from usdmorph.warp.coverage import compute_coverage
    from usdmorph.warp.resample import warp_texture
    from usdmorph.write import image_write

    points, counts, indices, values, uv_idx, orientation = mesh
    tris = triangulate(counts)
    tri_pts = indices[tris.corners]
    vmap, new_idx, uvs = xatlas.parametrize(points.astype(np.float32), tri_pts.astype(np.uint32))
    corner_uv = np.zeros((len(indices), 2))
    set_ = np.zeros(len(indices), bool)
    split = 0
    for j in range(3):
        c = tris.corners[:, j]
        u = uvs[new_idx[:, j]]
        fresh = ~set_[c]
        split += int(np.sum(~fresh & np.any(np.abs(corner_uv[c] - u) > 1e-6, axis=1)))
        corner_uv[c[fresh]] = u[fresh]
        set_[c[fresh]] = True
    uniq, inverse = np.unique(np.round(corner_uv, 7), axis=0, return_inverse=True)
    img = image_read.read_texture(texture).pixels
    cov = compute_coverage(corner_uv[tris.corners], (size, size))
    baked = warp_texture(img, cov, values[uv_idx][tris.corners], wrap=("clamp", "clamp")) * TINT
    tex = os.path.join(work, f"{name}_xatlas.exr")
    image_write.write_exr(tex, baked, half=False)
    layer = write_layer(os.path.join(work, f"{name}_xatlas.usda"), deform(points), counts, indices, uniq, inverse.reshape(-1), tex,
                        orientation=orientation)
    return layer, tex, split


def run_one(name, mode, work, size, out_root, uv_method="arap"):
    from pxr import Usd
    from stage_checks import materialx_errors, morph_stage_errors, validation_errors

    from usdmorph.read import image_read

    os.makedirs(work, exist_ok=True)
    src, prim, tex, mesh = load_asset(name, work, size)
    split = 0
    if mode == "similar":
        tgt, tgt_tex = similar_copy(work, name, mesh, tex, size)
    else:
        tgt, tgt_tex, split = xatlas_copy(work, name, mesh, tex, size)
    out = os.path.join(out_root, f"{name}_{mode}_{uv_method}", f"{name}_{mode}.usdc")
    report = out + ".report.json"
    cmd = [sys.executable, "-m", "usdmorph", src, tgt, "-o", out, "--force", "--source-prim", prim,
           "--source-texture", tex, "--texture-size", str(size), "--report", report, "-q", "--uv-method", uv_method,
           "--debug-images", os.path.join(out_root, f"{name}_{mode}_{uv_method}", "pictures")]
    os.makedirs(os.path.dirname(out), exist_ok=True)
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True)
    seconds = time.perf_counter() - t0
    row = {"model": name, "mode": mode, "uv_method": uv_method, "exit": proc.returncode, "seconds": round(seconds, 2)}
    if proc.returncode != 0:
        row["error"] = proc.stderr.strip().splitlines()[-1] if proc.stderr.strip() else ""
        return row
    rep = json.load(open(report))
    a = image_read.read_texture(rep["textures"][0]).pixels
    b = image_read.read_texture(rep["textures"][1]).pixels / TINT
    stage = Usd.Stage.Open(out)
    from usdmorph.mesh import triangulate
    from usdmorph.warp.coverage import compute_coverage

    shared = np.asarray(__import__("pxr").UsdGeom.PrimvarsAPI(next(p for p in stage.Traverse() if p.GetTypeName() == "Mesh")).GetPrimvar("st").ComputeFlattened())
    tris = triangulate(mesh[1])
    inside = compute_coverage(shared[tris.corners], (a.shape[1], a.shape[0]), ring=0).inside
    # only where the source image has content (black outside its islands in both)
    diff = (a - b)[inside]
    mse = float(np.mean(diff ** 2))
    row.update({
        "triangles": rep["triangles"],
        "rotation_deg": round(rep["shared_uv"]["rotation_degrees"], 2),
        "flipped": rep["shared_uv"]["flipped_triangles"],
        "degenerate": rep["shared_uv"]["degenerate_triangles"],
        "input_flipped": [rep["shared_uv"]["source_map_flipped_triangles"], rep["shared_uv"]["target_map_flipped_triangles"]],
        "input_degenerate": [rep["shared_uv"]["source_map_degenerate_triangles"], rep["shared_uv"]["target_map_degenerate_triangles"]],
        "quad_corners_split_by_xatlas": split,
        "charts": rep["shared_uv"]["quality"]["charts"],
        "overlap": rep["shared_uv"]["quality"]["overlap"],
        "input_overlap": [rep["shared_uv"]["quality"]["inputs"][r]["overlap"] for r in ("source", "target")],
        "crossings": rep["shared_uv"]["quality"]["boundary_crossings"],
        "input_crossings": [rep["shared_uv"]["quality"]["inputs"][r]["boundary_crossings"] for r in ("source", "target")],
        "untangled_charts": rep["shared_uv"]["quality"].get("untangled_charts", 0),
        "angle_p95": [rep["shared_uv"]["quality"]["inputs"][r]["distortion"]["angle"]["p95"] for r in ("source", "target")],
        "area_p95": [rep["shared_uv"]["quality"]["inputs"][r]["distortion"]["area"]["p95"] for r in ("source", "target")],
        "density": [rep["shared_uv"]["quality"]["inputs"][r]["texel_density_retained"]["mean"] for r in ("source", "target")],
        "shared_uv_s": rep["timings_s"]["shared_uv"],
        "agreement_psnr_db": round(10 * np.log10(1.0 / mse), 1) if mse > 0 else float("inf"),
        "agreement_mean_abs": round(float(np.abs(diff).mean()), 4),
        "contract_errors": morph_stage_errors(stage, mesh[0], deform(mesh[0]), 1, 48),
        "validator_errors": len(validation_errors(stage)),
        "materialx_errors": len(materialx_errors(stage)),
    })
    return row


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--mode", default="both", choices=["similar", "xatlas", "both"])
    ap.add_argument("--size", type=int, default=1024)
    ap.add_argument("--models", nargs="+", default=["spot", "knight", "teapot"])
    ap.add_argument("--out", help="keep the outputs and pictures here (default: a temporary folder)")
    ap.add_argument("--uv-methods", nargs="+", default=["arap", "rotate"], choices=["arap", "rotate"])
    args = ap.parse_args()
    if not os.path.isdir(ASSETS):
        print(f"no assets at {ASSETS}", file=sys.stderr)
        return 1
    import usdmorph  # noqa: F401  registers the schema before stages are opened

    modes = ["similar", "xatlas"] if args.mode == "both" else [args.mode]
    with tempfile.TemporaryDirectory() as work:
        out_root = args.out or os.path.join(work, "out")
        for mode in modes:
            for name in args.models:
                for method in args.uv_methods:
                    print(json.dumps(run_one(name, mode, work, args.size, out_root, method)), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
