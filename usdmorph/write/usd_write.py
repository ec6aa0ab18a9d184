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


def _skeleton(stage: Usd.Stage, root: Usd.Prim, plan: StagePlan) -> tuple[UsdSkel.Skeleton, list[str]]:
    """The one-joint skeleton at rest and its animation of the blend shapes' weights: hat-shaped,
    1 at its sample's time and 0 at its neighbours', authored at every sample's time, so UsdSkel
    (and clients that drop inbetweens, Blender's importer among them) play the same
    piecewise-linear path; a linear morph is one shape whose weight goes 0 -> 1. Returns the
    skeleton and the shapes' names (every mesh has shapes of these names)."""
    samples = plan.samples()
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
    return skel, names


def _blend_shapes(stage: Usd.Stage, skeleton, mesh: UsdGeom.Mesh, samples) -> None:
    """The path as UsdSkel blend shapes on ``mesh``: it holds the first sample's points; one
    BlendShape per sample after the first (offsets = that sample - the first), bound to the
    skeleton ``skeleton()`` gives ((skeleton, shape names): a one-joint skeleton at rest carries
    the animation, as UsdSkel's binding wants)."""
    source = np.ascontiguousarray(samples[0][1], dtype=np.float32)
    mesh.GetPointsAttr().Set(Vt.Vec3fArray.FromNumpy(source))
    every = np.concatenate([np.asarray(p, dtype=np.float32) for _t, p in samples])
    mesh.GetExtentAttr().Set(_extent(every))  # the extent over the whole morph
    skel, names = skeleton()
    identity = Gf.Matrix4d(1.0)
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


def _pieces(plan: StagePlan) -> list[tuple]:
    """(path below the root, points range, faces range, corners range, subdivision scheme,
    subsets) of every output mesh: one per part of a whole asset, else the one mesh."""
    if plan.parts:
        return [(p.name, p.points, p.faces, p.corners, p.subdivision_scheme, p.subsets) for p in plan.parts]
    return [(plan.mesh_name, (0, len(plan.source_points)), (0, len(plan.face_counts)), (0, len(plan.face_indices)),
             plan.subdivision_scheme, plan.subsets)]


def _define_mesh(stage: Usd.Stage, root: Usd.Prim, name: str) -> UsdGeom.Mesh:
    """The mesh at ``name`` (a path below the root), its ancestors defined as Xforms."""
    path = root.GetPath()
    steps = [prim_name_part(s) for s in name.split("/") if s]
    for step in steps[:-1]:
        path = path.AppendChild(step)
        if not stage.GetPrimAtPath(path):
            UsdGeom.Xform.Define(stage, path)
    return UsdGeom.Mesh.Define(stage, path.AppendChild(steps[-1]))


def prim_name_part(name: str) -> str:
    """A valid prim name for one step of a part's path."""
    return name if Sdf.Path.IsValidIdentifier(name) else Tf.MakeValidIdentifier(name)


def author_stage(stage: Usd.Stage, plan: StagePlan) -> Usd.Prim:
    """Author ``plan`` into an empty ``stage``; returns the (first) mesh prim."""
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
    made: list = []

    def skeleton():  # made once, after the first mesh's points (the order of 0.6's single-mesh outputs)
        if not made:
            made.append(_skeleton(stage, root.GetPrim(), plan))
        return made[0]

    st_indices = plan.st_indices if plan.st_indices is not None else np.arange(len(plan.face_indices))
    meshes = []
    for name, (p0, p1), (f0, f1), (c0, c1), scheme, subsets in _pieces(plan):
        mesh = _define_mesh(stage, root.GetPrim(), name)
        mesh.CreateFaceVertexCountsAttr(Vt.IntArray.FromNumpy(plan.face_counts[f0:f1].astype(np.int32)))
        mesh.CreateFaceVertexIndicesAttr(Vt.IntArray.FromNumpy((plan.face_indices[c0:c1] - p0).astype(np.int32)))
        mesh.CreateOrientationAttr(plan.orientation)
        mesh.CreateSubdivisionSchemeAttr(scheme)
        points = mesh.CreatePointsAttr()
        extent = mesh.CreateExtentAttr()
        samples = [(t, pts[p0:p1]) for t, pts in plan.samples()]
        if plan.encoding == "blendshape":
            _blend_shapes(stage, skeleton, mesh, samples)
        else:
            # linear: two samples, USD's interpolation gives (1-w) V0 + w V1 in between (thesis eq. 3.12);
            # a rotation-aware path: a sample at every kept frame, linear between them
            for time, pts in samples:
                points.Set(Vt.Vec3fArray.FromNumpy(np.ascontiguousarray(pts, dtype=np.float32)), Usd.TimeCode(time))
                extent.Set(_extent(pts.astype(np.float32)), Usd.TimeCode(time))
        st = UsdGeom.PrimvarsAPI(mesh).CreatePrimvar(
            plan.shading.uv_primvar, Sdf.ValueTypeNames.TexCoord2fArray, plan.st_interpolation
        )
        if plan.parts:  # the part's own values, indexed from 0
            used, local = np.unique(st_indices[c0:c1], return_inverse=True)
            values, indices = plan.st_values[used], local
        else:
            values, indices = plan.st_values, plan.st_indices
        st.Set(Vt.Vec2fArray.FromNumpy(np.ascontiguousarray(values, dtype=np.float32)))
        if indices is not None:
            st.SetIndices(Vt.IntArray.FromNumpy(np.asarray(indices).astype(np.int32)))
        meshes.append((mesh, subsets))
    looks = UsdGeom.Scope.Define(stage, root.GetPath().AppendChild("Looks"))
    material = build_material(stage, looks.GetPath().AppendChild("MorphMaterial"), plan.shading)
    for mesh, subsets in meshes:
        UsdShade.MaterialBindingAPI.Apply(mesh.GetPrim()).Bind(material)
        _subsets(mesh, material, subsets)
        schema.apply_texture_morph_api(mesh.GetPrim(), plan.provenance)
    return meshes[0][0].GetPrim()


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


def verify_stage(path: str, expect_samples: int = 2, texture_dir: str | None = None, expect_meshes: int = 1) -> None:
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
    if len(meshes) != expect_meshes or any(UsdGeom.Mesh(m).GetPointsAttr().GetNumTimeSamples() != expect_samples
                                            for m in meshes):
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

