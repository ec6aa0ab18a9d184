"""Build the bundled sample stages (run from the repo root: python sample_stages/build.py).

Two pairs after the thesis's own test cases, each side with its own UV map (one island, cut
alike, rotated and scaled relative to the other) and its own texture, painted so that the
same surface features (eyes, a mouth, stripes) sit at different UV places:

- box_to_sphere/: 32 vertices / 60 triangles, 256x256 textures (source PNG sRGB, target EXR).
- blob_to_peanut/: 242 vertices / 480 triangles, 512x512 textures; the target is authored
  Z-up in centimetres, so the morph also exercises usdmorph's frame conversion.

The painting is analytic: every texel is traced back through its UV map to the sphere
direction it shows, so both textures agree on where each feature is on the surface.
"""

from __future__ import annotations

import os
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.dirname(HERE))

from usdmorph.write import image_write


def latlong_sphere(rings: int, segments: int):
    """Unit-sphere lat-long mesh: poles + ``rings`` rings of ``segments`` vertices.

    Returns points (n, 3), face counts, face indices (CCW seen from outside, Y up, the seam at
    the back) and faceVarying indexed UVs (values (m, 2) in [0,1]², indices per corner).
    """
    lat = np.pi / 2 - np.pi * np.arange(1, rings + 1) / (rings + 1)  # ring latitudes, top down
    lon = -np.pi + 2 * np.pi * np.arange(segments) / segments
    pts = [(0.0, 1.0, 0.0)]
    for la in lat:
        for lo in lon:
            pts.append((np.cos(la) * np.sin(lo), np.sin(la), np.cos(la) * np.cos(lo)))
    pts.append((0.0, -1.0, 0.0))
    points = np.array(pts)
    south = len(points) - 1

    def vid(r, j):
        return 1 + r * segments + (j % segments)

    # UV values: grid (rings x segments+1) then north caps then south caps
    grid = [((j / segments), 1.0 - (r + 1) / (rings + 1)) for r in range(rings) for j in range(segments + 1)]
    north = [((j + 0.5) / segments, 1.0) for j in range(segments)]
    southc = [((j + 0.5) / segments, 0.0) for j in range(segments)]
    uv_values = np.array(grid + north + southc)

    def uid(r, j):
        return r * (segments + 1) + j

    n0, s0 = rings * (segments + 1), rings * (segments + 1) + segments
    faces, uvs = [], []
    for j in range(segments):
        faces.append((0, vid(0, j), vid(0, j + 1)))
        uvs.append((n0 + j, uid(0, j), uid(0, j + 1)))
    for r in range(rings - 1):
        for j in range(segments):
            a, b, c, d = vid(r, j), vid(r, j + 1), vid(r + 1, j + 1), vid(r + 1, j)
            ua, ub, uc, ud = uid(r, j), uid(r, j + 1), uid(r + 1, j + 1), uid(r + 1, j)
            faces += [(a, d, c), (a, c, b)]
            uvs += [(ua, ud, uc), (ua, uc, ub)]
    for j in range(segments):
        faces.append((south, vid(rings - 1, j + 1), vid(rings - 1, j)))
        uvs.append((s0 + j, uid(rings - 1, j + 1), uid(rings - 1, j)))
    faces = np.array(faces)
    # the faces above wind clockwise seen from outside with this lon direction: flip them
    faces, uvs = faces[:, ::-1], np.array(uvs)[:, ::-1]
    return points, np.full(len(faces), 3), faces.reshape(-1), uv_values, uvs.reshape(-1)


def similarity(uv: np.ndarray, angle_deg: float, scale: float, centre=(0.5, 0.5)) -> np.ndarray:
    a = np.radians(angle_deg)
    r = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
    return (uv - 0.5) @ r.T * scale + np.asarray(centre)


def paint(size: int, angle_deg: float, scale: float, palette: str) -> np.ndarray:
    """Paint the texture of a lat-long map placed by ``similarity(angle, scale)``."""
    x = (np.arange(size) + 0.5) / size
    s, t = np.meshgrid(x, 1.0 - x)
    st = np.stack([s, t], axis=-1)
    a = np.radians(-angle_deg)
    r = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
    uv = (st - 0.5) @ r.T / scale + 0.5  # invert the similarity
    u, v = uv[..., 0], uv[..., 1]
    inside = (u >= 0) & (u <= 1) & (v >= 0) & (v <= 1)
    lon = -np.pi + 2 * np.pi * u
    lat = -np.pi / 2 + np.pi * v
    d = np.stack([np.cos(lat) * np.sin(lon), np.sin(lat), np.cos(lat) * np.cos(lon)], axis=-1)
    if palette == "cat":
        base, stripe, dark = np.array([0.95, 0.55, 0.15]), np.array([0.55, 0.25, 0.05]), np.array([0.05, 0.05, 0.05])
        img = np.where((np.sin(lon * 6) > 0.6)[..., None], stripe, base)
    else:
        base, stripe, dark = np.array([0.55, 0.6, 0.7]), np.array([0.35, 0.4, 0.5]), np.array([0.1, 0.0, 0.2])
        img = np.where((np.sin(lat * 10) > 0.7)[..., None], stripe, base)
    img = img.copy()
    for side in (-1, 1):
        eye = np.array([np.sin(np.radians(28 * side)) * np.cos(np.radians(22)), np.sin(np.radians(22)),
                        np.cos(np.radians(28 * side)) * np.cos(np.radians(22))])
        ang = np.degrees(np.arccos(np.clip(d @ eye, -1, 1)))
        img[ang < 14] = (1.0, 1.0, 1.0)
        img[ang < 7] = dark
    mouth = (np.abs(np.degrees(lat) + 20) < 4) & (np.abs(np.degrees(lon)) < 30)
    img[mouth] = (0.8, 0.05, 0.1)
    img[~inside] = (0.5, 0.5, 0.5)
    return img.astype(np.float32)


STAGE = """#usda 1.0
(
    defaultPrim = "{root}"
    metersPerUnit = {mpu}
    upAxis = "{up}"
)

def Xform "{root}" (
    kind = "component"
)
{{
    def Mesh "{mesh}" (
        prepend apiSchemas = ["MaterialBindingAPI"]
    )
    {{
        float3[] extent = [{extent}]
        int[] faceVertexCounts = {counts}
        int[] faceVertexIndices = {indices}
        rel material:binding = </{root}/Looks/Paint>
        point3f[] points = {points}
        texCoord2f[] primvars:st = {uvs} (
            interpolation = "faceVarying"
        )
        int[] primvars:st:indices = {uv_indices}
        uniform token subdivisionScheme = "none"
    }}

    def Scope "Looks"
    {{
        def Material "Paint"
        {{
            token outputs:surface.connect = </{root}/Looks/Paint/Surface.outputs:surface>

            def Shader "Surface"
            {{
                uniform token info:id = "UsdPreviewSurface"
                color3f inputs:diffuseColor.connect = </{root}/Looks/Paint/Texture.outputs:rgb>
                float inputs:roughness = 0.6
                token outputs:surface
            }}

            def Shader "Texture"
            {{
                uniform token info:id = "UsdUVTexture"
                asset inputs:file = @./{texture}@
                token inputs:sourceColorSpace = "auto"
                float2 inputs:st.connect = </{root}/Looks/Paint/St.outputs:result>
                float3 outputs:rgb
            }}

            def Shader "St"
            {{
                uniform token info:id = "UsdPrimvarReader_float2"
                string inputs:varname = "st"
                float2 outputs:result
            }}
        }}
    }}
}}
"""


def _fmt(a: np.ndarray) -> str:
    if a.ndim == 1:
        return "[" + ", ".join(str(int(x)) for x in a) + "]"
    return "[" + ", ".join("(" + ", ".join(f"{float(x):.6g}" for x in row) + ")" for row in a) + "]"


def write_side(folder, name, root, points, counts, indices, uvs, uv_idx, texture, up="Y", mpu=1.0):
    lo, hi = points.min(axis=0), points.max(axis=0)
    text = STAGE.format(root=root, mesh="Mesh", mpu=f"{mpu:g}", up=up, extent=_fmt(np.array([lo, hi])),
                        counts=_fmt(counts), indices=_fmt(indices), points=_fmt(points), uvs=_fmt(uvs),
                        uv_indices=_fmt(uv_idx), texture=texture)
    with open(os.path.join(folder, name), "w", encoding="utf-8") as f:
        f.write(text)


def write_png8(path, img):
    image_write.write_png(path, img, linear=False)


def build(out: str = HERE) -> None:
    """Write both pairs under ``out`` (default: this folder)."""
    # --- case 1: box -> sphere, 32 vertices / 60 faces, 256² ------------------------------
    folder = os.path.join(out, "box_to_sphere")
    os.makedirs(folder, exist_ok=True)
    pts, counts, idx, uv, uv_idx = latlong_sphere(rings=5, segments=6)
    assert len(pts) == 32 and len(counts) == 60
    box = pts / np.abs(pts).max(axis=1, keepdims=True)
    src_angle, src_scale, tgt_angle, tgt_scale = 0.0, 0.9, 120.0, 0.62
    write_side(folder, "box.usda", "Box", box * 0.5, counts, idx, similarity(uv, src_angle, src_scale), uv_idx, "box.png")
    write_side(folder, "sphere.usda", "Sphere", pts * 0.55, counts, idx, similarity(uv, tgt_angle, tgt_scale), uv_idx, "sphere.exr")
    write_png8(os.path.join(folder, "box.png"), paint(256, src_angle, src_scale, "cat"))
    image_write.write_exr(os.path.join(folder, "sphere.exr"), paint(256, tgt_angle, tgt_scale, "elephant"), half=True)

    # --- case 2: blob -> peanut, 242 vertices / 480 faces, 512² ------------------------------
    folder = os.path.join(out, "blob_to_peanut")
    os.makedirs(folder, exist_ok=True)
    pts, counts, idx, uv, uv_idx = latlong_sphere(rings=12, segments=20)
    assert len(pts) == 242 and len(counts) == 480
    blob = pts * (1.0 + 0.08 * np.sin(3 * pts[:, 1:2] * np.pi))
    x, y, z = pts[:, 0], pts[:, 1], pts[:, 2]
    peanut_y = np.stack([x * (1.3 - 0.5 * np.exp(-(y * 2.0) ** 2)), y * 1.6, z * (1.0 - 0.3 * np.exp(-(y * 2.0) ** 2))], axis=1)
    # author the target Z-up in centimetres: (x, y, z) Y-up metres -> (x, -z, y) * 100
    peanut_z_cm = np.stack([peanut_y[:, 0], -peanut_y[:, 2], peanut_y[:, 1]], axis=1) * 100.0
    src_angle, src_scale, tgt_angle, tgt_scale = -15.0, 0.7, 200.0, 0.66
    write_side(folder, "blob.usda", "Blob", blob, counts, idx, similarity(uv, src_angle, src_scale), uv_idx, "blob.png")
    write_side(folder, "peanut.usda", "Peanut", peanut_z_cm, counts, idx, similarity(uv, tgt_angle, tgt_scale), uv_idx,
               "peanut.exr", up="Z", mpu=0.01)
    write_png8(os.path.join(folder, "blob.png"), paint(512, src_angle, src_scale, "cat"))
    image_write.write_exr(os.path.join(folder, "peanut.exr"), paint(512, tgt_angle, tgt_scale, "elephant"), half=True)


if __name__ == "__main__":
    target = sys.argv[1] if len(sys.argv) > 1 else HERE
    build(target)
    print("sample stages written to", target)
