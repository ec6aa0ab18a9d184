"""The output as plain data: everything the stage will hold (``StagePlan``, with the material
network's ``ShadingPlan``), built from what the morph made, before any pxr call. ``usd_write``
and ``usd_shade`` author exactly this; nothing is decided there.

Texture asset paths are relative to the output layer; provenance paths too.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np

from .._version import __version__
from ..channels import WORKING_SPACES
from ..material.keys import TextureSet

WORKING_SPACE = "lin_rec709"


@dataclass(frozen=True)
class InputShading:
    """One UsdPreviewSurface input besides diffuseColor (``material.inputs.Channel`` on its way out):
    the warped texture of each end ("" for a constant end, whose value is in ``values``) and the
    fallback's keys (empty when both ends are constant: the input itself is then time-sampled)."""

    name: str
    mx_type: str  # "float" or "color3"
    colour: bool  # colour-managed (emissiveColor, specularColor) or data
    source_texture: str
    target_texture: str
    values: tuple
    fallback_keys: tuple[tuple[float, float, str], ...] = ()


@dataclass(frozen=True)
class ShadingPlan:
    """What the network needs to know: texture asset paths relative to the output layer."""

    source_texture: str
    target_texture: str
    fallback_keys: tuple[tuple[float, float, str], ...]  # (time, blend weight, asset path)
    start: float
    end: float
    material_interface: bool = False
    uv_primvar: str = "st"
    color_space: str = WORKING_SPACE  # MaterialX colorspace of the warped EXRs
    usd_color_space: str = "lin_rec709_scene"  # the same, as a USD ColorSpaceAPI name
    channels: str = "RGB"  # the EXRs' layout: Y, YA, RGB or RGBA (straight colour)
    opacity: bool = False  # the surface's opacity is the textures' alpha
    inputs: tuple[InputShading, ...] = ()  # the surface's other morphed inputs
    udim_tiles: tuple[int, ...] = ()  # the texture paths hold <UDIM> and these tiles exist


@dataclass(frozen=True)
class StagePlan:
    """Everything the output stage holds, as plain data."""

    root_name: str
    mesh_name: str
    source_points: np.ndarray  # (n, 3) float64, at START
    target_points: np.ndarray  # (n, 3) float64, at END (already in the source's frame)
    face_counts: np.ndarray
    face_indices: np.ndarray
    orientation: str
    subdivision_scheme: str
    st_values: np.ndarray  # (k, 2)
    st_indices: np.ndarray | None  # (c,) or None when not indexed
    st_interpolation: str
    start: float
    end: float
    fps: float
    up_axis: str
    meters_per_unit: float
    shading: ShadingPlan
    provenance: dict[str, object]
    #: (time, (n, 3) points) at every kept frame of a non-linear path; () for the two samples
    #: source at START and target at END
    point_samples: tuple = ()
    encoding: str = "points"  # or "blendshape": UsdSkel blend shapes under a SkelRoot
    subsets: tuple = ()  # model.FaceSubset: the source mesh's, kept on the output mesh
    #: model.Part: a whole asset's meshes, one output mesh each (its name a path below the
    #: root); () for one mesh, named ``mesh_name``
    parts: tuple = ()

    def samples(self) -> tuple:
        """(time, points) of every points sample the stage holds."""
        return self.point_samples or ((self.start, self.source_points), (self.end, self.target_points))


def rel(path: str, start_dir: str) -> str:
    try:
        return os.path.relpath(os.path.abspath(path), start_dir).replace(os.sep, "/")
    except ValueError:  # another drive
        return os.path.abspath(path)


def rel_name(texture, start_dir: str) -> str:
    """A texture's name for the record: relative to the output when it is a plain file."""
    if texture.identifier and texture.identifier != texture.resolved:
        if "[" in texture.identifier:
            return texture.identifier  # inside a package: 'scene.usdz[tex.png]'
        return rel(texture.identifier, start_dir)  # a colour baked from its layer: the layer
    return rel(texture.resolved, start_dir)


def stage_plan(output: str, src, tgt, shared, textures: TextureSet, options, extra=(), path=()) -> StagePlan:
    """Everything the output stage holds. ``src`` and ``tgt``: the meshes (``model.MeshData``,
    the target already in the source's frame); ``shared``: the shared map (``model.SharedUV``);
    ``options``: the morph's ``MorphOptions``; ``extra``: the other morphed inputs."""
    out_dir = os.path.dirname(os.path.abspath(output))
    asset = textures.asset
    uv, anim = options.shared_uv, options.animation
    provenance = {
        "usdmorph:source:layer": rel(src.layer, out_dir),
        "usdmorph:source:primPath": src.prim_path,
        "usdmorph:source:texture": rel_name(src.texture, out_dir),
        "usdmorph:target:layer": rel(tgt.layer, out_dir),
        "usdmorph:target:primPath": tgt.prim_path,
        "usdmorph:target:texture": rel_name(tgt.texture, out_dir),
        # the variant selections the meshes were read under; written only where there are some,
        # so the outputs of inputs without variant sets are as before
        **{f"usdmorph:{role}:variants": [f"{name}={choice}" for name, choice in mesh.variants]
           for role, mesh in (("source", src), ("target", tgt)) if mesh.variants},
        "usdmorph:warped:sourceTexture": asset(textures.colour["source"]),
        "usdmorph:warped:targetTexture": asset(textures.colour["target"]),
        "usdmorph:uv:method": uv.uv_method,
        "usdmorph:uv:blend": float(uv.uv_blend),
        "usdmorph:uv:rotationDegrees": float(round(shared.rotation_degrees, 6)),
        "usdmorph:uv:flippedTriangles": int(shared.flipped),
        **quality_attributes(shared.quality),
        **correspondence_attributes(None),  # index; the pipeline adds a surface correspondence's figures
        "usdmorph:version": __version__,
    }
    start, end = anim.frames
    space = WORKING_SPACES[options.textures.working_space]
    shading = ShadingPlan(
        source_texture=asset(textures.colour["source"]),
        target_texture=asset(textures.colour["target"]),
        fallback_keys=tuple((t, w, asset(n)) for (t, w), n in zip(textures.keys, textures.key_names)),
        start=start, end=end, material_interface=anim.material_interface, uv_primvar=options.read.uv_primvar,
        color_space=space[1], usd_color_space=space[2], channels=textures.layout, opacity=textures.opacity,
        udim_tiles=textures.used, inputs=tuple(_input_shading(ch, textures) for ch in extra),
    )
    indexed = shared.interpolation == "faceVarying"
    return StagePlan(
        root_name=prim_name(os.path.splitext(os.path.basename(output))[0]),
        mesh_name=src.prim_path.rsplit("/", 1)[-1],
        source_points=src.points, target_points=tgt.points,
        face_counts=src.face_counts, face_indices=src.face_indices,
        orientation=src.orientation, subdivision_scheme=src.subdivision_scheme,
        st_values=shared.values, st_indices=shared.corner_index if indexed else None,
        st_interpolation=shared.interpolation, start=start, end=end, fps=anim.fps,
        up_axis=src.up_axis, meters_per_unit=src.meters_per_unit, shading=shading, provenance=provenance,
        subsets=tuple(getattr(src, "subsets", ())), parts=tuple(getattr(src, "parts", ())),
        point_samples=tuple(path), encoding=anim.encoding,
    )


def _input_shading(ch, textures: TextureSet) -> InputShading:
    """One other input's part of the network: its end textures ("" for a constant end) and keys."""
    files = textures.inputs.get(ch.name, ())
    asset = textures.asset
    return InputShading(name=ch.name, mx_type=ch.mx_type, colour=ch.kind == "colour",
                        source_texture=asset(files[0]) if ch.pixels[0] is not None else "",
                        target_texture=asset(files[-1]) if ch.pixels[1] is not None else "",
                        values=ch.values,
                        fallback_keys=tuple((t, w, asset(n)) for (t, w), n in zip(textures.keys, files))
                        if ch.textured else ())


def quality_attributes(q: dict) -> dict:
    """The shared map's quality report as TextureMorphAPI attributes (None: not measured)."""
    def p95(role, kind):
        return q["inputs"][role]["distortion"][kind]["p95"]

    values = {
        "usdmorph:uv:charts": int(q["charts"]),
        "usdmorph:uv:degenerateTriangles": int(q["degenerate_triangles"]),
        "usdmorph:uv:overlap": float(q["overlap"]),
        "usdmorph:uv:spaceUsed": float(q["space_used"]),
        "usdmorph:uv:repairedCharts": int(q.get("repaired_charts", {}).get("count", 0)),
        "usdmorph:uv:mirroredCharts": int(q.get("mirrored_charts", 0)),
        "usdmorph:uv:source:angleDistortionP95": p95("source", "angle"),
        "usdmorph:uv:source:areaDistortionP95": p95("source", "area"),
        "usdmorph:uv:source:densityRetained": q["inputs"]["source"]["texel_density_retained"]["mean"],
        "usdmorph:uv:target:angleDistortionP95": p95("target", "angle"),
        "usdmorph:uv:target:areaDistortionP95": p95("target", "area"),
        "usdmorph:uv:target:densityRetained": q["inputs"]["target"]["texel_density_retained"]["mean"],
    }
    return {k: (float(v) if isinstance(v, float) else v) for k, v in values.items() if v is not None}


def correspondence_attributes(figures: dict | None) -> dict:
    """A surface correspondence's method and main figures as TextureMorphAPI attributes."""
    if not figures:
        return {"usdmorph:correspondence:method": "index", "usdmorph:correspondence:alignment": "none"}
    residuals = [lm["residual"] for lm in figures.get("landmarks", ())]
    return {
        "usdmorph:correspondence:method": "surface",
        "usdmorph:correspondence:alignment": figures["alignment"]["method"],
        "usdmorph:correspondence:landmarks": len(residuals),
        "usdmorph:correspondence:landmarkResidualMax": float(max(residuals, default=0.0)),
        "usdmorph:correspondence:targetToEndMean": float(figures["target_to_end"]["mean"]),
        "usdmorph:correspondence:targetToEndP95": float(figures["target_to_end"]["p95"]),
        "usdmorph:correspondence:targetCovered": float(min(figures["target_covered"], 1.0)),
        "usdmorph:correspondence:invertedShare": float(figures["inverted_share"]),
    }


def prim_name(stem: str) -> str:
    name = "".join(c if (c.isalnum() and c.isascii()) or c == "_" else "_" for c in stem) or "Morph"
    return "_" + name if name[0].isdigit() else name
