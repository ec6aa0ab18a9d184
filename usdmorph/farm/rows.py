"""The batch row protocol: what one manifest row is (``Row``), the ``usdmorph morph``
command it runs in its own process, and what came of it (``RowResult``). Both executors
(``farm/batch.py``: a local pool, Dask workers) run ``run_row``, so they make the same files.

A row in its own process cannot take the others down when it crashes, and frees all its
memory when it ends. Each row is run with ``--skip-unchanged`` (an output already made from
the same inputs and options is skipped; one made from others is made again) unless the batch
is ``--force``d, and retried after failures that may pass on a second try.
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
from dataclasses import dataclass

from ..errors import ExitCode
from ..runtime.lifecycle import PARENT_ENV

log = logging.getLogger("usdmorph")


#: exit codes that a second try cannot change: the command line or the inputs are wrong
FINAL = frozenset({int(ExitCode.USAGE), int(ExitCode.DATA), int(ExitCode.NO_INPUT), int(ExitCode.CANT_CREATE)})


_children: set = set()  # running row processes (local executor), ended when the batch is stopped


_children_lock = threading.Lock()


@dataclass(frozen=True)
class Row:
    """One manifest row, checked: its paths absolute, its options as morph arguments."""

    number: int  # 1-based, as a person counts the rows (a CSV's header is not one)
    source: str
    target: str
    output: str
    args: tuple[str, ...]  # the row's options as morph command-line arguments

    def argv(self) -> list[str]:
        return ["morph", self.source, self.target, "-o", self.output, *self.args]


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
    env[PARENT_ENV] = str(os.getpid())  # the row ends when this process dies (runtime/lifecycle.die_with_parent)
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

