"""pxr boundary out: author the morph stage (mesh, time samples, shared st, material)."""

from __future__ import annotations

import os

import numpy as np
from pxr import Gf, Sdf, Tf, Usd, UsdGeom, UsdShade, UsdSkel, Vt

from ..errors import WriteError, exception_text, quote_path
from ..udim import TILE_TOKEN
from . import schema
from .plan import StagePlan
from .usd_shade import build_material


def _extent(points: np.ndarray) -> Vt.Vec3fArray:
    lo, hi = points.min(axis=0), points.max(axis=0)
    return Vt.Vec3fArray([Gf.Vec3f(*map(float, lo)), Gf.Vec3f(*map(float, hi))])


def _blend_shapes(stage: Usd.Stage, root: Usd.Prim, mesh: UsdGeom.Mesh, plan: StagePlan) -> None:
    """The path as UsdSkel blend shapes: the mesh holds the source's points; one BlendShape per
    sample after the first (offsets = that sample - source) with hat-shaped weights, 1 at its
    time and 0 at its neighbours', authored at every sample's time, so UsdSkel (and clients that
    drop inbetweens, Blender's importer among them) play the same piecewise-linear path; a
    linear morph is one shape whose weight goes 0 -> 1. A one-joint skeleton at rest carries the
    animation, as UsdSkel's binding wants."""
    samples = plan.samples()
    source = np.ascontiguousarray(samples[0][1], dtype=np.float32)
    mesh.GetPointsAttr().Set(Vt.Vec3fArray.FromNumpy(source))
    every = np.concatenate([np.asarray(p, dtype=np.float32) for _t, p in samples])
    mesh.GetExtentAttr().Set(_extent(every))  # the extent over the whole morph
    skel = UsdSkel.Skeleton.Define(stage, root.GetPath().AppendChild("Skel"))
    identity = Gf.Matrix4d(1.0)
    skel.CreateJointsAttr(Vt.TokenArray(["root"]))
    skel.CreateBindTransformsAttr(Vt.Matrix4dArray([identity]))
    skel.CreateRestTransformsAttr(Vt.Matrix4dArray([identity]))
    anim = UsdSkel.Animation.Define(stage, skel.GetPath().AppendChild("Morph"))
    anim.CreateJointsAttr(Vt.TokenArray(["root"]))
    anim.CreateTranslationsAttr(Vt.Vec3fArray([Gf.Vec3f(0.0)]))
    anim.CreateRotationsAttr(Vt.QuatfArray([Gf.Quatf(1.0)]))
    anim.CreateScalesAttr(Vt.Vec3hArray([Gf.Vec3h(1.0)]))
    names = ["morph"] if len(samples) == 2 else [f"morph_{k:03d}" for k in range(1, len(samples))]
    anim.CreateBlendShapesAttr(Vt.TokenArray(names))
    weights = anim.CreateBlendShapeWeightsAttr()
    weights.Set(Vt.FloatArray([0.0] * len(names)))  # the source, for clients reading the default
    for j, (time, _p) in enumerate(samples):
        w = np.zeros(len(names), dtype=np.float32)
        if j:
            w[j - 1] = 1.0
        weights.Set(Vt.FloatArray.FromNumpy(w), Usd.TimeCode(time))
    UsdSkel.BindingAPI.Apply(skel.GetPrim()).CreateAnimationSourceRel().SetTargets([anim.GetPath()])
    binding = UsdSkel.BindingAPI.Apply(mesh.GetPrim())
    binding.CreateSkeletonRel().SetTargets([skel.GetPath()])
    binding.CreateJointIndicesPrimvar(constant=True, elementSize=1).Set(Vt.IntArray([0]))
    binding.CreateJointWeightsPrimvar(constant=True, elementSize=1).Set(Vt.FloatArray([1.0]))
    binding.CreateGeomBindTransformAttr(identity)
    binding.CreateBlendShapesAttr(Vt.TokenArray(names))
    targets = []
    for name, (_t, pts) in zip(names, samples[1:]):
        shape = UsdSkel.BlendShape.Define(stage, mesh.GetPath().AppendChild(name))
        offsets = np.ascontiguousarray(np.asarray(pts, dtype=np.float64) - samples[0][1], dtype=np.float32)
        shape.CreateOffsetsAttr(Vt.Vec3fArray.FromNumpy(offsets))
        targets.append(shape.GetPath())
    binding.CreateBlendShapeTargetsRel().SetTargets(targets)


def author_stage(stage: Usd.Stage, plan: StagePlan) -> Usd.Prim:
    """Author ``plan`` into an empty ``stage``; returns the mesh prim."""
    stage.SetStartTimeCode(plan.start)
    stage.SetEndTimeCode(plan.end)
    stage.SetTimeCodesPerSecond(plan.fps)
    stage.SetFramesPerSecond(plan.fps)
    UsdGeom.SetStageUpAxis(stage, plan.up_axis)
    UsdGeom.SetStageMetersPerUnit(stage, plan.meters_per_unit)

    root_path = Sdf.Path.absoluteRootPath.AppendChild(plan.root_name)
    root = UsdSkel.Root.Define(stage, root_path) if plan.encoding == "blendshape" else UsdGeom.Xform.Define(stage, root_path)
    stage.SetDefaultPrim(root.GetPrim())
    Usd.ModelAPI(root).SetKind("component")
    mesh = UsdGeom.Mesh.Define(stage, root.GetPath().AppendChild(plan.mesh_name))
    mesh.CreateFaceVertexCountsAttr(Vt.IntArray.FromNumpy(plan.face_counts.astype(np.int32)))
    mesh.CreateFaceVertexIndicesAttr(Vt.IntArray.FromNumpy(plan.face_indices.astype(np.int32)))
    mesh.CreateOrientationAttr(plan.orientation)
    mesh.CreateSubdivisionSchemeAttr(plan.subdivision_scheme)
    points = mesh.CreatePointsAttr()
    extent = mesh.CreateExtentAttr()
    if plan.encoding == "blendshape":
        _blend_shapes(stage, root.GetPrim(), mesh, plan)
    else:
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
    _subsets(mesh, material, plan.subsets)
    schema.apply_texture_morph_api(mesh.GetPrim(), plan.provenance)
    return mesh.GetPrim()


def _subsets(mesh: UsdGeom.Mesh, material: UsdShade.Material, subsets) -> None:
    """The source mesh's face GeomSubsets under the output mesh, names, families and faces kept
    (the output has the source's faces); a ``materialBind`` subset is bound to the morph's one
    material, as the mesh is, so every client draws every face with it."""
    families = {}
    for subset in subsets:
        made = UsdGeom.Subset.CreateGeomSubset(mesh, subset.name, UsdGeom.Tokens.face,
                                               Vt.IntArray.FromNumpy(np.asarray(subset.faces, dtype=np.int32)),
                                               subset.family or "")
        if subset.family:
            families[subset.family] = subset.family_type
        if subset.family == UsdShade.Tokens.materialBind:
            UsdShade.MaterialBindingAPI.Apply(made.GetPrim()).Bind(material)
    for family, family_type in families.items():
        UsdGeom.Subset.SetFamilyType(mesh, family, family_type)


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


def verify_stage(path: str, expect_samples: int = 2, texture_dir: str | None = None) -> None:
    """Re-open the written layer (anonymously: no stale registry cache) and check it holds a
    mesh with the expected ``points`` samples, and that every file it names inside
    ``texture_dir`` (its own textures' folder; default: the stage's folder) is there."""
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
    # the stage's own textures sit beside it in staging as they will beside the output; the
    # provenance's asset paths (the inputs) are relative to the output's folder, not staging's,
    # so only the files named inside the textures' folder are looked for
    here = os.path.dirname(os.path.abspath(path))
    own = os.path.abspath(texture_dir) if texture_dir else here
    unresolved = [a for a in named_assets(layer, here) if _inside(a, own) and not _exists(a)]
    if unresolved:
        raise WriteError(f"written stage {quote_path(path)} names files that are not there ({', '.join(unresolved[:3])}); "
                         "check the disk.")


def named_assets(layer: Sdf.Layer, folder: str) -> list[str]:
    """Every file ``layer`` names, anchored at ``folder`` (the layer's own: an anonymous layer
    has none): its sublayers, references and payloads, and the values (default and time
    samples) of its asset attributes. Read from the layer alone: unlike
    UsdUtils.ComputeAllDependencies, the USD files it names (the inputs, in the provenance)
    are not opened, which cost the verifier a parse of both inputs."""
    found = list(layer.GetCompositionAssetDependencies())
    kinds = (Sdf.ValueTypeNames.Asset, Sdf.ValueTypeNames.AssetArray)

    def visit(spec_path: Sdf.Path) -> None:
        if not spec_path.IsPropertyPath():
            return
        spec = layer.GetAttributeAtPath(spec_path)
        if spec is None or spec.typeName not in kinds:
            return
        values = [spec.default] + [layer.QueryTimeSample(spec_path, t) for t in layer.ListTimeSamplesForPath(spec_path)]
        for value in values:
            for asset in (value if spec.typeName == Sdf.ValueTypeNames.AssetArray and value is not None else [value]):
                if isinstance(asset, Sdf.AssetPath) and asset.path:
                    found.append(asset.path)

    layer.Traverse(Sdf.Path.absoluteRootPath, visit)
    return [os.path.normpath(a if os.path.isabs(a) else os.path.join(folder, a)) for a in found]


def _inside(path: str, folder: str) -> bool:
    return path.startswith(folder + os.sep)


def _exists(path: str) -> bool:
    """The file is there; for a UDIM pattern, at least one of its tiles."""
    if TILE_TOKEN not in path:
        return os.path.isfile(path)
    head, tail = path.split(TILE_TOKEN, 1)
    folder = os.path.dirname(head) or "."
    stem = os.path.basename(head)
    try:
        names = os.listdir(folder)
    except OSError:
        return False
    return any(n.startswith(stem) and n.endswith(tail) and n[len(stem):len(n) - len(tail)].isdigit() for n in names)

