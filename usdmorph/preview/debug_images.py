"""The pictures a person checks first (``--debug-images DIR``): the source, target and shared UV
maps drawn over their textures (flipped triangles red), the warped textures as written, and
each other textured input of the material warped."""

from __future__ import annotations

import os

from ..model import Image, MeshData, SharedUV
from ..write import image_write
from .pictures import display_rgb, draw_uv_layout, heat_over_uv, side_by_side


def write_debug_images(folder: str, src: MeshData, tgt: MeshData, src_img: Image, tgt_img: Image,
                       shared: SharedUV, tris, warped: dict, size: int = 512, extra=(), grids=None,
                       target_tris=None, match=None) -> list[str]:
    """The pictures a person checks first: the three UV layouts over their textures, the
    warped textures (with the shared map over them, and as written: ``<role>_warped.png``), and
    each other textured input of the material warped (``<input>_source.png``,
    ``<input>_target.png``; data inputs shown as stored, 0 black and 1 white). ``target_tris``:
    the target's own triangulation where its topology is not the source's. ``match``: a surface
    correspondence (``correspond.match.Match``), whose end surface's distance from the target is
    drawn over the source's map and the target's distance from the end surface over the
    target's (``correspondence_error.png``: black at 0, blue up to ``--end-tolerance``, yellow at
    twice it, red from five times on)."""
    os.makedirs(folder, exist_ok=True)
    grids = grids or {"source": 1.0, "target": 1.0}
    s_tri = src.uv.corners()[tris.corners] / grids["source"]  # a UDIM map drawn over its mosaic
    own = target_tris if target_tris is not None else tris
    t_tri = tgt.uv.corners()[own.corners] / grids["target"]
    u_tri = shared.corners()[tris.corners] / grids.get("shared", 1.0)  # UDIM tiles drawn side by side
    aspect = warped["source"].shape[1] / warped["source"].shape[0]
    s_val, u_val = (x[tris.corners] for x in (src.uv.corner_index, shared.corner_index))
    t_val = tgt.uv.corner_index[own.corners]
    pics = {
        "source_uv.png": draw_uv_layout(display_rgb(src_img.pixels, src_img.channels), s_tri, size, s_val,
                                        src_img.width / src_img.height),
        "target_uv.png": draw_uv_layout(display_rgb(tgt_img.pixels, tgt_img.channels), t_tri, size, t_val,
                                        tgt_img.width / tgt_img.height),
        "shared_uv_source.png": draw_uv_layout(display_rgb(warped["source"], src_img.channels, premultiplied=False), u_tri, size, u_val, aspect),
        "shared_uv_target.png": draw_uv_layout(display_rgb(warped["target"], tgt_img.channels, premultiplied=False), u_tri, size, u_val, aspect),
    }
    pics["uv_maps.png"] = side_by_side([pics["source_uv.png"], pics["target_uv.png"], pics["shared_uv_source.png"], pics["shared_uv_target.png"]])
    if match is not None and target_tris is not None:
        pics["correspondence_error.png"] = _error_maps(src, match, tris, s_tri, t_tri, size,
                                                       src_img.width / src_img.height, tgt_img.width / tgt_img.height)
    written = []
    for name, img in pics.items():
        path = os.path.join(folder, name)
        image_write.write_png(path, img)
        written.append(path)
    for role in ("source", "target"):  # the warped textures themselves, as written (UDIM tiles side by side)
        path = os.path.join(folder, f"{role}_warped.png")
        image_write.write_png(path, display_rgb(warped[role], src_img.channels, premultiplied=False))
        written.append(path)
    for ch in extra:
        for role, img in zip(("source", "target"), ch.pixels):
            if img is not None:
                path = os.path.join(folder, f"{ch.name}_{role}.png")
                image_write.write_png(path, img, linear=ch.kind == "colour")
                written.append(path)
    return written


def _error_maps(src: MeshData, match, tris, s_tri, t_tri, size: int, s_aspect: float, t_aspect: float):
    """The end surface's distance from the target over the source's map, beside the target's
    distance from the end surface over the target's (shares of the target's diagonal)."""
    from ..correspond.surface import Surface

    target = match.surface
    diag = max(target.diagonal, 1e-300)
    end = Surface(match.end, src.face_indices[tris.corners])
    tolerance = match.figures.get("end_tolerance", 0.002)
    left = heat_over_uv(s_tri, match.end[src.face_indices[tris.corners]],
                        lambda p: target.closest(p).distance / diag, tolerance, size, s_aspect)
    right = heat_over_uv(t_tri, target.points[target.tris], lambda p: end.closest(p).distance / diag, tolerance, size,
                         t_aspect)
    return side_by_side([left, right])
