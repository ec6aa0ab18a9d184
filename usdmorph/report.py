"""What a morph says about itself: the shared map's line in the log, and the report that
``--report`` writes, ``--json`` prints and ``MorphResult.report`` holds (its keys are
documented in the README; ``options`` lists every option of the run by group)."""

from __future__ import annotations

import logging
import os

from ._version import __version__
from .model import Image, MeshData, SharedUV
from .udim import tile_files

log = logging.getLogger("usdmorph")


def log_shared_map(shared: SharedUV, uv_method: str) -> None:
    """One line of the shared map's figures, and a warning when it folds more than an input."""
    q = shared.quality
    inputs = q["inputs"]
    log.info("shared map: charts %d (mirrored %d, repaired %d); flipped %d, degenerate %d triangles, overlap %.4f%% "
             "(source map: %d flipped, %d degenerate; target map: %d, %d)", q["charts"], shared.mirrored_charts,
             shared.repaired_charts, shared.flipped, shared.degenerate, 100 * q["overlap"],
             inputs["source"]["flipped_triangles"], inputs["source"]["degenerate_triangles"],
             inputs["target"]["flipped_triangles"], inputs["target"]["degenerate_triangles"])
    best = min(inputs["source"]["flipped_triangles"], inputs["target"]["flipped_triangles"])
    if shared.flipped > best:
        log.warning("the shared UV map has %d flipped triangles, more than the better input map (%d): the texture "
                    "there will look smeared%s", shared.flipped, best,
                    "; --uv-method arap removes them" if uv_method == "rotate" else "")


def log_correspondence(figures: dict) -> None:
    """One line of a surface correspondence's figures, and warnings where it is weak."""
    if "by_mesh" in figures:  # mesh by mesh: one line each, then the whole
        for pair in figures["by_mesh"]:
            log.info("correspondence: %s onto %s covers %.1f%% of it, within %.2f%% (mean) of its diagonal",
                     pair["source"], pair["target"], 100 * pair["target_covered"], 100 * pair["target_to_end_mean"])
        log.info("correspondence, the whole asset: the end surface lies within %.2f%% (mean) / %.2f%% (p95) of the "
                 "target's diagonal, which it covers %.1f%% of; %d inverted triangles, %d straddling the target's seams",
                 100 * figures["target_to_end"]["mean"], 100 * figures["target_to_end"]["p95"],
                 100 * figures["target_covered"], figures["inverted_triangles"], figures.get("straddling_triangles", 0))
    else:
        _log_one(figures)
    for lm in figures.get("landmarks", ()):
        if lm["residual"] > 0.005:
            log.warning("landmark %s lands %.2f%% of the diagonal from its target", lm["name"], 100 * lm["residual"])
    tolerance = figures.get("end_tolerance")
    if tolerance is not None and figures["target_to_end"]["p99"] > tolerance:
        log.warning("the last frame is not the target everywhere: 1%% of the target's area lies farther than %.2f%% of "
                    "its diagonal from the end surface (max %.2f%%; --end-tolerance %g asks for %.2f%%): a detail the "
                    "source has too few vertices for, or a part it lacks", 100 * figures["target_to_end"]["p99"],
                    100 * figures["target_to_end"]["max"], tolerance, 100 * tolerance)
    if figures.get("inverted_area_share", figures["inverted_share"]) > 0.005:
        log.warning("%.1f%% of the end surface's area faces against the target's surface under it (inside out at the "
                    "end of the morph): add landmarks where the shapes differ",
                    100 * figures.get("inverted_area_share", figures["inverted_share"]))


def _log_one(figures: dict) -> None:
    a = figures["alignment"]
    log.info("correspondence: %s alignment (turned %.1f degrees, scaled %.4g), %d proxy nodes, %d steps; the end surface "
             "lies within %.2f%% (mean) / %.2f%% (p95) of the diagonal of the target, which it covers %.1f%% of; "
             "%d inverted triangles, %d straddling the target's seams", a["method"], a["rotation_degrees"], a["scale"],
             figures["proxy_nodes"], figures["iterations"], 100 * figures["target_to_end"]["mean"],
             100 * figures["target_to_end"]["p95"], 100 * figures["target_covered"], figures["inverted_triangles"],
             figures.get("straddling_triangles", 0))


def describe_input(mesh: MeshData, image: Image) -> dict:
    """What was read of one input: its layer, prim, read time, sizes, UVs, frame and texture;
    of a whole asset its meshes (``meshes``) and, where its faces wear several, its materials
    (``materials``)."""
    out = {
        "layer": mesh.layer,
        "prim": mesh.prim_path,
        "time": mesh.time,
        "points": int(len(mesh.points)),
        "faces": int(len(mesh.face_counts)),
        "uv_primvar": mesh.uv.name,
        "uv_interpolation": mesh.uv.interpolation,
        "up_axis": mesh.up_axis,
        "meters_per_unit": mesh.meters_per_unit,
        "frame_conversion": mesh.conversion or "none",
        "transform": [list(row) for row in mesh.transform] if mesh.transform else "identity",
        "transform_time": mesh.transform_time,
        "variants": {name: choice for name, choice in mesh.variants},
        "texture": {
            "file": mesh.texture.name if mesh.texture else image.path,
            "found_on": mesh.texture.origin if mesh.texture else "",
            "size": [image.width, image.height],
            "format": image.source_format,
            "decoded_as": image.source_color_space,
            "wrap": list(mesh.texture.wrap) if mesh.texture else [],
            "udim_tiles": [t for t, _ in mesh.texture.udim_tiles] if mesh.texture else [],
        },
    }
    if mesh.parts:
        out["meshes"] = [{"name": p.name, "prim": p.prim_path, "points": p.points[1] - p.points[0],
                          "faces": p.faces[1] - p.faces[0]} for p in mesh.parts]
    if mesh.looks:
        out["materials"] = [{"bound": look.binding, "faces": int(len(look.faces)), "colour": look.texture.origin}
                            for look in mesh.looks]
    return out


def log_parts(role: str, mesh: MeshData) -> None:
    """One line naming a whole asset's meshes and how many materials its faces wear."""
    if mesh.parts:
        names = [p.name for p in mesh.parts]
        log.info("%s: %d meshes (%s)%s", role, len(names), ", ".join(names[:6]) + (" ..." if len(names) > 6 else ""),
                 f", {len(mesh.looks)} materials" if mesh.looks else "")


def shared_map_report(shared: SharedUV, o) -> dict:
    """The shared map's part of the report (``o``: the run's ``SharedUVOptions``)."""
    inputs = shared.quality["inputs"]
    return {
        "method": o.uv_method,
        "blend": o.uv_blend,
        "rotation_degrees": shared.rotation_degrees,
        "flipped_triangles": shared.flipped,
        "degenerate_triangles": shared.degenerate,
        "source_map_flipped_triangles": inputs["source"]["flipped_triangles"],
        "source_map_degenerate_triangles": inputs["source"]["degenerate_triangles"],
        "target_map_flipped_triangles": inputs["target"]["flipped_triangles"],
        "target_map_degenerate_triangles": inputs["target"]["degenerate_triangles"],
        "quality": shared.quality,
        "interpolation": shared.interpolation,
        "values": int(len(shared.values)),
        "fit_scale": shared.fit_scale,
        "fit_offset": list(shared.fit_offset),
    }


def morph_report(output: str, inputs, decoded, shared, warped, textures, o, written: list[str]) -> dict:
    """The whole report of a finished morph (the pipeline adds ``timings_s`` and ``job_digest``)."""
    folder = os.path.join(os.path.dirname(os.path.abspath(output)), textures.folder[2:])
    t = o.textures
    return {
        "usdmorph": __version__,
        "output": output,
        "textures": written,
        "source": describe_input(inputs.source, decoded.source),
        "target": describe_input(inputs.match.target if inputs.match else inputs.target, decoded.target),
        "shared_uv": shared_map_report(shared.uv, o.shared_uv),
        "texture_size": [shared.size, shared.size],
        "udim_tiles": list(shared.used),
        "texel_coverage": round(shared.coverage.covered_fraction, 6),
        "filter": t.filter,
        "exr": {"half": decoded.half, "compression": t.compression, "tiled_mipmapped": t.tiled,
                "color_space": t.working_space, "channels": decoded.layout, "opacity_from_alpha": decoded.opacity},
        "material_inputs": {ch.name: {"source": ch.sources[0], "target": ch.sources[1],
                                      "files": [os.path.join(folder, f) for n in textures.inputs.get(ch.name, ())
                                                for f in tile_files(n, textures.used)]}
                            for ch in warped.extra},
        "frames": list(o.animation.frames),
        "fps": o.animation.fps,
        "triangles": int(len(inputs.tris.corners)),
        "options": o.report(),
    }

