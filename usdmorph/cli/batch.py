"""``usdmorph batch MANIFEST``: its options from the table, and the summary it prints and writes."""

from __future__ import annotations

import argparse
import logging
import os
import time

from ..errors import ExitCode
from ..files import write_json_atomic
from ..options import BatchOptions, batch_parser, from_namespace


def parser() -> argparse.ArgumentParser:
    return batch_parser()


def run(args: argparse.Namespace, logger: logging.Logger) -> tuple[int, dict]:
    """(exit code, the summary, which --json prints)."""
    o = from_namespace(BatchOptions, args)
    from ..farm import batch
    from ..farm.manifest import read_manifest

    rows = read_manifest(o.manifest)
    if o.dry_run:
        actions = batch.plan(rows, o.force)
        for a in actions:
            logger.info("row %4d  %-7s %s", a["row"], a["action"], a["output"])
        counts = {k: sum(a["action"] == k for a in actions) for k in ("make", "skip", "remake", "refuse")}
        logger.info("batch (dry run): %s", ", ".join(f"{v} to {k}" for k, v in counts.items()))
        return int(ExitCode.OK), {"rows": actions, "counts": counts}
    cores = os.cpu_count() or 1
    workers = o.workers or o.local_cluster or cores
    threads = o.threads or max(1, cores // workers)
    summary_path = o.summary or os.path.splitext(o.manifest)[0] + ".summary.json"
    log_dir = batch.make_log_dir(o.log_dir)
    ctx, done = batch.with_progress(len(rows), not args.no_progress)
    started = time.perf_counter()
    with batch.executor(o.scheduler, o.local_cluster, workers) as (client, where):
        logger.info("batch: %d rows from %s on %s, %d threads each", len(rows), o.manifest, where, threads)
        with ctx:
            if client is not None:
                results = batch.run_dask(rows, client, o.force, o.retries, threads, done, log_dir)
            else:
                results = batch.run_local(rows, workers, o.force, o.retries, threads, done, log_dir)
    report = batch.summary(o.manifest, where, results, time.perf_counter() - started)
    for line in batch.table(results):
        logger.info("%s", line)
    counts = report["counts"]
    logger.info("batch: %d made, %d up to date, %d failed in %.1f s; summary in %s", counts["ok"], counts["skipped"],
                counts["failed"], report["seconds"], summary_path)
    try:
        write_json_atomic(summary_path, report, sort_keys=False)
    except OSError as exc:
        logger.error("cannot write the summary %s: %s", summary_path, exc.strerror)
    return int(ExitCode.ROWS_FAILED if counts["failed"] else ExitCode.OK), report
