"""Run a step in a child process, so that a library crash, hang or memory blow-up on a bad
input becomes an error message instead of taking the run down (shared/faults.md R1).

The child is started with ``spawn`` (no inherited threads or locks), caps its own address
space, runs one function of usdmorph and sends back its result or its ``UsdMorphError``.
"""

from __future__ import annotations

import contextlib
import importlib
import multiprocessing
import os
import signal
import tempfile
import time
import traceback

from .errors import InputError, ResourceError, UsdMorphError, library_text, quote_path, safe_text

DEFAULT_TIMEOUT_S = 120.0


def default_memory_mb() -> int:
    """Half the machine's memory, between 2 GiB and 16 GiB (pxr alone maps about 1.2 GiB)."""
    try:
        total = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES") // (1024 * 1024)
    except (ValueError, OSError):
        total = 8192
    return int(max(2048, min(16384, total // 2)))


def _child(conn, module: str, func: str, kwargs: dict, memory_mb: int, stderr_path: str) -> None:
    # what the libraries print (USD's crash reports, libpng's complaints) goes to a file the
    # parent reads, not onto the user's terminal
    fd = os.open(stderr_path, os.O_WRONLY | os.O_APPEND)
    os.dup2(fd, 2)
    os.close(fd)
    try:
        if memory_mb:
            import resource

            limit = int(memory_mb) * 1024 * 1024
            resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
        result = getattr(importlib.import_module(module), func)(**kwargs)
        message = ("ok", result)
    except UsdMorphError as exc:
        message = ("error", exc)
    except MemoryError:
        message = ("memory", "")
    except BaseException as exc:  # noqa: BLE001 - report, the parent decides
        text = safe_text(exc)
        if "bad_alloc" in text or "out of memory" in text.lower():
            message = ("memory", text)
        else:
            message = ("bug", f"{type(exc).__name__}: {text}\n{traceback.format_exc()}")
    try:
        conn.send(message)
    except Exception as exc:  # noqa: BLE001 - e.g. an unpicklable result
        conn.send(("bug", f"cannot return the result: {safe_text(exc)}"))
    conn.close()


def _child_failure(exc: UsdMorphError) -> UsdMorphError:
    """Mark an error as the child's crash or timeout (not its own verdict on the input)."""
    exc.child_failure = True
    return exc


def _signal_name(code: int) -> str:
    try:
        return signal.Signals(-code).name
    except ValueError:
        return f"signal {-code}"


def run_isolated(module: str, func: str, kwargs: dict, *, what: str, path: str,
                 timeout: float = DEFAULT_TIMEOUT_S, memory_mb: int | None = None):
    """Call ``module.func(**kwargs)`` in a child process and return its result.

    ``what`` and ``path`` name the work and the file for messages ("reading", 'cat.usdc').
    A crash, a timeout or running out of memory in the child raises a ``UsdMorphError``
    naming the file; the child's own ``UsdMorphError`` is raised as it is.
    """
    memory_mb = default_memory_mb() if memory_mb is None else memory_mb
    ctx = multiprocessing.get_context("spawn")
    receiver, sender = ctx.Pipe(duplex=False)
    err_fd, err_path = tempfile.mkstemp(prefix="usdmorph-child-", suffix=".log")
    os.close(err_fd)
    proc = ctx.Process(target=_child, args=(sender, module, func, kwargs, memory_mb, err_path), daemon=True)
    try:
        proc.start()
        sender.close()
        return _wait(proc, receiver, what=what, path=path, timeout=timeout, memory_mb=memory_mb, err_path=err_path)
    finally:
        with contextlib.suppress(OSError):
            os.remove(err_path)


def _last_words(err_path: str) -> str:
    try:
        with open(err_path, "rb") as f:
            lines = [ln for ln in f.read()[-4096:].decode("utf-8", "replace").splitlines() if ln.strip()]
    except OSError:
        return ""
    return f" (its last words: {library_text(lines[-1], 160)})" if lines else ""


def _wait(proc, receiver, *, what, path, timeout, memory_mb, err_path):
    deadline = time.monotonic() + timeout
    message = None
    try:
        while message is None:
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                raise _child_failure(InputError(
                    f"{what} {quote_path(path)} did not finish within {timeout:g} s and was stopped; the file may be "
                    "corrupt or hostile (e.g. nested without end). Re-export it, or raise --read-timeout if it is just large."
                ))
            if receiver.poll(min(remaining, 0.5)):
                try:
                    message = receiver.recv()
                except EOFError:
                    break
            elif not proc.is_alive() and not receiver.poll(0):
                break
    finally:
        if message is None or proc.is_alive():
            proc.join(timeout=2.0 if message is not None else 0.1)
            if proc.is_alive():
                proc.kill()
            proc.join()
        receiver.close()
    if message is None:
        code = proc.exitcode
        if code is not None and code < 0 and -code == signal.SIGKILL:
            raise ResourceError(
                f"{what} {quote_path(path)} was killed (SIGKILL), most likely out of memory; "
                f"give it more with --read-memory-mb (now {memory_mb}) or free memory on this machine."
            )
        if code is not None and code < 0:
            raise _child_failure(InputError(
                f"{what} {quote_path(path)} crashed the USD library ({_signal_name(code)}){_last_words(err_path)}; the file "
                "is corrupt or was changed while it was read. Re-export it, or check it with usdchecker."
            ))
        raise InputError(f"{what} {quote_path(path)} stopped unexpectedly (exit {code}); re-export the file.")
    kind, value = message
    if kind == "ok":
        return value
    if kind == "error":
        raise value
    if kind == "memory":
        raise ResourceError(
            f"{what} {quote_path(path)} needs more than the {memory_mb} MiB allowed; "
            "raise --read-memory-mb if the file is legitimately this large."
        )
    raise RuntimeError(f"{what} {safe_text(path)} failed in the child process: {value}")
