"""usdmorph batch: the rows of a manifest on a local pool of N at a time or on the workers
of a Dask distributed cluster (each row as ``rows.run_row``), the summary, and the dry run.
"""

from __future__ import annotations

import contextlib
import logging
import os
import time
from dataclasses import asdict

from .._version import __version__
from ..errors import UsageError
from ..runtime import progress
from .rows import Row, RowResult, run_row, stop_children

log = logging.getLogger("usdmorph")


def run_local(rows: list[Row], workers: int, force: bool, retries: int, threads: int, done=None,
              log_dir: str | None = None) -> list[RowResult]:
    """``workers`` rows at a time on this machine."""
    from concurrent.futures import ThreadPoolExecutor, as_completed

    pool = ThreadPoolExecutor(max_workers=workers, thread_name_prefix="usdmorph-row")
    try:
        futures = [pool.submit(run_row, row, force, retries, threads, log_dir) for row in rows]
        results = _collect(as_completed(futures), done)
    except BaseException:
        pool.shutdown(wait=False, cancel_futures=True)
        stop_children()
        raise
    pool.shutdown(wait=True)
    return results


def _collect(finished, done) -> list[RowResult]:
    """The rows' results as their futures finish (``done`` told of each), in row order."""
    results = []
    for future in finished:
        results.append(future.result())
        if done:
            done(results[-1])
    return sorted(results, key=lambda r: r.row)


def run_dask(rows: list[Row], client, force: bool, retries: int, threads: int, done=None,
             log_dir: str | None = None) -> list[RowResult]:
    """The rows as tasks of a Dask distributed ``client``: each a ``run_row`` call on a worker,
    which must see the same paths (shared storage) and have usdmorph installed."""
    from distributed import as_completed

    futures = [client.submit(run_row, row, force, retries, threads, log_dir,
                             key=f"usdmorph-row-{row.number}-{os.getpid()}-{time.time_ns()}", pure=False) for row in rows]
    try:
        return _collect(as_completed(futures), done)
    except BaseException:
        client.cancel(futures)
        raise


def open_cluster(scheduler: str | None, local_cluster: int | None):
    """(client, cluster or None, description) for ``--scheduler`` or ``--local-cluster``."""
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        raise UsageError("--scheduler and --local-cluster need Dask distributed; "
                         "pip install 'usdmorph[farm]' (or distributed).") from None
    if scheduler:
        try:
            client = Client(scheduler, timeout="20s")
        except (OSError, TimeoutError) as exc:
            raise UsageError(f"cannot reach the Dask scheduler at {scheduler!r} ({exc}); check the address.") from None
        return client, None, f"dask {scheduler}"
    cluster = LocalCluster(n_workers=local_cluster, threads_per_worker=1, processes=True, host="127.0.0.1",
                           dashboard_address=None)
    return Client(cluster), cluster, f"dask LocalCluster, {local_cluster} workers"


def summary(manifest: str, executor: str, results: list[RowResult], seconds: float) -> dict:
    counts = {s: sum(r.status == s for r in results) for s in ("ok", "skipped", "failed")}
    return {"usdmorph": __version__, "manifest": os.path.abspath(manifest), "executor": executor,
            "seconds": round(seconds, 3), "counts": counts, "rows": [asdict(r) for r in results]}


def table(results: list[RowResult]) -> list[str]:
    """The summary as text lines, one per row."""
    lines = [f"{'row':>4}  {'status':<8} {'exit':>4} {'tries':>5} {'seconds':>8}  output / error"]
    for r in results:
        detail = r.output if r.status != "failed" else f"{r.output}: {r.message}"
        lines.append(f"{r.row:>4}  {r.status:<8} {r.exit_code:>4} {r.attempts:>5} {r.seconds:>8.1f}  {detail}")
    return lines


def with_progress(total: int, enabled: bool):
    """(context manager, callback per finished row) for a bar over the rows."""
    ctx = progress.steps(enabled=enabled, total=total, unit="row", what="batch")

    def done(result: RowResult) -> None:
        level = logging.WARNING if result.status == "failed" else logging.INFO
        log.log(level, "row %d %s in %.1f s: %s%s", result.row, result.status, result.seconds, result.output,
                f" ({result.message})" if result.message else "")
        for line in result.warnings or []:
            log.warning("row %d: %s", result.row, line)
        progress.advance(f"row {result.row} {result.status}")

    return ctx, done


def plan(rows: list[Row], force: bool) -> list[dict]:
    """What a batch would do with each row, without running it: "make" (no output yet), "skip"
    (up to date), "remake" (made from other inputs or options, or --force) or "refuse" (an
    output usdmorph did not make: the row would fail with exit 73)."""
    from ..options import MorphOptions, from_namespace, morph_parser
    from ..write import digest

    out = []
    for row in rows:
        options = from_namespace(MorphOptions, morph_parser().parse_args(row.argv()[1:]))
        state = digest.status(row.output, options)
        action = {"missing": "make", "current": "skip", "stale": "remake", "foreign": "refuse"}[state]
        if force and state != "missing":
            action = "remake"
        out.append({"row": row.number, "action": action, "output": row.output})
    return out


def make_log_dir(log_dir: str | None) -> str | None:
    """``--log-dir`` made absolute and created (None: no row logs)."""
    if not log_dir:
        return None
    try:
        os.makedirs(log_dir, exist_ok=True)
    except OSError as exc:
        raise UsageError(f"cannot create --log-dir {log_dir!r}: {exc.strerror}; choose another folder.") from None
    return os.path.abspath(log_dir)


@contextlib.contextmanager
def executor(scheduler: str | None, local_cluster: int | None, workers: int):
    """Yield (Dask client or None for the local pool, a description of where the rows run);
    a cluster started for the batch is closed after it."""
    if not (scheduler or local_cluster):
        yield None, f"local, {workers} at a time"
        return
    client, cluster, where = open_cluster(scheduler, local_cluster)
    try:
        yield client, where
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
