"""Open a usdmorph output in Blender, as an artist would, and check what Blender shows.

Run by hand (Blender is not a dependency: ``python3.11 -m venv B && B/bin/pip install bpy==4.2.0``):

    python tools/blender_check.py OUT.usdc --blender-python B/bin/python [--render frame.png]

This side reads the stage with usd-core (the points at the first, middle and last frame of the
morph, every mesh's transform: a whole asset's meshes are compared as one cloud, and counted); the other side (``tools/blender_peer.py``, run with the Python that
has bpy) imports the stage with ``bpy.ops.wm.usd_import``, reports the image each material's
texture node loaded (and whether its pixels are there, not Blender's magenta "missing" image),
the material inputs as Blender set them, the evaluated vertices at those frames in the USD
frame, and renders a small picture with Cycles. Printed: one JSON object with the figures and a
verdict; exit 0 when every check holds, 1 otherwise.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))


def stage_points(path: str) -> dict:
    """Every morph mesh's world-space points at the first, middle and last frame (one cloud: a
    whole asset's meshes together), and how many meshes there are."""
    from pxr import Gf, Usd, UsdGeom, UsdSkel

    stage = Usd.Stage.Open(path)
    meshes = [p for p in stage.Traverse() if p.IsA(UsdGeom.Mesh)]
    start, end = stage.GetStartTimeCode(), stage.GetEndTimeCode()
    root = stage.GetDefaultPrim()
    if root and root.IsA(UsdSkel.Root):  # the blend-shape encoding: UsdSkel's own evaluation (in memory)
        UsdSkel.BakeSkinning(UsdSkel.Root(root), Gf.Interval(start, end))
    frames = [start, round(0.5 * (start + end)), end]
    out = {"prims": [str(m.GetPath()) for m in meshes], "frames": frames, "points": {}}
    for f in frames:
        clouds = []
        for mesh in meshes:
            xform = np.array(UsdGeom.Xformable(mesh).ComputeLocalToWorldTransform(Usd.TimeCode(f)), dtype=np.float64)
            pts = np.asarray(UsdGeom.Mesh(mesh).GetPointsAttr().Get(Usd.TimeCode(f)), dtype=np.float64)
            clouds.append((np.c_[pts, np.ones(len(pts))] @ xform)[:, :3])
        out["points"][str(f)] = np.concatenate(clouds).tolist()
    out["diagonal"] = float(np.linalg.norm(np.ptp(np.asarray(out["points"][str(frames[0])]), axis=0)))
    out["up_axis"] = str(UsdGeom.GetStageUpAxis(stage))
    return out


def compare(ours: dict, theirs: dict) -> dict:
    """Per frame, the largest distance between a stage point and Blender's vertex, matched by
    nearest neighbour (Blender may split vertices at UV seams), as a share of the diagonal."""
    from scipy.spatial import cKDTree

    out = {}
    for f in ours["frames"]:
        a = np.asarray(ours["points"][str(f)])
        b = np.asarray(theirs["frames"][str(f)])
        d_ab = cKDTree(b).query(a)[0].max() if len(b) else np.inf
        d_ba = cKDTree(a).query(b)[0].max() if len(b) else np.inf
        out[str(f)] = round(float(max(d_ab, d_ba)) / ours["diagonal"], 9)
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("stage")
    ap.add_argument("--blender-python", required=True, help="the Python of a venv with bpy (4.2.0)")
    ap.add_argument("--render", help="also render a small frame (the middle one) with Cycles into this PNG")
    ap.add_argument("--tolerance", type=float, default=1e-5, help="largest point distance, share of the diagonal")
    args = ap.parse_args()
    ours = stage_points(os.path.abspath(args.stage))
    with tempfile.TemporaryDirectory() as tmp:
        answer = os.path.join(tmp, "blender.json")
        job = {"stage": os.path.abspath(args.stage), "frames": ours["frames"], "up_axis": ours["up_axis"],
               "render": os.path.abspath(args.render) if args.render else "", "answer": answer}
        with open(os.path.join(tmp, "job.json"), "w") as f:
            json.dump(job, f)
        proc = subprocess.run([args.blender_python, os.path.join(HERE, "blender_peer.py"), os.path.join(tmp, "job.json")],
                              capture_output=True, text=True)
        if proc.returncode != 0 or not os.path.exists(answer):
            print(proc.stdout[-3000:], proc.stderr[-3000:], file=sys.stderr)
            return 1
        with open(answer) as f:
            theirs = json.load(f)
    errors = compare(ours, theirs)
    log = theirs.get("log", "")
    report = {
        "stage": args.stage,
        "meshes": {"stage": len(ours["prims"]), "blender": theirs.get("meshes", 0)},
        "images": theirs["images"],
        "material_inputs": theirs["inputs"],
        "point_error_share_of_diagonal": errors,
        "render": theirs.get("render", ""),
        "render_seconds": theirs.get("render_seconds"),
        "import_seconds": theirs.get("import_seconds"),
        "blender": theirs.get("version"),
        "couldnt_get_file_input": "Couldn't get file input value" in log,
    }
    ok = (all(e <= args.tolerance for e in errors.values()) and theirs["images"]
          and theirs.get("meshes", 0) == len(ours["prims"])
          and all(i["loaded"] and not i["magenta"] for i in theirs["images"]) and not report["couldnt_get_file_input"])
    report["ok"] = bool(ok)
    print(json.dumps(report, indent=2))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
