"""Long robustness campaigns, run by hand; a short version of each runs in tests/faults/test_robustness.py.

  python tools/campaigns.py kill --runs 200         SIGKILL at random moments while writing
  python tools/campaigns.py term --runs 50          SIGTERM: cleanup and exit 143
  python tools/campaigns.py concurrent --trials 50  2, 4 and 8 writers on one output
  python tools/campaigns.py batch-kill --runs 30    SIGKILL a batch at random moments, then run it again

Each prints its figures as JSON. The outputs go to a temporary folder.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import random
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "tests", "helpers"))
from procs import row_processes  # noqa: E402  (tests/helpers/procs.py: which rows are still running)

SAMPLE = [os.path.join(ROOT, "sample_stages", "blob_to_peanut", n) for n in ("blob.usda", "peanut.usda")]


def command(output: str, *extra: str) -> list[str]:
    return [sys.executable, "-m", "usdmorph", *SAMPLE, "-o", output, "-q", *extra]


def snapshot(output: str) -> dict[str, str]:
    """What is committed: sha256 of the stage and of every file of the texture set it uses."""
    if not os.path.isfile(output):
        return {}
    parent = os.path.dirname(os.path.abspath(output))
    stem = os.path.splitext(os.path.basename(output))[0]
    with open(output, "rb") as f:
        data = f.read()
    out = {os.path.basename(output): hashlib.sha256(data).hexdigest()}
    from pxr import Sdf  # a usdc compresses its strings: read the asset paths through Sdf

    try:
        layer = Sdf.Layer.OpenAsAnonymous(output)
        text = layer.ExportToString() if layer else ""
    except Exception:  # noqa: BLE001 - a damaged stage is a finding, not a crash
        return {"unreadable stage": hashlib.sha256(data).hexdigest()}
    for s in sorted(set(re.findall(r"_textures/([0-9a-f]{16})/", text))):
        folder = os.path.join(parent, stem + "_textures", s)
        if not os.path.isdir(folder):
            out["missing set " + s] = ""
            continue
        for name in sorted(os.listdir(folder)):
            with open(os.path.join(folder, name), "rb") as f:
                out[f"{stem}_textures/{s}/{name}"] = hashlib.sha256(f.read()).hexdigest()
    return out


def orphans(output: str) -> int:
    """Texture sets the committed stage does not use (a kill between the two renames)."""
    folder = os.path.join(os.path.dirname(os.path.abspath(output)), os.path.splitext(os.path.basename(output))[0] + "_textures")
    used = {k.split("/")[1] for k in snapshot(output) if "/" in k}
    return len([n for n in os.listdir(folder) if n not in used]) if os.path.isdir(folder) else 0


def strays(output: str) -> list[str]:
    """Anything beside the output that is not the stage or its texture folder."""
    parent = os.path.dirname(os.path.abspath(output))
    stem = os.path.splitext(os.path.basename(output))[0]
    return sorted(n for n in os.listdir(parent) if n not in (os.path.basename(output), stem + "_textures"))


def reference(folder: str, *extra: str) -> dict[str, str]:
    """The complete output of one variant, made undisturbed."""
    out = os.path.join(folder, "ref" + str(abs(hash(extra))), "m.usdc")
    subprocess.run(command(out, *extra), check=True)
    return snapshot(out)


def kill_campaign(runs: int, seed: int = 0, sig: int = signal.SIGKILL, size: str = "512") -> dict:
    rng = random.Random(seed)
    with tempfile.TemporaryDirectory() as folder:
        old = reference(folder, "--frames", "1:48", "--texture-size", size)
        new = reference(folder, "--frames", "1:24", "--texture-size", size)
        out = os.path.join(folder, "work", "m.usdc")
        t0 = time.perf_counter()
        subprocess.run(command(out, "--frames", "1:48", "--texture-size", size), check=True)
        duration = time.perf_counter() - t0
        counts = {"old": 0, "new": 0, "corrupt": 0, "absent": 0, "exit_codes": {}, "strays_after_clean_run": 0,
                  "left_behind_until_next_run": 0}
        for _ in range(runs):
            proc = subprocess.Popen(command(out, "--frames", "1:24", "--texture-size", size, "--force"),
                                    stderr=subprocess.DEVNULL)
            delay = rng.uniform(0, 1.1 * duration)
            try:
                proc.wait(timeout=delay)
            except subprocess.TimeoutExpired:
                proc.send_signal(sig)
                proc.wait()
            code = proc.returncode
            counts["exit_codes"][str(code)] = counts["exit_codes"].get(str(code), 0) + 1
            snap = snapshot(out)
            if not snap:
                counts["absent"] += 1
            elif snap == old:
                counts["old"] += 1
            elif snap == new:
                counts["new"] += 1
            else:
                counts["corrupt"] += 1
            counts["left_behind_until_next_run"] += int(bool(strays(out) or orphans(out)))
            # the next clean run restores the old variant and must leave nothing behind
            subprocess.run(command(out, "--frames", "1:48", "--texture-size", size, "--force"), check=True)
            counts["strays_after_clean_run"] += len(strays(out)) + orphans(out)
            if snapshot(out) != old:
                counts["corrupt"] += 1
        counts.update(runs=runs, normal_duration_s=round(duration, 2), signal=signal.Signals(sig).name)
        return counts


def concurrent_campaign(trials: int, writers: tuple[int, ...] = (2, 4, 8), size: str = "512") -> dict:
    results = {}
    with tempfile.TemporaryDirectory() as folder:
        variants = [("--frames", f"1:{24 + k}", "--texture-size", size) for k in range(max(writers))]
        refs = [reference(folder, *v) for v in variants]
        for n in writers:
            tally = {"exactly_one_complete": 0, "mixed_or_corrupt": 0, "strays": 0, "exit_codes": {}}
            for t in range(trials):
                out = os.path.join(folder, f"w{n}_{t}", "m.usdc")
                procs = [subprocess.Popen(command(out, *variants[k], "--force"), stderr=subprocess.DEVNULL) for k in range(n)]
                codes = [p.wait() for p in procs]
                for c in codes:
                    tally["exit_codes"][str(c)] = tally["exit_codes"].get(str(c), 0) + 1
                snap = snapshot(out)
                winners = [k for k in range(n) if codes[k] == 0 and refs[k] == snap]
                tally["exactly_one_complete" if winners else "mixed_or_corrupt"] += 1
                tally["strays"] += len(strays(out)) + orphans(out)
            results[str(n)] = tally
        # a SIGKILLed lock holder does not leave the output stuck
        out = os.path.join(folder, "stale", "m.usdc")
        holder = subprocess.Popen([sys.executable, "-c", (
            "import sys, time; sys.path.insert(0, %r); from usdmorph.write.commit import OutputLock;"
            "import os; os.makedirs(os.path.dirname(%r), exist_ok=True); l = OutputLock(%r).acquire();"
            "print('held', flush=True); time.sleep(60)") % (ROOT, out, out)], stdout=subprocess.PIPE, text=True)
        holder.stdout.readline()
        holder.kill()
        holder.wait()
        results["after_killed_holder_exit"] = subprocess.run(command(out, "--texture-size", size)).returncode
    return results


def batch_kill_campaign(runs: int, seed: int = 0, size: str = "512") -> dict:
    """A batch of four rows SIGKILLed at a random moment: are rows left running, is every output
    absent or complete, and does running the batch again finish the job (skipping what was done)?"""
    rng = random.Random(seed)
    pairs = [SAMPLE, [os.path.join(ROOT, "sample_stages", "box_to_sphere", n) for n in ("box.usda", "sphere.usda")]]
    with tempfile.TemporaryDirectory() as folder:
        rows = [{"source": pairs[k % 2][0], "target": pairs[k % 2][1], "output": f"out/row{k}.usdc", "texture_size": size,
                 "frames": f"1:{24 + k}"} for k in range(4)]
        manifest = os.path.join(folder, "jobs.json")
        with open(manifest, "w") as f:
            json.dump(rows, f)
        batch = [sys.executable, "-m", "usdmorph", "batch", manifest, "--workers", "2", "-q"]
        t0 = time.perf_counter()
        subprocess.run(batch, check=True)
        duration = time.perf_counter() - t0
        outs = [os.path.join(folder, r["output"]) for r in rows]
        refs = [snapshot(o) for o in outs]
        counts = {"rows_running_after_kill": 0, "outputs_complete": 0, "outputs_absent": 0, "outputs_corrupt": 0,
                  "rerun_exit_codes": {}, "rerun_skipped_rows": 0, "rerun_made_rows": 0, "rerun_not_identical": 0,
                  "strays_after_rerun": 0}
        marker = os.path.join(folder, "out")
        for _ in range(runs):
            shutil.rmtree(marker, ignore_errors=True)
            proc = subprocess.Popen(batch, stderr=subprocess.DEVNULL)
            try:
                proc.wait(timeout=rng.uniform(0.3, 1.1 * duration))
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()
            deadline = time.time() + 15
            while row_processes(marker) and time.time() < deadline:
                time.sleep(0.1)
            counts["rows_running_after_kill"] += len(row_processes(marker))
            for o, ref in zip(outs, refs):
                snap = snapshot(o)
                key = "outputs_absent" if not snap else "outputs_complete" if snap == ref else "outputs_corrupt"
                counts[key] += 1
            rerun = subprocess.run([*batch[:-1], "--json"], capture_output=True, text=True)
            code = str(rerun.returncode)
            counts["rerun_exit_codes"][code] = counts["rerun_exit_codes"].get(code, 0) + 1
            if rerun.returncode == 0:
                summary = json.loads(rerun.stdout)
                counts["rerun_skipped_rows"] += summary["counts"]["skipped"]
                counts["rerun_made_rows"] += summary["counts"]["ok"]
            counts["rerun_not_identical"] += sum(snapshot(o) != ref for o, ref in zip(outs, refs))
            expected = {n for o in outs for n in (os.path.basename(o), os.path.splitext(os.path.basename(o))[0] + "_textures")}
            counts["strays_after_rerun"] += len(set(os.listdir(marker)) - expected) + sum(orphans(o) for o in outs)
        counts.update(runs=runs, normal_duration_s=round(duration, 2))
        return counts


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="what", required=True)
    k = sub.add_parser("kill")
    k.add_argument("--runs", type=int, default=200)
    t = sub.add_parser("term")
    t.add_argument("--runs", type=int, default=50)
    c = sub.add_parser("concurrent")
    c.add_argument("--trials", type=int, default=50)
    b = sub.add_parser("batch-kill")
    b.add_argument("--runs", type=int, default=30)
    args = ap.parse_args()
    if args.what == "kill":
        print(json.dumps(kill_campaign(args.runs), indent=2))
    elif args.what == "term":
        print(json.dumps(kill_campaign(args.runs, sig=signal.SIGTERM), indent=2))
    elif args.what == "batch-kill":
        print(json.dumps(batch_kill_campaign(args.runs), indent=2))
    else:
        print(json.dumps(concurrent_campaign(args.trials), indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
