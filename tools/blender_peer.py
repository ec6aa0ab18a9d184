"""Blender's side of tools/blender_check.py; run with the Python that has bpy:

    PYTHON blender_peer.py JOB.json

JOB.json: stage, frames, up_axis, render (a PNG path or ""), answer (where to write the JSON).
Imports the stage with Blender's own USD importer, then reports Blender's view of it.
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import sys
import time


@contextlib.contextmanager
def _captured():
    """What C++ code prints on fd 1 and 2 while the block runs, in ``["text"]``."""
    import tempfile

    out = {"text": ""}
    sys.stdout.flush()
    sys.stderr.flush()
    saved = os.dup(1), os.dup(2)
    with tempfile.TemporaryFile() as tmp:
        os.dup2(tmp.fileno(), 1)
        os.dup2(tmp.fileno(), 2)
        try:
            yield out
        finally:
            os.dup2(saved[0], 1)
            os.dup2(saved[1], 2)
            os.close(saved[0])
            os.close(saved[1])
            tmp.seek(0)
            out["text"] = tmp.read().decode("utf-8", "replace")


def main(job_path: str) -> int:
    import bpy
    import numpy as np

    with open(job_path) as f:
        job = json.load(f)
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    t0 = time.perf_counter()
    with _captured() as log:  # the importer's messages come from C++, on the file descriptors
        bpy.ops.wm.usd_import(filepath=job["stage"], import_materials=True, set_frame_range=True)
    import_s = time.perf_counter() - t0
    meshes = [o for o in scene.objects if o.type == "MESH"]
    obj = meshes[0]

    images = []
    inputs = {}
    seen = set()
    for slot in (s for o in meshes for s in o.material_slots):
        mat = slot.material
        if mat is None or not mat.use_nodes or mat.name in seen:
            continue
        seen.add(mat.name)
        for node in mat.node_tree.nodes:
            if node.type == "TEX_IMAGE":
                img = node.image
                entry = {"node": node.name, "image": img.filepath if img else "", "loaded": False, "magenta": False}
                if img is not None:
                    px = np.array(img.pixels[:], dtype=np.float32).reshape(-1, img.channels) if img.has_data or img.size[0] else None
                    entry["loaded"] = bool(img.size[0] and img.size[1])
                    entry["size"] = list(img.size)
                    if px is not None and len(px):
                        mean = px[:, :3].mean(axis=0)
                        # Blender's missing-image placeholder is solid magenta (1, 0, 1)
                        entry["magenta"] = bool(np.allclose(mean, (1.0, 0.0, 1.0), atol=0.02))
                        entry["mean_rgb"] = [round(float(v), 4) for v in mean]
                images.append(entry)
            if node.type == "BSDF_PRINCIPLED":
                for name in ("Roughness", "Metallic"):
                    sock = node.inputs.get(name)
                    if sock is not None:
                        inputs[name] = {"linked": bool(sock.is_linked), "value": round(float(sock.default_value), 6)}

    frames = {}
    for f in job["frames"]:
        scene.frame_set(int(round(f)))
        dg = bpy.context.evaluated_depsgraph_get()
        clouds = []
        for one in meshes:  # every mesh object: a whole asset's meshes as one cloud
            ev = one.evaluated_get(dg)
            m = ev.to_mesh()
            co = np.empty(len(m.vertices) * 3, np.float64)
            m.vertices.foreach_get("co", co)
            mat = np.array(ev.matrix_world, dtype=np.float64)
            pts = (np.c_[co.reshape(-1, 3), np.ones(len(m.vertices))] @ mat.T)[:, :3]
            if job["up_axis"] == "Y":  # Blender is Z-up: its importer turned the Y-up stage +90 degrees about X
                pts = np.stack([pts[:, 0], pts[:, 2], -pts[:, 1]], axis=1)
            clouds.append(pts)
            ev.to_mesh_clear()
        frames[str(f)] = np.concatenate(clouds).tolist()

    answer = {"images": images, "inputs": inputs, "frames": frames, "import_seconds": round(import_s, 3),
              "meshes": len(meshes),
              "version": bpy.app.version_string, "log": log["text"][-20000:]}
    if job["render"]:
        scene.frame_set(int(round(job["frames"][1])))
        cam_data = bpy.data.cameras.new("cam")
        cam = bpy.data.objects.new("cam", cam_data)
        scene.collection.objects.link(cam)
        scene.camera = cam
        lo = np.array(obj.bound_box).min(axis=0)
        hi = np.array(obj.bound_box).max(axis=0)
        centre = np.array(obj.matrix_world) @ np.r_[(lo + hi) / 2, 1.0]
        radius = float(np.linalg.norm(hi - lo))
        cam.location = (centre[0] + 1.2 * radius, centre[1] - 1.2 * radius, centre[2] + 0.8 * radius)
        direction = centre[:3] - np.array(cam.location)
        import mathutils

        cam.rotation_euler = mathutils.Vector(direction.tolist()).to_track_quat("-Z", "Y").to_euler()
        world = bpy.data.worlds.new("w")
        world.use_nodes = True
        world.node_tree.nodes["Background"].inputs[1].default_value = 1.0
        scene.world = world
        scene.render.engine = "CYCLES"
        scene.cycles.device = "CPU"
        scene.cycles.samples = 8
        scene.render.resolution_x = scene.render.resolution_y = 160
        scene.render.filepath = job["render"]
        t0 = time.perf_counter()
        with contextlib.redirect_stdout(io.StringIO()):
            bpy.ops.render.render(write_still=True)
        answer["render_seconds"] = round(time.perf_counter() - t0, 2)
        answer["render"] = job["render"] if os.path.exists(job["render"]) else ""
    with open(job["answer"], "w") as f:
        json.dump(answer, f)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
