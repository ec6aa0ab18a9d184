"""The shape of a morph beside the real target, in clay: frames of the stage and the target read
as usdmorph reads it (every renderable mesh of the layer the stage records, under the variants
it records, in the source's frame), all at one camera, one light, one grey. A cut from the
morph's last frame to the target alone should not pop: a rounded spike, a fold or a gash shows
here where a figure may hide it (issue 26).

Run by hand:  python tools/end_sheet.py OUT.usdc -o sheet.png [--times 0,0.5,1] [--size 320]
              [--view three-quarter] [--zoom X,Y,Z,R]  (a close-up: centre and radius, stage units)
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

from pxr import Usd  # noqa: E402

from usdmorph.mesh import triangulate  # noqa: E402
from usdmorph.preview.render import FOV_DEGREES, VIEWS, _lights, _mitsuba, corner_normals, sheet  # noqa: E402
from usdmorph.preview.render import _camera as preview_camera  # noqa: E402
from usdmorph.preview.usd_scene import read_scene  # noqa: E402
from usdmorph.read.usd_mesh import read_inputs  # noqa: E402
from usdmorph.write import image_write  # noqa: E402

CLAY = (0.62, 0.62, 0.6)


def _recorded_target(stage_path: str):
    """(source layer, source prim, source variants, target layer, target prim, target variants)
    as the stage records them (``usdmorph:*`` on its first morphed mesh)."""
    stage = Usd.Stage.Open(stage_path)
    prim = next(p for p in stage.Traverse() if p.GetAttribute("usdmorph:target:layer"))
    folder = os.path.dirname(os.path.abspath(stage_path))

    def get(name, default=None):
        attr = prim.GetAttribute(name)
        value = attr.Get() if attr and attr.HasAuthoredValue() else default
        return getattr(value, "path", value)

    out = []
    for role in ("source", "target"):
        layer = os.path.normpath(os.path.join(folder, get(f"usdmorph:{role}:layer")))
        variants = tuple(tuple(v.split("=", 1)) for v in (get(f"usdmorph:{role}:variants") or ()))
        out += [layer, get(f"usdmorph:{role}:primPath"), variants]
    return out


def _camera(points: np.ndarray, view: str, zoom, up_axis: str):
    """The preview's camera (``preview/render.py``) framing ``points``, or with ``zoom`` the
    sphere of radius R about (X, Y, Z)."""
    if zoom is not None:
        centre, radius = np.asarray(zoom[:3], dtype=np.float64), float(zoom[3])
        points = centre + radius * np.vstack([np.eye(3), -np.eye(3)])
    return preview_camera(points, view, up_axis)


def _render(points: np.ndarray, tris: np.ndarray, camera, size: int, samples: int) -> np.ndarray:
    mi = _mitsuba()
    import drjit as dr

    origin, target, up = camera
    t = len(tris)
    mesh = mi.Mesh("clay", 3 * t, t, has_vertex_normals=True)
    params = mi.traverse(mesh)
    params["vertex_positions"] = dr.scalar.ArrayXf(points[tris].reshape(-1).astype(np.float32))
    params["vertex_normals"] = dr.scalar.ArrayXf(corner_normals(points, tris).reshape(-1).astype(np.float32))
    params["faces"] = dr.scalar.ArrayXu(np.arange(3 * t, dtype=np.uint32))
    params.update()
    mesh.set_bsdf(mi.load_dict({"type": "twosided", "bsdf": {"type": "diffuse",
                                                              "reflectance": {"type": "rgb", "value": CLAY}}}))
    sensor = mi.load_dict({
        "type": "perspective", "fov": FOV_DEGREES,
        "to_world": mi.ScalarTransform4f().look_at(origin=origin.tolist(), target=target.tolist(), up=up.tolist()),
        "film": {"type": "hdrfilm", "width": size, "height": size, "rfilter": {"type": "box"}},
        "sampler": {"type": "independent", "sample_count": samples, "seed": 0}})
    world = mi.load_dict({"type": "scene", "integrator": {"type": "path", "max_depth": 4}, "sensor": sensor,
                          **_lights("studio", origin, target, up), "clay": mesh})
    return np.asarray(mi.render(world, spp=samples, seed=0), dtype=np.float32)[..., :3]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("stage")
    ap.add_argument("-o", "--output", required=True)
    ap.add_argument("--times", default="0,0.5,1")
    ap.add_argument("--size", type=int, default=320)
    ap.add_argument("--samples", type=int, default=32)
    ap.add_argument("--view", default="three-quarter", choices=sorted(VIEWS))
    ap.add_argument("--zoom", default=None, help="X,Y,Z,R: frame the sphere of radius R about (X, Y, Z)")
    a = ap.parse_args()
    fractions = [float(v) for v in a.times.split(",")]
    scene = read_scene(os.path.abspath(a.stage), fractions)
    s_layer, s_prim, s_var, t_layer, t_prim, t_var = _recorded_target(a.stage)
    _src, tgt, _notes = read_inputs(s_layer, t_layer, s_prim, t_prim, None, "st", None, None, None, None,
                                    tempfile.mkdtemp(prefix="end_sheet_"), s_var, t_var)
    tris = triangulate(scene["counts"]).corners
    tri_points = scene["indices"][tris]
    t_tris = tgt.face_indices[triangulate(tgt.face_counts).corners]
    every = np.concatenate([f["points"] for f in scene["frames"]] + [tgt.points])
    zoom = [float(v) for v in a.zoom.split(",")] if a.zoom else None
    camera = _camera(every, a.view, zoom, scene["up_axis"])
    pictures, labels = [], []
    for frame in scene["frames"]:
        pictures.append(_render(frame["points"], tri_points, camera, a.size, a.samples))
        labels.append(f"morph t {frame['fraction']:g}")
    pictures.append(_render(tgt.points, t_tris, camera, a.size, a.samples))
    labels.append("the target alone")
    image_write.write_png(a.output, sheet(pictures, labels))
    print(f"wrote {a.output}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
