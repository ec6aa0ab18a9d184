"""pxr boundary out: author the morph stage (mesh, time samples, shared st, material)."""

from __future__ import annotations

import os

import numpy as np
from pxr import Gf, Sdf, Tf, Usd, UsdGeom, UsdShade, UsdUtils, Vt

from ..errors import WriteError, exception_text, quote_path
from . import schema
from .plan import StagePlan
from .usd_shade import build_material


def _extent(points: np.ndarray) -> Vt.Vec3fArray:
    lo, hi = points.min(axis=0), points.max(axis=0)
    return Vt.Vec3fArray([Gf.Vec3f(*map(float, lo)), Gf.Vec3f(*map(float, hi))])


def author_stage(stage: Usd.Stage, plan: StagePlan) -> Usd.Prim:
    """Author ``plan`` into an empty ``stage``; returns the mesh prim."""
    stage.SetStartTimeCode(plan.start)
    stage.SetEndTimeCode(plan.end)
    stage.SetTimeCodesPerSecond(plan.fps)
    stage.SetFramesPerSecond(plan.fps)
    UsdGeom.SetStageUpAxis(stage, plan.up_axis)
    UsdGeom.SetStageMetersPerUnit(stage, plan.meters_per_unit)

    root = UsdGeom.Xform.Define(stage, Sdf.Path.absoluteRootPath.AppendChild(plan.root_name))
    stage.SetDefaultPrim(root.GetPrim())
    Usd.ModelAPI(root).SetKind("component")
    mesh = UsdGeom.Mesh.Define(stage, root.GetPath().AppendChild(plan.mesh_name))
    mesh.CreateFaceVertexCountsAttr(Vt.IntArray.FromNumpy(plan.face_counts.astype(np.int32)))
    mesh.CreateFaceVertexIndicesAttr(Vt.IntArray.FromNumpy(plan.face_indices.astype(np.int32)))
    mesh.CreateOrientationAttr(plan.orientation)
    mesh.CreateSubdivisionSchemeAttr(plan.subdivision_scheme)
    points = mesh.CreatePointsAttr()
    extent = mesh.CreateExtentAttr()
    # linear: two samples, USD's interpolation gives (1-w) V0 + w V1 in between (thesis eq. 3.12);
    # a rotation-aware path: a sample at every kept frame, linear between them
    for time, pts in plan.samples():
        points.Set(Vt.Vec3fArray.FromNumpy(np.ascontiguousarray(pts, dtype=np.float32)), Usd.TimeCode(time))
        extent.Set(_extent(pts.astype(np.float32)), Usd.TimeCode(time))

    st = UsdGeom.PrimvarsAPI(mesh).CreatePrimvar(
        plan.shading.uv_primvar, Sdf.ValueTypeNames.TexCoord2fArray, plan.st_interpolation
    )
    st.Set(Vt.Vec2fArray.FromNumpy(np.ascontiguousarray(plan.st_values, dtype=np.float32)))
    if plan.st_indices is not None:
        st.SetIndices(Vt.IntArray.FromNumpy(plan.st_indices.astype(np.int32)))

    looks = UsdGeom.Scope.Define(stage, root.GetPath().AppendChild("Looks"))
    material = build_material(stage, looks.GetPath().AppendChild("MorphMaterial"), plan.shading)
    binding = UsdShade.MaterialBindingAPI.Apply(mesh.GetPrim())
    binding.Bind(material)
    schema.apply_texture_morph_api(mesh.GetPrim(), plan.provenance)
    return mesh.GetPrim()


def write_stage(path: str, plan: StagePlan) -> None:
    """Write the stage to ``path`` (a staging path: committing it is ``write/commit.py``'s job)."""
    schema.register()
    try:
        layer = Sdf.Layer.CreateNew(path)
        if layer is None:
            raise WriteError(f"cannot create {quote_path(path)}; check the folder is writable.")
        stage = Usd.Stage.Open(layer)
        author_stage(stage, plan)
        saved = layer.Save()
    except Tf.ErrorException as exc:
        # USD reports a full disk as a 'corrupt, possibly truncated' file or 'Could not close'
        raise WriteError(f"writing {quote_path(path)} failed ({exception_text(exc)}); the disk may be full or the file "
                         "size limited. The previous output is unchanged.") from None
    if not saved:
        raise WriteError(f"cannot write {quote_path(path)}; check free space and permissions.")
    del stage


def verify_stage(path: str, expect_samples: int = 2) -> None:
    """Re-open the written layer (anonymously: no stale registry cache) and check it holds a
    mesh with the expected ``points`` samples."""
    try:
        layer = Sdf.Layer.OpenAsAnonymous(path)
    except Exception as exc:  # noqa: BLE001
        raise WriteError(f"written stage {quote_path(path)} does not read back ({exc}); check the disk.") from None
    if layer is None:
        raise WriteError(f"written stage {quote_path(path)} does not read back; check the disk.")
    stage = Usd.Stage.Open(layer)
    meshes = [p for p in stage.Traverse() if p.IsA(UsdGeom.Mesh)]
    if len(meshes) != 1 or UsdGeom.Mesh(meshes[0]).GetPointsAttr().GetNumTimeSamples() != expect_samples:
        raise WriteError(f"written stage {quote_path(path)} is incomplete on read-back; check the disk.")
    _layers, _assets, unresolved = UsdUtils.ComputeAllDependencies(path)
    # the stage's own textures sit beside it in staging as they will beside the output; the
    # provenance's asset paths (the inputs) are relative to the output's folder, not staging's
    here = os.path.dirname(os.path.abspath(path)) + os.sep
    unresolved = [u for u in unresolved if os.path.abspath(u).startswith(here)]
    if unresolved:
        raise WriteError(f"written stage {quote_path(path)} names files that are not there ({', '.join(unresolved[:3])}); "
                         "check the disk.")

