"""Tiny inputs built in code: meshes, UV maps and analytic textures for the tests."""

from __future__ import annotations

import os

import numpy as np
from pxr import Gf, Sdf, Usd, UsdGeom, UsdShade, Vt

from usdmorph.write import image_write


def grid_mesh(nx: int = 4, ny: int = 4, quads: bool = True):
    """A flat (nx x ny)-cell grid in z=0 over [0,1]²: points, counts, indices, and the
    vertex UVs equal to (x, y)."""
    xs, ys = np.meshgrid(np.linspace(0, 1, nx + 1), np.linspace(0, 1, ny + 1))
    points = np.stack([xs.ravel(), ys.ravel(), np.zeros(xs.size)], axis=1)
    quads_list = []
    for j in range(ny):
        for i in range(nx):
            a = j * (nx + 1) + i
            quads_list.append([a, a + 1, a + nx + 2, a + nx + 1])
    if quads:
        counts = np.full(len(quads_list), 4)
        indices = np.array(quads_list).ravel()
    else:
        tris = [[q[0], q[1], q[2]] for q in quads_list] + [[q[0], q[2], q[3]] for q in quads_list]
        counts = np.full(len(tris), 3)
        indices = np.array(tris).ravel()
    return points, counts, indices, points[:, :2].copy()


def similarity(uv: np.ndarray, angle_deg: float, scale: float = 1.0, centre=(0.5, 0.5), mirror: bool = False) -> np.ndarray:
    uv = np.asarray(uv, dtype=np.float64) - 0.5
    if mirror:
        uv = uv * np.array([-1.0, 1.0])
    a = np.radians(angle_deg)
    r = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
    return uv @ r.T * scale + np.asarray(centre)


def analytic(st: np.ndarray, phase: float = 0.0) -> np.ndarray:
    """A smooth colour field of st (..., 2) -> (..., 3) in [0.1, 0.9]: the exact answer."""
    s, t = st[..., 0], st[..., 1]
    r = 0.5 + 0.4 * np.sin(2 * np.pi * (2 * s + phase)) * np.cos(2 * np.pi * 1.5 * t)
    g = 0.5 + 0.4 * np.cos(2 * np.pi * (1.0 * s - 2.0 * t + phase))
    b = 0.5 + 0.4 * np.sin(2 * np.pi * (s * t * 2 + phase))
    return np.stack([r, g, b], axis=-1)


def analytic_image(size: int, phase: float = 0.0) -> np.ndarray:
    """``analytic`` sampled at the texel centres of a size x size image (rows from the top)."""
    x = (np.arange(size) + 0.5) / size
    s, t = np.meshgrid(x, 1.0 - x)
    return analytic(np.stack([s, t], axis=-1), phase).astype(np.float32)


def write_mesh_layer(
    path: str,
    points: np.ndarray,
    counts: np.ndarray,
    indices: np.ndarray,
    uv_values: np.ndarray | None,
    uv_indices: np.ndarray | None = None,
    interpolation: str = "faceVarying",
    texture: str | None = None,
    root: str = "World",
    mesh: str = "Mesh",
    up_axis: str = "Y",
    meters_per_unit: float = 1.0,
    time_samples: dict | None = None,
    extra_meshes: tuple[str, ...] = (),
    uv_name: str = "st",
    opacity: bool = False,
    inputs: dict | None = None,
) -> str:
    """Write a layer with one textured mesh (and optionally more, untextured); ``opacity``: the
    surface's opacity is the texture's alpha."""
    stage = Usd.Stage.CreateNew(path)
    UsdGeom.SetStageUpAxis(stage, up_axis)
    UsdGeom.SetStageMetersPerUnit(stage, meters_per_unit)
    world = UsdGeom.Xform.Define(stage, f"/{root}")
    stage.SetDefaultPrim(world.GetPrim())
    m = UsdGeom.Mesh.Define(stage, f"/{root}/{mesh}")
    m.CreateFaceVertexCountsAttr(Vt.IntArray([int(c) for c in counts]))
    m.CreateFaceVertexIndicesAttr(Vt.IntArray([int(i) for i in indices]))
    pts_attr = m.CreatePointsAttr()
    if time_samples:
        for t, p in time_samples.items():
            pts_attr.Set(Vt.Vec3fArray.FromNumpy(np.asarray(p, dtype=np.float32)), Usd.TimeCode(t))
    else:
        pts_attr.Set(Vt.Vec3fArray.FromNumpy(np.asarray(points, dtype=np.float32)))
    if uv_values is not None:
        pv = UsdGeom.PrimvarsAPI(m).CreatePrimvar(uv_name, Sdf.ValueTypeNames.TexCoord2fArray, interpolation)
        pv.Set(Vt.Vec2fArray.FromNumpy(np.asarray(uv_values, dtype=np.float32)))
        if uv_indices is not None:
            pv.SetIndices(Vt.IntArray([int(i) for i in uv_indices]))
    for name in extra_meshes:
        e = UsdGeom.Mesh.Define(stage, f"/{root}/{name}")
        e.CreatePointsAttr(Vt.Vec3fArray.FromNumpy(np.asarray(points, dtype=np.float32)))
    if texture:
        mat = UsdShade.Material.Define(stage, f"/{root}/Looks/M")
        surf = UsdShade.Shader.Define(stage, f"/{root}/Looks/M/Surface")
        surf.CreateIdAttr("UsdPreviewSurface")
        tex = UsdShade.Shader.Define(stage, f"/{root}/Looks/M/Tex")
        tex.CreateIdAttr("UsdUVTexture")
        rel = os.path.relpath(texture, os.path.dirname(os.path.abspath(path)))
        tex.CreateInput("file", Sdf.ValueTypeNames.Asset).Set(Sdf.AssetPath("./" + rel))
        reader = UsdShade.Shader.Define(stage, f"/{root}/Looks/M/St")
        reader.CreateIdAttr("UsdPrimvarReader_float2")
        reader.CreateInput("varname", Sdf.ValueTypeNames.String).Set(uv_name)
        tex.CreateInput("st", Sdf.ValueTypeNames.Float2).ConnectToSource(reader.CreateOutput("result", Sdf.ValueTypeNames.Float2))
        surf.CreateInput("diffuseColor", Sdf.ValueTypeNames.Color3f).ConnectToSource(tex.CreateOutput("rgb", Sdf.ValueTypeNames.Float3))
        if opacity:
            surf.CreateInput("opacity", Sdf.ValueTypeNames.Float).ConnectToSource(tex.CreateOutput("a", Sdf.ValueTypeNames.Float))
        # other inputs: name -> a value, or (texture file, output[, scale, bias])
        for name, spec in (inputs or {}).items():
            colour = name.endswith("Color")
            vtype = Sdf.ValueTypeNames.Color3f if colour else Sdf.ValueTypeNames.Float
            if not isinstance(spec, tuple) or not isinstance(spec[0], str):
                surf.CreateInput(name, vtype).Set(Gf.Vec3f(*spec) if colour else float(spec))
                continue
            file, output, *sb = spec
            t = UsdShade.Shader.Define(stage, f"/{root}/Looks/M/{name}_tex")
            t.CreateIdAttr("UsdUVTexture")
            t.CreateInput("file", Sdf.ValueTypeNames.Asset).Set(
                Sdf.AssetPath("./" + os.path.relpath(file, os.path.dirname(os.path.abspath(path)))))
            t.CreateInput("st", Sdf.ValueTypeNames.Float2).ConnectToSource(reader.GetOutput("result"))
            if sb:
                t.CreateInput("scale", Sdf.ValueTypeNames.Float4).Set(Gf.Vec4f(*sb[0]))
                t.CreateInput("bias", Sdf.ValueTypeNames.Float4).Set(Gf.Vec4f(*sb[1]))
            out_type = Sdf.ValueTypeNames.Float3 if output == "rgb" else Sdf.ValueTypeNames.Float
            surf.CreateInput(name, vtype).ConnectToSource(t.CreateOutput(output, out_type))
        mat.CreateSurfaceOutput().ConnectToSource(surf.CreateOutput("surface", Sdf.ValueTypeNames.Token))
        UsdShade.MaterialBindingAPI.Apply(m.GetPrim()).Bind(mat)
    stage.GetRootLayer().Save()
    return path


def write_texture(path: str, pixels: np.ndarray) -> str:
    """Straight colour (+ alpha) float pixels as a float EXR, or an 8-bit sRGB PNG."""
    if path.endswith(".exr"):
        image_write.write_exr(path, pixels, half=False, layout={1: "Y", 2: "YA", 3: "RGB", 4: "RGBA"}[pixels.shape[2]])
    else:
        image_write.write_png(path, pixels, linear=True)
    return path


def disc_mesh_pair(tmp: str, src_angle: float, tgt_angle: float, src_scale=0.8, tgt_scale=0.6, mirror=False,
                   size: int = 128, n: int = 8, quads: bool = True, src_phase=0.0, tgt_phase=0.37,
                   tgt_up="Y", tgt_mpu=1.0, uv_interp="faceVarying"):
    """A square grid mesh with two similar UV maps and analytic textures painted in UV space
    of each map. Returns (source layer, target layer, base uv (vertex), src uv, tgt uv)."""
    points, counts, indices, base = grid_mesh(n, n, quads=quads)
    su = similarity(base, src_angle, src_scale)
    tu = similarity(base, tgt_angle, tgt_scale, mirror=mirror)
    os.makedirs(tmp, exist_ok=True)
    st = write_texture(os.path.join(tmp, "src.exr"), analytic_image(size, src_phase))
    tt = write_texture(os.path.join(tmp, "tgt.exr"), analytic_image(size, tgt_phase))
    if uv_interp == "faceVarying":
        s_vals, s_idx, t_vals, t_idx = su, indices, tu, indices
    else:
        s_vals, s_idx, t_vals, t_idx = su, None, tu, None
    tpoints = points * 1.0 + np.array([0.0, 0.0, 0.5]) * points[:, :1]
    if tgt_up == "Z":
        tpoints = np.stack([tpoints[:, 0], -tpoints[:, 2], tpoints[:, 1]], axis=1)
    tpoints = tpoints / tgt_mpu
    s = write_mesh_layer(os.path.join(tmp, "src.usda"), points, counts, indices, s_vals, s_idx, uv_interp, st, root="Src")
    t = write_mesh_layer(os.path.join(tmp, "tgt.usda"), tpoints, counts, indices, t_vals, t_idx, uv_interp, tt, root="Tgt",
                         up_axis=tgt_up, meters_per_unit=tgt_mpu)
    return s, t, base, su, tu


def bind_box_to_document(box_layer: str, material: str, document: str, name: str = "box_look.mtlx") -> str:
    """The bundled box's layer ``box_layer`` (a copy) with its mesh bound to ``material`` of the
    MaterialX document ``document``, written beside it as ``name`` and referenced under
    /Box/Mtlx as real assets do (``references = @look.mtlx@</MaterialX/Materials>``)."""
    with open(os.path.join(os.path.dirname(box_layer), name), "w", encoding="utf-8") as f:
        f.write(document)
    text = open(box_layer, encoding="utf-8").read()
    assert "rel material:binding = </Box/Looks/Paint>" in text
    text = text.replace("rel material:binding = </Box/Looks/Paint>", f"rel material:binding = </Box/Mtlx/{material}>")
    head, tail = text.rsplit("}", 1)
    with open(box_layer, "w", encoding="utf-8") as f:
        f.write(head + f'    def Scope "Mtlx" (\n        prepend references = @./{name}@</MaterialX/Materials>\n'
                "    )\n    {\n    }\n}" + tail)
    return box_layer
