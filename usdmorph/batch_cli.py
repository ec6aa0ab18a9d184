"""``usdmorph batch MANIFEST``: its options, and the summary it prints and writes."""

from __future__ import annotations

import argparse
import json
import logging
import os
import time

from .errors import ExitCode, UsageError


def build_batch_parser() -> argparse.ArgumentParser:
    from .cli import add_logging

    p = argparse.ArgumentParser(
        prog="usdmorph batch",
        description="Morph every pair a manifest lists (JSON: a list of objects; CSV: a header and a row per pair; keys "
        "source, target, output and any morph option by its long name, e.g. frames, source_prim). Each row runs as its "
        "own usdmorph morph process; a failing row does not stop the others.",
        epilog="exit codes: 0 every row made or up to date, 1 some rows failed (see the summary), 64 bad manifest "
        "or options, 66 no manifest, 130 interrupted, 143 terminated.",
    )
    p.add_argument("manifest", help="rows to morph (.json or .csv); relative paths are relative to it")
    g = p.add_argument_group("where the rows run")
    g.add_argument("--workers", type=int, metavar="N", help="rows at a time on this machine (default: the core count)")
    g.add_argument("--scheduler", metavar="ADDRESS", help="run the rows on this Dask distributed scheduler (tcp://host:8786)")
    g.add_argument("--local-cluster", type=int, metavar="N", help="start a Dask LocalCluster of N workers and run the rows on it")
    g.add_argument("--threads", type=int, metavar="N",
                   help="threads per row (default: the core count / workers, at least 1)")
    g = p.add_argument_group("what runs")
    g.add_argument("--force", action="store_true", help="make every row again, even those whose output is up to date")
    g.add_argument("--dry-run", action="store_true",
                   help="say what each row would do (make, skip, remake, refuse) and run nothing")
    g.add_argument("--retries", type=int, default=0, metavar="N",
                   help="try a failed row up to N more times (not when the inputs or options are wrong: exit 64-66, 73)")
    g = p.add_argument_group("reporting")
    g.add_argument("--summary", metavar="FILE.json", help="write the summary here (default: <manifest>.summary.json beside it)")
    g.add_argument("--json", action="store_true", help="print the summary as JSON on stdout")
    g.add_argument("--log-dir", metavar="DIR", help="each row's own log, at debug level, in DIR/rowNNNN.log")
    add_logging(p)
    return p


def run_batch_command(args: argparse.Namespace, logger: logging.Logger) -> tuple[int, dict]:
    """(exit code, the summary, which --json prints)."""
    from . import batch
    from .manifest import read_manifest

    if sum(x is not None for x in (args.workers, args.scheduler, args.local_cluster)) > 1:
        raise UsageError("choose one of --workers, --scheduler and --local-cluster.")
    if args.retries < 0:
        raise UsageError(f"--retries {args.retries} must be 0 or more.")
    for name in ("workers", "local_cluster", "threads"):
        value = getattr(args, name)
        if value is not None and value < 1:
            raise UsageError(f"--{name.replace('_', '-')} {value} must be at least 1.")
    rows = read_manifest(args.manifest)
    if args.dry_run:
        actions = batch.plan(rows, args.force)
        for a in actions:
            logger.info("row %4d  %-7s %s", a["row"], a["action"], a["output"])
        counts = {k: sum(a["action"] == k for a in actions) for k in ("make", "skip", "remake", "refuse")}
        logger.info("batch (dry run): %s", ", ".join(f"{v} to {k}" for k, v in counts.items()))
        return int(ExitCode.OK), {"rows": actions, "counts": counts}
    cores = os.cpu_count() or 1
    workers = args.workers or args.local_cluster or cores
    threads = args.threads or max(1, cores // workers)
    summary_path = args.summary or os.path.splitext(args.manifest)[0] + ".summary.json"
    log_dir = os.path.abspath(args.log_dir) if args.log_dir else None
    if log_dir:
        try:
            os.makedirs(log_dir, exist_ok=True)
        except OSError as exc:
            raise UsageError(f"cannot create --log-dir {args.log_dir!r}: {exc.strerror}; choose another folder.") from None
    ctx, done = batch.with_progress(len(rows), not args.no_progress)
    started = time.perf_counter()
    client = cluster = None
    try:
        if args.scheduler or args.local_cluster:
            client, cluster, executor = batch.open_cluster(args.scheduler, args.local_cluster)
        else:
            executor = f"local, {workers} at a time"
        logger.info("batch: %d rows from %s on %s, %d threads each", len(rows), args.manifest, executor, threads)
        with ctx:
            if client is not None:
                results = batch.run_dask(rows, client, args.force, args.retries, threads, done, log_dir)
            else:
                results = batch.run_local(rows, workers, args.force, args.retries, threads, done, log_dir)
    finally:
        if client is not None:
            client.close()
        if cluster is not None:
            cluster.close()
    report = batch.summary(args.manifest, executor, results, time.perf_counter() - started)
    for line in batch.table(results):
        logger.info("%s", line)
    counts = report["counts"]
    logger.info("batch: %d made, %d up to date, %d failed in %.1f s; summary in %s", counts["ok"], counts["skipped"],
                counts["failed"], report["seconds"], summary_path)
    try:
        tmp = summary_path + ".tmp"
        with open(tmp, "w", encoding="utf-8") as f:
            json.dump(report, f, indent=2)
            f.write("\n")
        os.replace(tmp, summary_path)
    except OSError as exc:
        logger.error("cannot write the summary %s: %s", summary_path, exc.strerror)
    return int(ExitCode.ROWS_FAILED if counts["failed"] else ExitCode.OK), report
