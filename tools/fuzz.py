"""A mutation fuzzer over every input kind usdmorph reads (shared/faults.md section 4.3).

Seeds: the bundled sample layers as usda and as usdc crates, EXRs with six compressions, PNG,
TIFF and JPEG. Mutators: truncation, bit flips, interesting integers, zeroed runs, duplicated
runs. Each mutant goes through the same reading code the product runs (usd_mesh.read_inputs
for layers, image_read.read_texture for images) in a worker process; a worker that dies on a
mutant is a library crash the product's child process absorbs: the mutant is saved under
--crashes, and the worker restarted. Anything but a UsdMorphError is an unhandled exception.

  python tools/fuzz.py --mutants 5000            the long run (figures in the issue note)
  python tools/fuzz.py --mutants 500 --seed 7    a PR-sized run
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import os
import random
import shutil
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)
SAMPLES = os.path.join(ROOT, "sample_stages")
INTERESTING = [0, 1, 0x7F, 0x80, 0xFF, 0x7FFF, 0x8000, 0xFFFF, 0x7FFFFFFF, 0x80000000, 0xFFFFFFFF, 0x7FFFFFFFFFFFFFFF]


def make_seeds(folder: str) -> dict[str, str]:
    """name -> path of every seed file, written into ``folder``."""
    import numpy as np
    import OpenImageIO as oiio
    from pxr import Sdf

    seeds = {}
    for case, name in (("box_to_sphere", "box"), ("blob_to_peanut", "blob")):
        src = os.path.join(SAMPLES, case, name + ".usda")
        shutil.copy(src, os.path.join(folder, name + ".usda"))
        seeds[name + ".usda"] = os.path.join(folder, name + ".usda")
        Sdf.Layer.FindOrOpen(src).Export(os.path.join(folder, name + ".usdc"))
        seeds[name + ".usdc"] = os.path.join(folder, name + ".usdc")
        shutil.copy(os.path.join(SAMPLES, case, name + ".png"), os.path.join(folder, name + ".png"))
    # a crate with time samples and an indexed primvar
    layer = Sdf.Layer.FindOrOpen(os.path.join(SAMPLES, "blob_to_peanut", "peanut.usda"))
    layer.Export(os.path.join(folder, "peanut.usdc"))
    seeds["peanut.usdc"] = os.path.join(folder, "peanut.usdc")
    x = np.linspace(0, 1, 48, dtype=np.float32)
    img = np.stack([*np.meshgrid(x, x[::-1]), np.outer(x, x)], axis=-1).astype(np.float32)
    for comp in ("zip", "zips", "piz", "rle", "none", "dwaa"):
        p = os.path.join(folder, f"tex_{comp}.exr")
        spec = oiio.ImageSpec(48, 48, 3, "half")
        spec.attribute("compression", comp)
        out = oiio.ImageOutput.create(p)
        out.open(p, spec)
        out.write_image(img)
        out.close()
        seeds[f"tex_{comp}.exr"] = p
    for ext, fmt in ((".png", "uint8"), (".tif", "uint16"), (".jpg", "uint8")):
        p = os.path.join(folder, "tex" + ext)
        out = oiio.ImageOutput.create(p)
        out.open(p, oiio.ImageSpec(48, 48, 3, fmt))
        out.write_image(img)
        out.close()
        seeds["tex" + ext] = p
    return seeds


def mutate(data: bytes, rng: random.Random) -> tuple[bytes, str]:
    """One mutation of ``data`` and its description."""
    b = bytearray(data)
    kind = rng.choice(["truncate", "flip", "interesting", "zero", "duplicate"])
    if not b:
        return bytes(b), "empty"
    if kind == "truncate":
        n = rng.randrange(0, len(b))
        return bytes(b[:n]), f"truncate {n}"
    if kind == "flip":
        k = rng.randint(1, 8)
        for _ in range(k):
            i = rng.randrange(len(b))
            b[i] ^= 1 << rng.randrange(8)
        return bytes(b), f"flip {k} bits"
    if kind == "interesting":
        value = rng.choice(INTERESTING)
        width = rng.choice([1, 2, 4, 8])
        i = rng.randrange(max(1, len(b) - width))
        b[i:i + width] = (value & ((1 << (8 * width)) - 1)).to_bytes(width, rng.choice(["little", "big"]))
        return bytes(b), f"interesting {value:#x} width {width} at {i}"
    if kind == "zero":
        i = rng.randrange(len(b))
        n = rng.randint(1, 64)
        b[i:i + n] = bytes(min(n, len(b) - i))
        return bytes(b), f"zero {n} at {i}"
    i = rng.randrange(len(b))
    n = rng.randint(1, 64)
    return bytes(b[:i + n] + b[i:i + n] + b[i + n:]), f"duplicate {n} at {i}"


def _worker(conn, folder: str) -> None:
    import resource

    limit = 4096 * 1024 * 1024
    resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
    from usdmorph.errors import UsdMorphError
    from usdmorph.read import image_read, usd_mesh

    image_read.configured(1).__enter__()  # this worker process's settings for good
    target = os.path.join(SAMPLES, "box_to_sphere", "sphere.usda")
    while True:
        job = conn.recv()
        if job is None:
            return
        path = job
        try:
            if path.endswith((".usda", ".usdc")):
                usd_mesh.read_inputs(path, target, None, None, None, "st", None, None, None, None, folder)
            else:
                image_read.read_texture(path)
            conn.send(("ok", ""))
        except UsdMorphError as exc:
            conn.send(("refused", f"{int(exc.exit_code)}"))
        except MemoryError:
            conn.send(("refused", "memory"))
        except BaseException as exc:  # noqa: BLE001 - exactly what the fuzzer looks for
            conn.send(("unhandled", f"{type(exc).__name__}: {exc}"[:300]))


class Worker:
    def __init__(self, folder: str):
        ctx = multiprocessing.get_context("spawn")
        self.conn, child = ctx.Pipe()
        self.proc = ctx.Process(target=_worker, args=(child, folder), daemon=True)
        self.proc.start()
        child.close()

    def run(self, path: str, timeout: float) -> tuple[str, str]:
        self.conn.send(path)
        if self.conn.poll(timeout):
            try:
                return self.conn.recv()
            except EOFError:
                pass
        elif self.proc.is_alive():
            self.proc.kill()
            self.proc.join()
            return "hang", f"no answer in {timeout:g} s"
        self.proc.join()
        return "crash", f"exit {self.proc.exitcode}"

    def close(self):
        if self.proc.is_alive():
            self.conn.send(None)
            self.proc.join(5)
        if self.proc.is_alive():
            self.proc.kill()


def fuzz(mutants: int, seed: int = 0, timeout: float = 10.0, crashes: str | None = None, only: list[str] | None = None) -> dict:
    rng = random.Random(seed)
    stats: dict = {"mutants": 0, "by_seed": {}, "crash": [], "hang": [], "unhandled": []}
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as folder:
        seeds = make_seeds(folder)
        work = os.path.join(folder, "work")
        os.makedirs(work)
        for name in ("box.png", "blob.png"):
            shutil.copy(os.path.join(folder, name), os.path.join(work, name))
        worker = Worker(work)
        try:
            for name, path in sorted(seeds.items()):
                if only and name not in only:
                    continue
                data = open(path, "rb").read()
                tally = stats["by_seed"].setdefault(name, {"ok": 0, "refused": 0})
                for k in range(mutants):
                    mutant, how = mutate(data, rng)
                    target = os.path.join(work, f"mutant{os.path.splitext(name)[1]}")
                    with open(target, "wb") as f:
                        f.write(mutant)
                    kind, detail = worker.run(target, timeout)
                    stats["mutants"] += 1
                    if kind in ("ok", "refused"):
                        tally[kind] += 1
                        if kind == "refused":
                            codes = stats.setdefault("exit_codes", {})
                            codes[detail] = codes.get(detail, 0) + 1
                        continue
                    record = {"seed": name, "mutant": k, "mutation": how, "detail": detail}
                    stats[kind if kind in ("crash", "hang") else "unhandled"].append(record)
                    if crashes and kind in ("crash", "hang"):
                        os.makedirs(crashes, exist_ok=True)
                        keep = os.path.join(crashes, f"{kind}_{os.path.splitext(name)[0]}_{seed}_{k}{os.path.splitext(name)[1]}")
                        shutil.copy(target, keep)
                        record["saved"] = os.path.relpath(keep, ROOT)
                    if kind in ("crash", "hang"):
                        worker = Worker(work)
        finally:
            worker.close()
    stats["seconds"] = round(time.perf_counter() - t0, 1)
    return stats


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--mutants", type=int, default=500, help="mutants per seed")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--timeout", type=float, default=10.0)
    ap.add_argument("--crashes", default=os.path.join(ROOT, "tests", "faults", "fuzz_crashes"), help="where crashing mutants are saved")
    args = ap.parse_args()
    stats = fuzz(args.mutants, args.seed, args.timeout, args.crashes)
    print(json.dumps(stats, indent=2))
    return 1 if stats["unhandled"] else 0


if __name__ == "__main__":
    sys.exit(main())
