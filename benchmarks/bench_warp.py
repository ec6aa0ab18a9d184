"""Warp fidelity, speed and memory per filter, against peers measured in the same run.

Run by hand (not in CI):
    python benchmarks/bench_warp.py [--sizes 512 2048 4096] [--cells 16 64 256] [--repeat 3]
        [--blender-python PATH] [--skimage]
Peers (benchmark-only): pip install -e ".[bench]" (opencv-python-headless, scikit-image); for
Blender, a separate Python 3.11 environment with ``pip install bpy==4.2.0``, passed as
--blender-python (the 1.4 GB bpy wheel bundles Blender's own USD and OpenImageIO libraries, so it
runs in its own environment and process, never beside usd-core's).

A bumpy sheet whose shared map is its own map turned 33 degrees (equal resolution: the
Jacobian is a rotation), cut into 2 * cells² triangles (16, 64, 256 -> 512, 8k, 131k); the
texture is ``fidelity.sharp_pattern`` (detail every ~20 texels at 2048²) sampled at texel
centres, so every output texel has an exact answer. PSNR is over interior texels (4 texels
inside the islands). Peers:
  - the per-triangle OpenCV recipe (warpAffine + mask per triangle, as tutorials teach it) and
    the same recipe written carefully (sub-pixel masks, padded crops): ``peers.py``
  - Blender 4.2 Cycles bake from map A to map B (CPU, 1 sample): ``peer_blender.py``
  - scikit-image PiecewiseAffineTransform + warp (--skimage; only up to 2048² and 8k triangles)
  - OpenImageIO ImageBufAlgo.st_warp (lanczos3, bilinear) and cv2.remap (linear, cubic) over a
    per-texel lookup map they are given for free (usdmorph makes its own in the raster step,
    counted in its time)
--interleaved RUNS: sampling alone against cv2.remap, runs interleaved, medians.
Time is the best of --repeat runs (slow peers: one run); Mtexel/s is output texels over the
whole time (usdmorph: raster + sample); peak MB is the largest rise of the process's resident
memory while the method runs, sampled every 2 ms (it sees the kernels', OpenCV's and OpenImageIO's
allocations, which tracemalloc does not), next to the output's float32 size.
The machine is shared and noisy: read the ratios within a row.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import threading
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)
sys.path.insert(0, os.path.join(ROOT, "tests", "helpers"))
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import peers  # noqa: E402
import uv_cases  # noqa: E402
from fidelity import at_texel_centres, psnr, sharp_pattern  # noqa: E402

from usdmorph.mesh import triangulate
from usdmorph.raster import texel_centres, uv_to_pixel
from usdmorph.warp.coverage import compute_coverage
from usdmorph.warp.resample import warp_texture

PAGE = os.sysconf("SC_PAGE_SIZE")


def _rss() -> int:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * PAGE


class PeakRSS:
    """The largest rise of resident memory while the block runs (sampled every 2 ms)."""

    def __enter__(self):
        self.base = self.peak = _rss()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._poll, daemon=True)
        self._thread.start()
        return self

    def _poll(self):
        while not self._stop.wait(0.002):
            self.peak = max(self.peak, _rss())

    def __exit__(self, *exc):
        self._stop.set()
        self._thread.join()
        self.peak = max(self.peak, _rss())

    @property
    def rise_mb(self) -> float:
        return (self.peak - self.base) / 2**20


def best(fn, repeat):
    """(best seconds, last result, peak MB of the first run)."""
    out, t, peak = None, float("inf"), None
    for i in range(repeat):
        with PeakRSS() as mem:
            t0 = time.perf_counter()
            out = fn()
            t = min(t, time.perf_counter() - t0)
        if i == 0:
            peak = mem.rise_mb
    return t, out, peak


def blender_bake(python: str, points, faces, uv_a, uv_b, tex, size):
    with tempfile.TemporaryDirectory() as tmp:
        src, dst = os.path.join(tmp, "in.npz"), os.path.join(tmp, "out.npz")
        np.savez(src, points=points, faces=faces, uv_a=uv_a, uv_b=uv_b, texture=tex, size=size)
        script = os.path.join(os.path.dirname(os.path.abspath(__file__)), "peer_blender.py")
        subprocess.run([python, script, src, dst], check=True, capture_output=True, timeout=3600)
        got = np.load(dst)
        return float(got["bake_s"]), float(got["total_s"]), got["image"]


def bench(size: int, cells: int, repeat: int, blender: str | None, skimage: bool) -> dict:
    import OpenImageIO as oiio

    points, counts, indices, xy = uv_cases.grid(cells, cells)
    tris = triangulate(counts)
    corner_src = xy * 0.9 + 0.05
    a = np.radians(33.0)
    rot = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
    corner_shared = (xy - 0.5) @ rot.T * 0.6 + 0.5
    src = corner_src[tris.corners]
    shared = corner_shared[tris.corners]
    # the shared map is 0.6 of the sheet, the source 0.9: scale the texture so that one output
    # texel spans one input texel (equal resolution)
    in_size = int(round(size * 0.6 / 0.9))
    cycles = 100.0 * in_size / 2048.0
    tex = sharp_pattern(texel_centres(in_size, in_size), cycles).astype(np.float32)
    out_mb = size * size * 3 * 4 / 2**20
    row = {"size": size, "triangles": int(len(tris.corners)), "output_float32_mb": round(out_mb, 1)}

    def record(name, t, out, peak, mask, exact, total=None):
        row[f"{name}_s"] = round(t, 3)
        row[f"{name}_db"] = round(psnr(out[mask], exact), 1)
        row[f"{name}_mtexel_s"] = round(size * size / (total or t) / 1e6, 1)
        if peak is not None:
            row[f"{name}_peak_mb"] = round(peak, 0)

    raster_s, cov, raster_mb = best(lambda: compute_coverage(shared, (size, size)), repeat)
    mask, st_in = at_texel_centres(cov, src)
    exact = sharp_pattern(st_in, cycles)
    row["raster_s"] = round(raster_s, 3)
    for f in ("bicubic", "lanczos3", "bilinear", "nearest"):
        t, out, peak = best(lambda f=f: warp_texture(tex, cov, src, filter=f), repeat)
        record(f, t, out, None, mask, exact, total=t + raster_s)
        row[f"{f}_sample_s"] = row.pop(f"{f}_s")
        row[f"{f}_s"] = round(t + raster_s, 3)
        row[f"{f}_peak_mb"] = round(max(raster_mb, 0) + peak, 0)  # the coverage stays alive while sampling
        del out

    # the per-triangle recipes and bakes see only the mesh, like usdmorph
    src_px = uv_to_pixel(src.reshape(-1, 2), in_size, in_size).reshape(-1, 3, 2)
    dst_px = uv_to_pixel(shared.reshape(-1, 2), size, size).reshape(-1, 3, 2)
    try:
        import cv2  # noqa: F401
    except ImportError:
        row["opencv"] = "not installed"
    else:
        slow = 1 if len(tris.corners) > 20000 else repeat
        for name, careful in (("opencv_recipe", False), ("opencv_recipe_careful", True)):
            t, out, peak = best(lambda careful=careful: peers.opencv_recipe(tex, src_px, dst_px, size, careful), slow)
            record(name, t, out, peak, mask, exact)
            del out
    if skimage and size <= 2048 and len(tris.corners) <= 8192:
        uniq = np.unique(indices)
        first = np.zeros(indices.max() + 1, np.int64)
        first[indices[::-1]] = np.arange(len(indices))[::-1]
        p_src = uv_to_pixel(corner_src[first[uniq]], in_size, in_size)
        p_dst = uv_to_pixel(corner_shared[first[uniq]], size, size)
        t, out, peak = best(lambda: peers.skimage_piecewise(tex, p_src, p_dst, size), 1)
        record("skimage_piecewise", t, out, peak, mask, exact)
    if blender:
        faces = indices[tris.corners]
        bake_s, total_s, out = blender_bake(blender, points, faces, src, shared, tex, size)
        record("blender_bake", bake_s, out, None, mask, exact)
        row["blender_job_s"] = round(total_s, 3)

    # the lookup map the gather peers are given
    tri = np.maximum(cov.tri_id, 0)
    st_map = np.einsum("hwk,hwkc->hwc", cov.bary, src[tri]).astype(np.float32)
    st_buf = oiio.ImageBuf(np.ascontiguousarray(st_map))
    src_buf = oiio.ImageBuf(np.ascontiguousarray(tex))
    roi = oiio.ROI(0, size, 0, size, 0, 1, 0, 3)
    for name, filt in (("oiio_lanczos3", "lanczos3"), ("oiio_bilinear", "triangle")):
        t, out, peak = best(lambda filt=filt: np.asarray(oiio.ImageBufAlgo.st_warp(src_buf, st_buf, filtername=filt, flip_t=True, roi=roi)
                                                          .get_pixels(oiio.FLOAT)).reshape(size, size, -1)[..., :3],
                            1 if filt == "lanczos3" and size >= 4096 else repeat)
        record(name, t, out, peak, mask, exact)
    try:
        import cv2
    except ImportError:
        pass
    else:
        px = uv_to_pixel(st_map.reshape(-1, 2).astype(np.float64), in_size, in_size).reshape(size, size, 2).astype(np.float32)
        for name, interp in (("cv2_remap_linear", cv2.INTER_LINEAR), ("cv2_remap_cubic", cv2.INTER_CUBIC)):
            t, out, peak = best(lambda interp=interp: cv2.remap(tex, px[..., 0], px[..., 1], interp, borderMode=cv2.BORDER_REFLECT), repeat)
            record(name, t, out, peak, mask, exact)
    ours = row["bicubic_s"]
    ratios = {}
    for peer in ("oiio_lanczos3", "blender_bake", "opencv_recipe", "opencv_recipe_careful", "skimage_piecewise"):
        if f"{peer}_s" in row:
            ratios[f"{peer} / ours bicubic"] = round(row[f"{peer}_s"] / ours, 1)
    for peer in ("opencv_recipe", "cv2_remap_linear"):
        if f"{peer}_s" in row:
            ratios[f"{peer} / ours bilinear (raster + sample)"] = round(row[f"{peer}_s"] / row["bilinear_s"], 2)
            ratios[f"{peer} / ours bilinear sample"] = round(row[f"{peer}_s"] / row["bilinear_sample_s"], 2)
    row["ratios"] = ratios
    return row


def interleaved(size: int, cells: int, runs: int) -> dict:
    """Sampling alone against cv2.remap over a given map, the runs interleaved (medians), so
    the machine's noise hits both alike; then the kernels with preallocated outputs and with
    one thread each."""
    import cv2

    from usdmorph import _kernels
    from usdmorph._kernels import sampling
    from usdmorph.warp import resample

    _p, counts, _i, xy = uv_cases.grid(cells, cells)
    tris = triangulate(counts)
    src = (xy * 0.9 + 0.05)[tris.corners]
    a = np.radians(33.0)
    rot = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
    shared = ((xy - 0.5) @ rot.T * 0.6 + 0.5)[tris.corners]
    in_size = int(round(size * 0.6 / 0.9))
    tex = sharp_pattern(texel_centres(in_size, in_size), 100.0 * in_size / 2048).astype(np.float32)
    cov = compute_coverage(shared, (size, size))
    st = np.einsum("hwk,hwkc->hwc", cov.bary, src[np.maximum(cov.tri_id, 0)])
    px = uv_to_pixel(st.reshape(-1, 2), in_size, in_size).reshape(size, size, 2).astype(np.float32)
    mx, my = np.ascontiguousarray(px[..., 0]), np.ascontiguousarray(px[..., 1])
    cases = {
        "usdmorph_bilinear": lambda: warp_texture(tex, cov, src, filter="bilinear"),
        "cv2_linear": lambda: cv2.remap(tex, mx, my, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REFLECT),
        "usdmorph_bicubic": lambda: warp_texture(tex, cov, src, filter="bicubic"),
        "cv2_cubic": lambda: cv2.remap(tex, mx, my, cv2.INTER_CUBIC, borderMode=cv2.BORDER_REFLECT),
    }
    times = {k: [] for k in cases}
    for _ in range(runs):
        for k, fn in cases.items():
            t0 = time.perf_counter()
            fn()
            times[k].append(time.perf_counter() - t0)
    t = {k: np.array(v) for k, v in times.items()}
    row = {"size": size, "triangles": int(len(tris.corners)), "runs": runs,
           **{f"{k}_median_s": round(float(np.median(v)), 3) for k, v in t.items()},
           "bilinear / cv2 linear (median of ratios)": round(float(np.median(t["usdmorph_bilinear"] / t["cv2_linear"])), 2),
           "bicubic / cv2 cubic (median of ratios)": round(float(np.median(t["usdmorph_bicubic"] / t["cv2_cubic"])), 2)}
    jac, subs = resample.pixel_jacobians(cov.tri_st, src, (size, size), (in_size, in_size))
    out = np.empty((size, size, 3), np.float32)

    def median(fn):
        return round(float(np.median([(lambda t0: (fn(), time.perf_counter() - t0)[1])(time.perf_counter())
                                      for _ in range(runs)])), 3)

    for threads in (os.cpu_count() or 1, 1):
        cv2.setNumThreads(threads)
        with _kernels.threads(threads):
            row[f"kernel_bilinear_preallocated_{threads}t_s"] = median(
                lambda: sampling.sample(cov.tri_id, cov.inside, cov.bary, src, jac, subs, tex, 0, 0, 1, 1, out))
        row[f"cv2_linear_preallocated_{threads}t_s"] = median(
            lambda: cv2.remap(tex, mx, my, cv2.INTER_LINEAR, dst=out, borderMode=cv2.BORDER_REFLECT))
    cv2.setNumThreads(-1)
    return row


METHODS = [  # (key, what to call it in the tables)
    ("bicubic", "**usdmorph bicubic** (default)"), ("lanczos3", "usdmorph lanczos3"), ("bilinear", "usdmorph bilinear"),
    ("nearest", "usdmorph nearest (the thesis)"), ("blender_bake", "Blender 4.2 Cycles bake (CPU, 1 sample)"),
    ("opencv_recipe", "OpenCV per-triangle recipe"), ("opencv_recipe_careful", "the same recipe written carefully"),
    ("skimage_piecewise", "scikit-image PiecewiseAffineTransform"),
    ("oiio_lanczos3", "OpenImageIO st_warp lanczos3, map given"), ("oiio_bilinear", "OpenImageIO st_warp bilinear, map given"),
    ("cv2_remap_cubic", "cv2.remap cubic, map given"), ("cv2_remap_linear", "cv2.remap linear, map given (the floor)"),
]


def tables(path: str) -> str:
    """Markdown tables of a saved run (one JSON row per line): the largest case in full, then
    Mtexel/s over every size and triangle count."""
    rows = [json.loads(line) for line in open(path) if line.startswith("{")]
    big = max(rows, key=lambda r: (r["size"], r["triangles"]))
    out = [f"At {big['size']}² / {big['triangles']:,} triangles (output float32: {big['output_float32_mb']} MB):", "",
           "| method | PSNR | time | Mtexel/s | peak MB | time / usdmorph bicubic |", "|---|---|---|---|---|---|"]
    for key, name in METHODS:
        if f"{key}_s" in big:
            peak = big.get(f"{key}_peak_mb", "")
            out.append(f"| {name} | {big[f'{key}_db']} dB | {big[f'{key}_s']} s | {big[f'{key}_mtexel_s']} | {peak} | "
                       f"{big[f'{key}_s'] / big['bicubic_s']:.1f}× |")
    cases = sorted({(r["size"], r["triangles"]) for r in rows})
    out += ["", "Mtexel/s (output texels per second, whole job):", "",
            "| method | " + " | ".join(f"{s}² / {t:,}" for s, t in cases) + " |", "|---|" + "---|" * len(cases)]
    by = {(r["size"], r["triangles"]): r for r in rows}
    for key, name in METHODS:
        cells = [str(by[c].get(f"{key}_mtexel_s", "–")) for c in cases]
        if any(c != "–" for c in cells):
            out.append(f"| {name} | " + " | ".join(cells) + " |")
    return "\n".join(out)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sizes", type=int, nargs="+", default=[512, 2048, 4096])
    ap.add_argument("--cells", type=int, nargs="+", default=[16, 64, 256], help="2 x cells² triangles")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--blender-python", metavar="PATH", help="a Python with bpy 4.2 (Blender's bake as a peer)")
    ap.add_argument("--skimage", action="store_true", help="scikit-image's piecewise affine warp too (very slow)")
    ap.add_argument("--interleaved", type=int, metavar="RUNS",
                    help="only sampling against cv2.remap, RUNS interleaved runs at the largest size and cell count")
    ap.add_argument("--table", metavar="RUN.jsonl", help="print the markdown tables of a saved run and stop")
    args = ap.parse_args()
    if args.table:
        print(tables(args.table))
        return 0
    # touch every filter once before anything is timed (the pages of the extension, the caches)
    warm = compute_coverage(np.array([[[0.1, 0.1], [0.9, 0.1], [0.5, 0.9]]]), (32, 32))
    for f in ("bicubic", "lanczos3", "bilinear", "nearest"):
        warp_texture(np.ones((16, 16, 3), np.float32), warm, np.array([[[0.1, 0.1], [0.9, 0.1], [0.5, 0.9]]]), filter=f)
    if args.interleaved:
        print(json.dumps(interleaved(max(args.sizes), max(args.cells), args.interleaved)))
        return 0
    for size in args.sizes:
        for cells in args.cells:
            print(json.dumps(bench(size, cells, args.repeat, args.blender_python, args.skimage)), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
