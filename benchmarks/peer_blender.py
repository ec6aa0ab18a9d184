"""Blender's answer to "move this texture from UV map A to UV map B": a Cycles bake.

Run by bench_warp.py with the Python that has bpy (``pip install bpy==4.2.0`` in its own
virtual environment, Python 3.11):  PYTHON peer_blender.py IN.npz OUT.npz

IN.npz holds points (n, 3), faces (t, 3) point indices, uv_a and uv_b (t, 3, 2) st per face
corner, texture (h, w, c) float32 rows from the top, and size. The mesh gets both UV maps; an
emission material shows the texture through map A (Image Texture, linear interpolation, Non-Color
so no colour transform touches the values); Cycles on the CPU with 1 sample bakes EMIT into a
float image laid out by map B. OUT.npz gets the baked image (rows from the top) and the seconds
the bake took (bake_s) and the whole job took (total_s, with scene set-up and the pixel copy).
"""

from __future__ import annotations

import sys
import time

import numpy as np


def main(src: str, dst: str) -> int:
    import bpy

    t_all = time.perf_counter()
    data = np.load(src)
    points, faces, size = data["points"], data["faces"], int(data["size"])
    tex = data["texture"].astype(np.float32)
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    scene.render.engine = "CYCLES"
    scene.cycles.device = "CPU"
    scene.cycles.samples = 1
    scene.cycles.use_denoising = False
    scene.render.threads_mode = "AUTO"

    mesh = bpy.data.meshes.new("sheet")
    mesh.from_pydata(points.tolist(), [], faces.tolist())
    for name in ("A", "B"):
        layer = mesh.uv_layers.new(name=name)
        layer.data.foreach_set("uv", data[f"uv_{name.lower()}"].astype(np.float32).reshape(-1))
    obj = bpy.data.objects.new("sheet", mesh)
    scene.collection.objects.link(obj)

    h, w, c = tex.shape
    rgba = np.ones((h, w, 4), np.float32)
    rgba[..., :c] = tex
    src_img = bpy.data.images.new("src", w, h, float_buffer=True)
    src_img.colorspace_settings.name = "Non-Color"
    src_img.pixels.foreach_set(rgba[::-1].reshape(-1))  # Blender's rows start at the bottom
    bake_img = bpy.data.images.new("bake", size, size, float_buffer=True)
    bake_img.colorspace_settings.name = "Non-Color"

    mat = bpy.data.materials.new("m")
    mat.use_nodes = True
    nodes, links = mat.node_tree.nodes, mat.node_tree.links
    nodes.clear()
    uv_a = nodes.new("ShaderNodeUVMap")
    uv_a.uv_map = "A"
    image = nodes.new("ShaderNodeTexImage")
    image.image = src_img
    image.interpolation = "Linear"
    emit = nodes.new("ShaderNodeEmission")
    out = nodes.new("ShaderNodeOutputMaterial")
    links.new(uv_a.outputs["UV"], image.inputs["Vector"])
    links.new(image.outputs["Color"], emit.inputs["Color"])
    links.new(emit.outputs["Emission"], out.inputs["Surface"])
    target = nodes.new("ShaderNodeTexImage")  # the bake writes into the active image node
    target.image = bake_img
    nodes.active = target
    obj.data.materials.append(mat)
    bpy.context.view_layer.objects.active = obj
    obj.select_set(True)

    t0 = time.perf_counter()
    bpy.ops.object.bake(type="EMIT", uv_layer="B", margin=16, use_clear=True)
    bake_s = time.perf_counter() - t0
    baked = np.empty(size * size * 4, np.float32)
    bake_img.pixels.foreach_get(baked)
    baked = baked.reshape(size, size, 4)[::-1, :, :c]
    np.savez(dst, image=np.ascontiguousarray(baked), bake_s=bake_s, total_s=time.perf_counter() - t_all)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1], sys.argv[2]))
