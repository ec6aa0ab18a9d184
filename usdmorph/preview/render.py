"""Pictures of a morph: the stage rendered at several times into one contact sheet.

The renderer is Mitsuba 3 (``scalar_rgb``: the CPU, no display, no GPU). Each picture shades
the mesh at that time as the stage's MaterialX network says: the two warped images the mix
reads (per UDIM tile where it reads tiles), blended by the mix weight at that time
(``ND_mix``: bg (1 - w) + fg w), on a two-sided diffuse surface, masked by the alpha where the
opacity is the colour's alpha. The light is a uniform white sky of radiance 1, so a surface
that sees all of it (anything convex) renders as exactly its colour: what the tests check;
"studio" lighting adds a sun to show the shape, at the price of exact colours.
The camera frames the mesh over the whole morph, so the pictures line up.
"""

from __future__ import annotations

import logging
import math
import os

import numpy as np

from ..errors import InputError, OutputError, UsageError, quote_path
from ..files import atomic_path
from ..mesh import triangulate
from ..read import image_read
from ..runtime.isolate import run_isolated
from ..udim import udim_layout
from ..write import image_write

log = logging.getLogger("usdmorph")

VIEWS = {"front": (0.0, 0.0, 1.0), "side": (1.0, 0.0, 0.0), "top": (0.0, 1.0, 0.0), "three-quarter": (0.8, 0.45, 1.0)}
FOV_DEGREES = 35.0
GAP = 8  # white pixels between the pictures of the sheet
LABEL = 22  # rows of the label under each picture: its time, frame and mix weight


def _mitsuba():
    try:
        import mitsuba as mi
    except ImportError:
        raise UsageError("usdmorph preview renders with Mitsuba 3; pip install 'usdmorph[preview]' (or mitsuba).") from None
    mi.set_variant("scalar_rgb")
    return mi


def _texture(images: list) -> tuple[np.ndarray, np.ndarray]:
    """One image, or a UDIM set as a mosaic; (pixels, grid (columns, rows) st is divided by)."""
    if len(images) == 1 and images[0][0] == 0:
        return image_read.read_display_rgba(images[0][1], images[0][2]), np.array([1.0, 1.0])
    cols, rows = udim_layout([t for t, _f, _c in images])
    tiles = {t: image_read.read_display_rgba(f, c) for t, f, c in images}
    h, w = next(iter(tiles.values())).shape[:2]
    mosaic = np.zeros((rows * h, cols * w, 4), np.float32)
    for t, px in tiles.items():
        u, v = (t - 1001) % 10, (t - 1001) // 10
        mosaic[(rows - 1 - v) * h:(rows - v) * h, u * w:(u + 1) * w] = px
    return mosaic, np.array([float(cols), float(rows)])


def corner_normals(points: np.ndarray, tri_points: np.ndarray, crease_degrees: float = 40.0) -> np.ndarray:
    """(t, 3, 3) a normal per triangle corner: the area-weighted mean of the normals of the
    triangles around its point that turn less than ``crease_degrees`` from its own, so curved
    surfaces shade smooth and a box's edges stay sharp."""
    p = points[tri_points]
    n = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])  # twice the area, along the normal
    length = np.linalg.norm(n, axis=1, keepdims=True)
    unit = np.where(length > 0, n / np.where(length > 0, length, 1.0), 0.0)
    t = len(tri_points)
    corner_pt = tri_points.reshape(-1)
    corner_tri = np.repeat(np.arange(t), 3)
    order = np.argsort(corner_pt, kind="stable")
    pts_sorted = corner_pt[order]
    starts = np.searchsorted(pts_sorted, np.arange(len(points)))
    counts = np.searchsorted(pts_sorted, np.arange(len(points)), side="right") - starts
    # every (corner, triangle around the corner's point) pair
    per_corner = counts[corner_pt]
    corner_of_pair = np.repeat(np.arange(3 * t), per_corner)
    offset = np.arange(len(corner_of_pair)) - np.repeat(np.cumsum(per_corner) - per_corner, per_corner)
    other = corner_tri[order[starts[corner_pt][corner_of_pair] + offset]]
    own = corner_tri[corner_of_pair]
    keep = np.einsum("ij,ij->i", unit[own], unit[other]) >= np.cos(np.radians(crease_degrees))
    out = np.zeros((3 * t, 3))
    np.add.at(out, corner_of_pair[keep], n[other[keep]])
    norm = np.linalg.norm(out, axis=1, keepdims=True)
    out = np.where(norm > 0, out / np.where(norm > 0, norm, 1.0), np.repeat(unit, 3, axis=0))
    return out.reshape(t, 3, 3)


def _camera(all_points: np.ndarray, view: str, up_axis: str):
    """(origin, target, up) framing every point of every frame."""
    lo, hi = all_points.min(axis=0), all_points.max(axis=0)
    centre = (lo + hi) / 2
    radius = float(np.linalg.norm(all_points - centre, axis=1).max()) or 1.0
    d = np.array(VIEWS[view], dtype=np.float64)
    up = np.array([0.0, 1.0, 0.0])
    if up_axis == "Z":  # y up in the view table becomes z up
        d = np.array([d[0], -d[2], d[1]])
        up = np.array([0.0, 0.0, 1.0])
    d /= np.linalg.norm(d)
    if abs(float(d @ up)) > 0.99:  # looking straight down: any horizontal up
        up = np.array([0.0, 0.0, -1.0]) if up_axis == "Y" else np.array([0.0, 1.0, 0.0])
    distance = 1.08 * radius / math.sin(math.radians(FOV_DEGREES / 2))
    return centre + d * distance, centre, up


LIGHTING = ("sky", "studio")


def _lights(lighting: str, origin: np.ndarray, target: np.ndarray, up: np.ndarray) -> dict:
    """"sky": a uniform white sky of radiance 1 (a surface that sees all of it shows exactly its
    colour); "studio": a dimmer sky and a sun from above the camera's left shoulder, which shows
    the shape but not the exact colours."""
    if lighting == "sky":
        return {"sky": {"type": "constant", "radiance": {"type": "rgb", "value": 1.0}}}
    view = target - origin
    view /= np.linalg.norm(view)
    left = np.cross(up, -view)
    left /= np.linalg.norm(left)
    towards = -(0.6 * -view + 0.55 * up + 0.45 * left)  # the direction the sunlight travels
    return {"sky": {"type": "constant", "radiance": {"type": "rgb", "value": 0.45}},
            "sun": {"type": "directional", "direction": (towards / np.linalg.norm(towards)).tolist(),
                    "irradiance": {"type": "rgb", "value": 1.6}}}


def render_frames(scene: dict, size: int = 320, samples: int = 16, view: str = "three-quarter",
                  lighting: str = "sky", threads: int = 0) -> list[np.ndarray]:
    """Each frame of ``scene`` (``usd_scene.read_scene``) rendered: (size, size, 3) linear RGB;
    ``threads`` caps the renderer's pool (0: all cores)."""
    mi = _mitsuba()
    import drjit as dr

    if threads:
        dr.set_thread_count(int(threads))
    src, grid = _texture(scene["source_images"])
    tgt, grid_t = _texture(scene["target_images"])
    if src.shape != tgt.shape or not np.array_equal(grid, grid_t):
        raise InputError("the stage's two warped images differ in size or tiles; give a stage written by usdmorph morph.")
    tris = triangulate(scene["counts"])
    corners = tris.corners
    tri_points = scene["indices"][corners]
    if scene["orientation"] == "leftHanded":
        tri_points, corners = tri_points[:, ::-1], corners[:, ::-1]
    st = scene["st"]
    tri_st = (st[corners] if scene["st_interpolation"] == "faceVarying" else st[tri_points]) / grid
    t = len(corners)
    faces = np.arange(3 * t, dtype=np.uint32)
    all_points = np.concatenate([f["points"] for f in scene["frames"]])
    origin, target, up = _camera(all_points, view, scene["up_axis"])
    sensor = mi.load_dict({
        "type": "perspective", "fov": FOV_DEGREES,
        "to_world": mi.ScalarTransform4f().look_at(origin=origin.tolist(), target=target.tolist(), up=up.tolist()),
        "film": {"type": "hdrfilm", "width": size, "height": size, "rfilter": {"type": "box"}},
        "sampler": {"type": "independent", "sample_count": samples, "seed": 0},
    })
    pictures = []
    for frame in scene["frames"]:
        w = float(frame["weight"])
        colour = (1.0 - w) * src + w * tgt  # ND_mix
        mesh = mi.Mesh("morph", 3 * t, t, has_vertex_normals=True, has_vertex_texcoords=True)
        params = mi.traverse(mesh)
        pts = frame["points"]
        params["vertex_positions"] = dr.scalar.ArrayXf(pts[tri_points].reshape(-1).astype(np.float32))
        params["vertex_normals"] = dr.scalar.ArrayXf(corner_normals(pts, tri_points).reshape(-1).astype(np.float32))
        params["vertex_texcoords"] = dr.scalar.ArrayXf(tri_st.reshape(-1).astype(np.float32))
        params["faces"] = dr.scalar.ArrayXu(faces)
        params.update()
        # Mitsuba's bitmaps put v = 0 on their first row; USD's images have it on their last
        bitmap = {"type": "bitmap", "bitmap": mi.Bitmap(np.ascontiguousarray(colour[::-1, :, :3])), "raw": True,
                  "filter_type": "bilinear", "wrap_mode": "clamp"}
        bsdf = {"type": "twosided", "bsdf": {"type": "diffuse", "reflectance": bitmap}}
        if scene["alpha"]:
            opacity = {"type": "bitmap", "bitmap": mi.Bitmap(np.ascontiguousarray(colour[::-1, :, 3:4].repeat(3, axis=2))),
                       "raw": True, "filter_type": "bilinear", "wrap_mode": "clamp"}
            bsdf = {"type": "mask", "opacity": opacity, "bsdf": bsdf}
        mesh.set_bsdf(mi.load_dict(bsdf))
        world = mi.load_dict({"type": "scene", "integrator": {"type": "path", "max_depth": 4}, "sensor": sensor,
                              **_lights(lighting, origin, target, up), "morph": mesh})
        pictures.append(np.asarray(mi.render(world, spp=samples, seed=0), dtype=np.float32)[..., :3])
        log.info("rendered t = %.3g (frame %g, mix weight %.3f)", frame["fraction"], frame["time"], w)
    return pictures


def sheet(pictures: list[np.ndarray], labels: list[str] | None = None) -> np.ndarray:
    """The pictures side by side, GAP white pixels apart, each over its label (LABEL rows)."""
    h, w = pictures[0].shape[:2]
    parts = []
    for k, pic in enumerate(pictures):
        if k:
            parts.append(np.ones((h + (LABEL if labels else 0), GAP, 3), np.float32))
        if labels:
            pic = np.concatenate([pic, image_write.text_strip(w, LABEL, labels[k])], axis=0)
        parts.append(pic)
    return np.concatenate(parts, axis=1)


def contact_sheet(stage: str, output: str, times=(0.0, 0.25, 0.5, 0.75, 1.0), size: int = 320, samples: int = 16,
                  view: str = "three-quarter", force: bool = False, lighting: str = "sky", threads: int = 0,
                  frames_dir: str | None = None) -> str:
    """Render ``stage`` at ``times`` (fractions of its frame range) into the PNG ``output``, and
    with ``frames_dir`` each picture on its own there (``NN_frame<F>.png``)."""
    if not output.lower().endswith(".png"):
        raise UsageError(f"-o {output!r} must be a .png file.")
    if os.path.exists(output) and not force:
        raise OutputError(f"{quote_path(output)} exists; pass --force to replace it.")
    folder = os.path.dirname(os.path.abspath(output))
    if not os.path.isdir(folder):
        raise OutputError(f"folder {quote_path(folder)} does not exist; create it first.")
    log.info("reading %s", stage)
    scene = run_isolated("usdmorph.preview.usd_scene", "read_scene", {"stage_path": os.path.abspath(stage),
                                                                 "fractions": list(times)},
                         what="reading", path=stage)
    log.info("rendering %s at %d times, %dx%d, %d samples per pixel (Mitsuba 3, CPU)", scene["prim"], len(times),
             size, size, samples)
    pictures = render_frames(scene, size, samples, view, lighting, threads)
    if frames_dir:
        try:
            os.makedirs(frames_dir, exist_ok=True)
        except OSError as exc:
            raise OutputError(f"cannot create {quote_path(frames_dir)}: {exc.strerror}; choose another --frames-dir.") from None
        for k, (frame, pic) in enumerate(zip(scene["frames"], pictures)):
            image_write.write_png(os.path.join(frames_dir, f"{k:02d}_frame{frame['time']:g}.png"), pic)
    labels = [f"t {f['fraction']:g}  frame {f['time']:g}  mix {f['weight']:.3f}" if size >= 240
              else f"t {f['fraction']:g}  frame {f['time']:g}" for f in scene["frames"]]
    with atomic_path(output) as tmp:
        image_write.write_png(tmp, sheet(pictures, labels if size >= 96 else None))
    return output
