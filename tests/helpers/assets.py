"""A whole asset built by construction: several meshes, a material per face through GeomSubsets
(a textured one, a constant one), a primvar-driven material, a guide mesh a render does not
show, and a variant set that recolours the constant material: every colour known exactly."""

from __future__ import annotations

import os

import numpy as np
from pxr import Gf, Sdf, Usd, UsdGeom, UsdShade, Vt

from .builders import analytic_image, grid_mesh, write_texture

#: the constant material's colour in each variant of the ``look`` set
PLAIN = {"red": (0.8, 0.1, 0.1), "blue": (0.1, 0.2, 0.8)}
#: the wheel's faces' displayColor (uniform), one per face of its 2 x 2 grid
WHEEL_COLOURS = np.array([[0.9, 0.8, 0.1], [0.1, 0.7, 0.3], [0.6, 0.2, 0.7], [0.3, 0.5, 0.9]])
#: each material's roughness (the textured one authors none: UsdPreviewSurface's default 0.5)
ROUGHNESS = {"Plain": 0.2, "Painted": 0.5, "Wheel": 0.7}
#: the body's faces (a 4 x 4 grid) the textured material is bound to; the others are Plain
PAINTED_FACES = np.arange(8)
TEXTURE_SIZE = 64


def _material(stage, path: str, colour=None, texture: str | None = None, roughness: float | None = None,
              primvar: str | None = None) -> UsdShade.Material:
    mat = UsdShade.Material.Define(stage, path)
    surf = UsdShade.Shader.Define(stage, f"{path}/Surface")
    surf.CreateIdAttr("UsdPreviewSurface")
    mat.CreateSurfaceOutput().ConnectToSource(surf.ConnectableAPI(), "surface")
    diffuse = surf.CreateInput("diffuseColor", Sdf.ValueTypeNames.Color3f)
    if roughness is not None:
        surf.CreateInput("roughness", Sdf.ValueTypeNames.Float).Set(roughness)
    if colour is not None:
        diffuse.Set(Gf.Vec3f(*colour))
    if texture:
        tex = UsdShade.Shader.Define(stage, f"{path}/Tex")
        tex.CreateIdAttr("UsdUVTexture")
        tex.CreateInput("file", Sdf.ValueTypeNames.Asset).Set(Sdf.AssetPath(texture))
        reader = UsdShade.Shader.Define(stage, f"{path}/St")
        reader.CreateIdAttr("UsdPrimvarReader_float2")
        reader.CreateInput("varname", Sdf.ValueTypeNames.Token).Set("st")
        tex.CreateInput("st", Sdf.ValueTypeNames.Float2).ConnectToSource(reader.ConnectableAPI(), "result")
        diffuse.ConnectToSource(tex.ConnectableAPI(), "rgb")
    if primvar:
        reader = UsdShade.Shader.Define(stage, f"{path}/Colour")
        reader.CreateIdAttr("UsdPrimvarReader_float3")
        reader.CreateInput("varname", Sdf.ValueTypeNames.Token).Set(primvar)
        diffuse.ConnectToSource(reader.ConnectableAPI(), "result")
    return mat


def _grid(stage, path: str, n: int, offset) -> UsdGeom.Mesh:
    p, c, i, uv = grid_mesh(n, n)
    mesh = UsdGeom.Mesh.Define(stage, path)
    mesh.CreatePointsAttr(Vt.Vec3fArray.FromNumpy((p + np.asarray(offset)).astype(np.float32)))
    mesh.CreateFaceVertexCountsAttr(Vt.IntArray([int(v) for v in c]))
    mesh.CreateFaceVertexIndicesAttr(Vt.IntArray([int(v) for v in i]))
    mesh.CreateSubdivisionSchemeAttr("none")
    pv = UsdGeom.PrimvarsAPI(mesh).CreatePrimvar("st", Sdf.ValueTypeNames.TexCoord2fArray, UsdGeom.Tokens.vertex)
    pv.Set(Vt.Vec2fArray.FromNumpy(uv.astype(np.float32)))
    return mesh


def _new_asset(folder: str, name: str):
    """(path, stage, /Asset) of a new Y-up layer in ``folder`` with the analytic painted.exr beside it."""
    os.makedirs(folder, exist_ok=True)
    write_texture(os.path.join(folder, "painted.exr"), analytic_image(TEXTURE_SIZE))
    path = os.path.join(folder, name)
    stage = Usd.Stage.CreateNew(path)
    UsdGeom.SetStageUpAxis(stage, "Y")
    root = UsdGeom.Xform.Define(stage, "/Asset")
    stage.SetDefaultPrim(root.GetPrim())
    return path, stage, root


def write_asset(folder: str, name: str = "asset.usda", wheel_at=(2.0, 0.0, 0.5), bend: float = 0.0) -> str:
    """The asset (module docstring) at ``folder/name``: /Asset/Body (4 x 4 quads, faces
    ``PAINTED_FACES`` textured with ``analytic_image``, the rest the constant ``PLAIN`` colour
    of the ``look`` variant), /Asset/Wheel/geo (2 x 2 quads, moved by its Xform to ``wheel_at``,
    coloured by a uniform displayColor), /Asset/Guide (purpose guide). ``bend`` lifts the body's
    points by bend * x² (a known deformation for a target)."""
    path, stage, root = _new_asset(folder, name)
    body = _grid(stage, "/Asset/Body", 4, (0.0, 0.0, 0.0))
    if bend:
        p = np.asarray(body.GetPointsAttr().Get(), dtype=np.float64)
        p[:, 2] += bend * p[:, 0] ** 2
        body.GetPointsAttr().Set(Vt.Vec3fArray.FromNumpy(p.astype(np.float32)))
    painted = _material(stage, "/Asset/Looks/Painted", texture="./painted.exr")
    # the colour only in the variants: an opinion outside them would be stronger than theirs
    plain = _material(stage, "/Asset/Looks/Plain", roughness=ROUGHNESS["Plain"])
    for subset_name, faces, mat in (("painted", PAINTED_FACES, painted),
                                    ("plain", np.setdiff1d(np.arange(16), PAINTED_FACES), plain)):
        subset = UsdGeom.Subset.CreateGeomSubset(body, subset_name, UsdGeom.Tokens.face,
                                                 Vt.IntArray([int(f) for f in faces]), UsdShade.Tokens.materialBind)
        UsdShade.MaterialBindingAPI.Apply(subset.GetPrim()).Bind(mat)
    UsdGeom.Subset.SetFamilyType(body, UsdShade.Tokens.materialBind, UsdGeom.Tokens.partition)
    wheel_xf = UsdGeom.Xform.Define(stage, "/Asset/Wheel")
    wheel_xf.AddTranslateOp().Set(Gf.Vec3d(*wheel_at))
    wheel = _grid(stage, "/Asset/Wheel/geo", 2, (0.0, 0.0, 0.0))
    UsdGeom.PrimvarsAPI(wheel).CreatePrimvar("displayColor", Sdf.ValueTypeNames.Color3fArray,
                                             UsdGeom.Tokens.uniform).Set(
        Vt.Vec3fArray.FromNumpy(WHEEL_COLOURS.astype(np.float32)))
    dots = _material(stage, "/Asset/Looks/Wheel", primvar="displayColor", roughness=ROUGHNESS["Wheel"])
    UsdShade.MaterialBindingAPI.Apply(wheel.GetPrim()).Bind(dots)
    guide = _grid(stage, "/Asset/Guide", 1, (0.0, 3.0, 0.0))
    UsdGeom.Imageable(guide).CreatePurposeAttr(UsdGeom.Tokens.guide)
    vset = root.GetPrim().GetVariantSets().AddVariantSet("look")
    for variant, colour in PLAIN.items():
        vset.AddVariant(variant)
        vset.SetVariantSelection(variant)
        with vset.GetVariantEditContext():
            UsdShade.Shader(stage.GetPrimAtPath("/Asset/Looks/Plain/Surface")).GetInput("diffuseColor").Set(Gf.Vec3f(*colour))
    vset.SetVariantSelection("red")
    stage.GetRootLayer().Save()
    return path


def expected_colour(part: str, face: np.ndarray, uv: np.ndarray, look: str = "red") -> np.ndarray:
    """(k, 3) the linear colour a renderer shows on face ``face`` (k,) of ``part`` ("Body" or
    "Wheel/geo") at the mesh's own ``uv`` (k, 2)."""
    from .fidelity import bilinear

    if part == "Wheel/geo":
        return WHEEL_COLOURS[face]
    out = np.tile(np.asarray(PLAIN[look], dtype=np.float64), (len(face), 1))
    painted = np.isin(face, PAINTED_FACES)
    out[painted] = bilinear(analytic_image(TEXTURE_SIZE).astype(np.float64), uv[painted])
    return out


def expected_roughness(part: str, face: np.ndarray) -> np.ndarray:
    if part == "Wheel/geo":
        return np.full(len(face), ROUGHNESS["Wheel"])
    return np.where(np.isin(face, PAINTED_FACES), ROUGHNESS["Painted"], ROUGHNESS["Plain"])


#: the transformed texture's UsdTransform2d and UsdUVTexture scale / bias (``write_transformed``)
TRANSFORM2D = {"scale": (2.0, 1.5), "rotation": 30.0, "translation": (0.1, 0.25)}
COLOUR_SCALE, COLOUR_BIAS = (0.5, 0.75, 1.0, 1.0), (0.1, 0.0, 0.05, 0.0)


def write_transformed(folder: str, name: str = "transformed.usda") -> str:
    """One 4 x 4 grid whose colour texture is read through a UsdTransform2d (``TRANSFORM2D``) and
    a UsdUVTexture scale and bias (``COLOUR_SCALE``, ``COLOUR_BIAS``), wrapping (repeat)."""
    path, stage, root = _new_asset(folder, name)
    mesh = _grid(stage, "/Asset/Body", 4, (0.0, 0.0, 0.0))
    mat = _material(stage, "/Asset/Looks/Painted", texture="./painted.exr")
    tex = UsdShade.Shader(stage.GetPrimAtPath("/Asset/Looks/Painted/Tex"))
    tex.CreateInput("scale", Sdf.ValueTypeNames.Float4).Set(Gf.Vec4f(*COLOUR_SCALE))
    tex.CreateInput("bias", Sdf.ValueTypeNames.Float4).Set(Gf.Vec4f(*COLOUR_BIAS))
    xf = UsdShade.Shader.Define(stage, "/Asset/Looks/Painted/Place")
    xf.CreateIdAttr("UsdTransform2d")
    xf.CreateInput("scale", Sdf.ValueTypeNames.Float2).Set(Gf.Vec2f(*TRANSFORM2D["scale"]))
    xf.CreateInput("rotation", Sdf.ValueTypeNames.Float).Set(TRANSFORM2D["rotation"])
    xf.CreateInput("translation", Sdf.ValueTypeNames.Float2).Set(Gf.Vec2f(*TRANSFORM2D["translation"]))
    reader = UsdShade.Shader(stage.GetPrimAtPath("/Asset/Looks/Painted/St"))
    xf.CreateInput("in", Sdf.ValueTypeNames.Float2).ConnectToSource(reader.ConnectableAPI(), "result")
    tex.GetInput("st").ConnectToSource(xf.ConnectableAPI(), "result")
    UsdShade.MaterialBindingAPI.Apply(mesh.GetPrim()).Bind(mat)
    stage.GetRootLayer().Save()
    return path


def expected_transformed(uv: np.ndarray) -> np.ndarray:
    """(k, 3) what a renderer shows at the mesh's own ``uv`` (k, 2) of ``write_transformed``'s
    mesh: the texture at the transformed st (wrapping), times the scale, plus the bias."""
    from .fidelity import bilinear

    s, a = np.asarray(TRANSFORM2D["scale"]), np.radians(TRANSFORM2D["rotation"])
    rot = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])  # counter-clockwise
    st = (uv * s) @ rot.T + np.asarray(TRANSFORM2D["translation"])
    image = analytic_image(TEXTURE_SIZE).astype(np.float64)
    tiled = np.concatenate([np.concatenate([image] * 3, axis=1)] * 3, axis=0)  # repeat, as the texture wraps
    colour = bilinear(tiled, (np.mod(st, 1.0) + 1.0) / 3.0)
    return colour * np.asarray(COLOUR_SCALE[:3]) + np.asarray(COLOUR_BIAS[:3])
