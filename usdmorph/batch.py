"""usdmorph batch: the rows of a manifest, each run as its own ``usdmorph morph`` process, on a
local pool of N at a time or on the workers of a Dask distributed cluster.

Both executors run the same function, ``run_row``, on the same arguments, so they make the
same files. A row in its own process cannot take the others down when it crashes, and frees
all its memory when it ends. Each row is run with ``--skip-unchanged`` (an output already made
from the same inputs and options is skipped; one made from others is made again) unless the
batch is ``--force``d, and retried after failures that may pass on a second try.
"""

from __future__ import annotations

import json
import logging
import os
import socket
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import asdict, dataclass

from . import __version__, progress
from .cli import PARENT_ENV
from .errors import ExitCode, UsageError
from .manifest import Row

log = logging.getLogger("usdmorph")

#: exit codes that a second try cannot change: the command line or the inputs are wrong
FINAL = frozenset({int(ExitCode.USAGE), int(ExitCode.DATA), int(ExitCode.NO_INPUT), int(ExitCode.CANT_CREATE)})

_children: set = set()  # running row processes (local executor), ended when the batch is stopped
_children_lock = threading.Lock()


@dataclass
class RowResult:
    row: int
    source: str
    target: str
    output: str
    status: str  # "ok", "skipped" or "failed"
    exit_code: int
    attempts: int
    seconds: float
    message: str  # the last error line of a failed row, else ""
    host: str
    job_digest: str = ""
    warnings: list[str] | None = None  # what the row's morph warned about (flipped triangles, missing tiles, ...)
    log: str = ""  # the row's own log file (--log-dir), if any


def row_log(row: Row, log_dir: str | None) -> str:
    return os.path.join(log_dir, f"row{row.number:04d}.log") if log_dir else ""


def row_command(row: Row, force: bool, threads: int, report: str, log_dir: str | None = None) -> list[str]:
    """The morph command a row runs (a list for subprocess). A row's own --report and
    --threads win over the batch's."""
    argv = [sys.executable, "-m", "usdmorph", *row.argv(), "--log-level", "warning", "--no-progress"]
    if log_dir:
        argv += ["--log-file", row_log(row, log_dir)]
    if "--report" not in row.args:
        argv += ["--report", report]
    argv += ["--force"] if force else ["--skip-unchanged"]
    if threads and "--threads" not in row.args:
        argv += ["--threads", str(threads)]
    return argv


def _report_path(row: Row, default: str) -> str:
    args = list(row.args)
    return args[args.index("--report") + 1] if "--report" in args else default


def run_row(row: Row, force: bool = False, retries: int = 0, threads: int = 0, log_dir: str | None = None) -> RowResult:
    """Run one row to its end, retrying up to ``retries`` times after a failure that is not
    FINAL (a crash, a lock held by another run, an I/O error, memory). Runs on any worker."""
    started = time.perf_counter()
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    env[PARENT_ENV] = str(os.getpid())  # the row ends when this process dies (cli._die_with_parent)
    if threads:  # numba reads its pool size when it starts
        env["NUMBA_NUM_THREADS"] = str(threads)
    code, message, report = 0, "", {}
    attempt = 0
    for attempt in range(1, retries + 2):
        with tempfile.TemporaryDirectory(prefix="usdmorph-row-") as scratch:
            path = os.path.join(scratch, "report.json")
            code, stderr = _run(row_command(row, force, threads, path, log_dir), env)
            report = _read_json(_report_path(row, path)) if code == 0 else {}
        message = "" if code == 0 else _last_error(stderr, code)
        if code == 0 or code in FINAL:
            break
        if attempt <= retries:
            log.warning("row %d failed (exit %d: %s); trying again (%d of %d)", row.number, code, message, attempt, retries)
    status = "failed" if code else "skipped" if report.get("skipped") else "ok"
    warnings = [ln.removeprefix("usdmorph: ").strip() for ln in stderr.splitlines()
                if ln.startswith("usdmorph: ") and not ln.startswith("usdmorph: error:")]
    return RowResult(row=row.number, source=row.source, target=row.target, output=row.output, status=status,
                     exit_code=code, attempts=attempt, seconds=round(time.perf_counter() - started, 3), message=message,
                     host=socket.gethostname(), job_digest=str(report.get("job_digest", "")), warnings=warnings,
                     log=row_log(row, log_dir))


def _run(argv: list[str], env: dict) -> tuple[int, str]:
    proc = subprocess.Popen(argv, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, env=env)
    with _children_lock:
        _children.add(proc)
    try:
        _out, err = proc.communicate()
    finally:
        with _children_lock:
            _children.discard(proc)
    code = proc.returncode
    return (128 - code if code < 0 else code), err or ""  # killed by signal s: 128 + s, as a shell says


def _last_error(stderr: str, code: int) -> str:
    lines = [ln.strip() for ln in stderr.splitlines() if ln.strip()]
    errors = [ln for ln in lines if ln.startswith("usdmorph: error:")]
    if errors:
        return errors[-1].removeprefix("usdmorph: error: ")
    if code > 128:
        return f"killed by signal {code - 128}" + (f" ({lines[-1]})" if lines else "")
    return lines[-1] if lines else f"exit {code}"


def _read_json(path: str) -> dict:
    try:
        with open(path, encoding="utf-8") as f:
            return json.load(f)
    except (OSError, ValueError):
        return {}


def stop_children() -> None:
    """End the row processes still running (the batch was interrupted)."""
    with _children_lock:
        running = list(_children)
    for proc in running:
        proc.terminate()
    for proc in running:
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()


def run_local(rows: list[Row], workers: int, force: bool, retries: int, threads: int, done=None,
              log_dir: str | None = None) -> list[RowResult]:
    """``workers`` rows at a time on this machine."""
    from concurrent.futures import ThreadPoolExecutor, as_completed

    results = []
    pool = ThreadPoolExecutor(max_workers=workers, thread_name_prefix="usdmorph-row")
    try:
        futures = [pool.submit(run_row, row, force, retries, threads, log_dir) for row in rows]
        for future in as_completed(futures):
            results.append(future.result())
            if done:
                done(results[-1])
    except BaseException:
        pool.shutdown(wait=False, cancel_futures=True)
        stop_children()
        raise
    pool.shutdown(wait=True)
    return sorted(results, key=lambda r: r.row)


def run_dask(rows: list[Row], client, force: bool, retries: int, threads: int, done=None,
             log_dir: str | None = None) -> list[RowResult]:
    """The rows as tasks of a Dask distributed ``client``: each a ``run_row`` call on a worker,
    which must see the same paths (shared storage) and have usdmorph installed."""
    from distributed import as_completed

    futures = [client.submit(run_row, row, force, retries, threads, log_dir,
                             key=f"usdmorph-row-{row.number}-{os.getpid()}-{time.time_ns()}", pure=False) for row in rows]
    results = []
    try:
        for future in as_completed(futures):
            results.append(future.result())
            if done:
                done(results[-1])
    except BaseException:
        client.cancel(futures)
        raise
    return sorted(results, key=lambda r: r.row)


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
    from . import digest
    from .cli import build_parser, morph_kwargs
    from .pipeline import morph_options

    out = []
    for row in rows:
        args = build_parser().parse_args(row.argv()[1:])
        options = morph_options(**morph_kwargs(args))
        state = digest.status(row.output, options)
        action = {"missing": "make", "current": "skip", "stale": "remake", "foreign": "refuse"}[state]
        if force and state != "missing":
            action = "remake"
        out.append({"row": row.number, "action": action, "output": row.output})
    return out
