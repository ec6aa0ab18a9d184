"""Run a step in a child process, so that a library crash, hang or memory blow-up on a bad
input becomes an error message instead of taking the run down (shared/faults.md R1).

The child is a fresh interpreter started with ``subprocess`` (no inherited threads or locks).
``multiprocessing`` is not used on purpose: its ``spawn`` start re-imports the caller's main
script in the child, so a TD's script calling ``usdmorph.morph()`` at top level would run again.
The child caps its own address space, runs one function of usdmorph, and sends back its result
or its ``UsdMorphError``; what the libraries print goes to a log the parent reads.
"""

from __future__ import annotations

import contextlib
import importlib
import os
import pickle
import signal
import subprocess
import sys
import tempfile
import traceback

from ..errors import (
    InputError,
    ResourceError,
    UsdMorphError,
    library_text,
    quote_path,
    safe_text,
)

DEFAULT_TIMEOUT_S = 120.0

#: The reader's budget grows with what it reads (``read_budget``): a floor that the USD library
#: and numpy need to start and to read a small mesh (measured: 1.3 GiB of address space for the
#: box sample, 1.7 GiB for a 1M-triangle .usdc of 9.6 MiB, 2 GiB for its 56 MiB .usda), plus so
#: much per MiB of the layers, never more than the defaults. A few-KB file that makes the reader
#: loop or nest without end is then stopped within about 10 s and 2 GiB instead of 120 s and
#: half the machine (faults.md C2, C6).
READ_FLOOR_MB = 2048
READ_MB_PER_MB = 24
READ_FLOOR_S = 10.0
READ_S_PER_MB = 2.0


def default_memory_mb() -> int:
    """Half the machine's memory, between 2 GiB and 16 GiB (pxr alone maps about 1.2 GiB)."""
    try:
        total = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES") // (1024 * 1024)
    except (ValueError, OSError):
        total = 8192
    return int(max(2048, min(16384, total // 2)))


#: USD files beside an input layer (its folder and the folders below it, so many at most) count
#: towards its budget: the references, payloads and sublayers it may compose, which cannot be
#: listed without parsing it in this process (faults.md R1)
NEIGHBOUR_FILES = 2000
USD_SUFFIXES = (".usd", ".usda", ".usdc", ".usdz")


def _layers_near(path: str) -> set[str]:
    """The layer and the USD files in its folder and below (at most ``NEIGHBOUR_FILES``)."""
    out = {os.path.realpath(path)}
    folder = os.path.dirname(os.path.abspath(path))
    seen = 0
    for root, dirs, files in os.walk(folder):
        dirs[:] = [d for d in dirs if not d.startswith(".")]  # not our own staging folders
        for name in files:
            seen += 1
            if seen > NEIGHBOUR_FILES:
                return out
            if name.lower().endswith(USD_SUFFIXES):
                out.add(os.path.realpath(os.path.join(root, name)))
    return out


def read_budget(paths) -> tuple[float, int]:
    """(seconds, MiB of address space) the reader child may take for the layers ``paths``:
    ``READ_FLOOR_S`` + ``READ_S_PER_MB`` a MiB, at most ``DEFAULT_TIMEOUT_S``; ``READ_FLOOR_MB`` +
    ``READ_MB_PER_MB`` a MiB, at most ``default_memory_mb()``. The MiB are those of the layers
    and of the USD files beside them (``_layers_near``: what they may reference); files that are
    not there count 0 (the reader says so)."""
    files: set[str] = set()
    for p in paths:
        files |= _layers_near(p) if os.path.isfile(p) else set()
    size_mb = 0.0
    for p in files:
        try:
            size_mb += os.path.getsize(p) / 2**20
        except OSError:
            pass
    seconds = min(DEFAULT_TIMEOUT_S, READ_FLOOR_S + READ_S_PER_MB * size_mb)
    memory = min(default_memory_mb(), int(READ_FLOOR_MB + READ_MB_PER_MB * size_mb))
    return round(seconds, 1), memory


def _before_job(module) -> None:
    """The module's ``before_job()``, once, before the address-space cap: what its libraries
    start once per process (USD's registries and worker threads) is started uncapped. A thread
    started under the cap can fail to map its stack, and USD then aborts."""
    hook = getattr(module, "before_job", None)
    if hook is not None and not getattr(module, "_usdmorph_before_job_done", False):
        hook()
        module._usdmorph_before_job_done = True


def child_main(ahead: str = "", nice: int = 0) -> None:
    """The child's side: a pickled job on stdin, a pickled answer on the original stdout.
    ``ahead``: a module to import while the job has not come yet (a ``Child`` started early);
    ``nice``: so much lower a priority (a child started long before its job yields the cores
    to the parent meanwhile; once the parent waits for it, it has them)."""
    if nice:
        with contextlib.suppress(OSError, AttributeError):
            os.nice(nice)
    if ahead:
        with contextlib.suppress(Exception):  # the job's own import reports any failure
            _before_job(importlib.import_module(ahead))
    job = pickle.load(sys.stdin.buffer)
    answer_fd = os.dup(1)
    fd = os.open(job["stderr_path"], os.O_WRONLY | os.O_APPEND)
    os.dup2(fd, 2)  # USD's crash reports, libpng's complaints ...
    os.dup2(fd, 1)  # ... and anything a library prints on stdout, away from the answer
    os.close(fd)
    sys.path[:] = job["sys_path"]
    try:
        module = importlib.import_module(job["module"])
        _before_job(module)
        if job["memory_mb"]:
            import resource

            limit = int(job["memory_mb"]) * 1024 * 1024
            resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
        result = getattr(module, job["func"])(**job["kwargs"])
        message = ("ok", result)
    except UsdMorphError as exc:
        message = ("error", exc)
    except MemoryError:
        message = ("memory", "")
    except BaseException as exc:  # noqa: BLE001 - report, the parent decides
        text = safe_text(exc)
        low = text.lower()
        starved = job["memory_mb"] and isinstance(exc, SystemError) and "without setting an exception" in low
        if ("bad_alloc" in text or "out of memory" in low or "failed to map segment" in low
                or "cannot allocate memory" in low or starved):
            # starved: under the address-space cap CPython's own allocations (compiling a module,
            # say) can fail without a MemoryError, as "returned NULL without setting an exception"
            message = ("memory", text)
        else:
            message = ("bug", f"{type(exc).__name__}: {text}\n{traceback.format_exc()}")
    try:
        data = pickle.dumps(message, protocol=pickle.HIGHEST_PROTOCOL)
    except Exception as exc:  # noqa: BLE001 - e.g. an unpicklable result
        data = pickle.dumps(("bug", f"cannot return the result: {safe_text(exc)}"))
    with os.fdopen(answer_fd, "wb") as out:
        out.write(data)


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
    with Child(module) as child:
        return child.call(func, kwargs, what=what, path=path, timeout=timeout, memory_mb=memory_mb)


class Child:
    """A child process started before its job is known, so that its interpreter and the
    libraries of ``module`` load while this process does other work (the verifier starts as
    the files are being written). ``run`` sends the job once; leaving the ``with`` block kills
    a child that was never given one."""

    def __init__(self, module: str, nice: int = 0):
        here = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
        code = (f"import sys; sys.path.insert(0, {here!r}); from usdmorph.runtime.isolate import child_main; "
                f"child_main({module!r}, {int(nice)})")
        self.module = module
        # one BLAS thread: the child does no linear algebra, and each of OpenBLAS's threads maps
        # buffers that count against the address-space cap
        env = dict(os.environ, OPENBLAS_NUM_THREADS="1")
        self.proc = subprocess.Popen([sys.executable, "-c", code], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                     stderr=subprocess.DEVNULL, close_fds=True, env=env)

    def __enter__(self) -> Child:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def close(self) -> None:
        """End the child if it was never given its job (or is still at it)."""
        if self.proc.returncode is None:
            self.proc.kill()
            with contextlib.suppress(Exception):
                self.proc.communicate()

    def call(self, func: str, kwargs: dict, *, what: str, path: str, timeout: float = DEFAULT_TIMEOUT_S,
            memory_mb: int | None = None):
        """``self.module.func(**kwargs)`` in the child (see ``run_isolated``)."""
        memory_mb = default_memory_mb() if memory_mb is None else memory_mb
        err_fd, err_path = tempfile.mkstemp(prefix="usdmorph-child-", suffix=".log")
        os.close(err_fd)
        job = pickle.dumps({"module": self.module, "func": func, "kwargs": kwargs, "memory_mb": memory_mb,
                            "stderr_path": err_path, "sys_path": [p or os.getcwd() for p in sys.path]})
        proc = self.proc
        try:
            try:
                out, _ = proc.communicate(job, timeout=timeout)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.communicate()
                raise _child_failure(InputError(
                    f"{what} {quote_path(path)} did not finish within {timeout:g} s and was stopped; the file may be "
                    "corrupt or hostile (e.g. nested without end). Re-export it, or raise --read-timeout if it is just large."
                )) from None
            except BaseException:  # SIGTERM, Ctrl-C: never leave the child behind
                proc.kill()
                proc.wait()
                raise
            return _answer(proc.returncode, out, what=what, path=path, memory_mb=memory_mb, err_path=err_path)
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


def _answer(code: int, out: bytes, *, what: str, path: str, memory_mb: int, err_path: str):
    message = None
    if out:
        try:
            message = pickle.loads(out)
        except Exception:  # noqa: BLE001 - a child killed mid-write
            message = None
    if message is None:
        if code < 0 and -code == signal.SIGKILL:
            raise ResourceError(
                f"{what} {quote_path(path)} was killed (SIGKILL), most likely out of memory; "
                f"give it more with --read-memory-mb (now {memory_mb}) or free memory on this machine."
            )
        if code < 0:
            raise _child_failure(InputError(
                f"{what} {quote_path(path)} crashed the USD library ({_signal_name(code)}){_last_words(err_path)}; "
                "the file is corrupt or was changed while it was read. Re-export it, or check it with usdchecker."
            ))
        raise InputError(f"{what} {quote_path(path)} stopped unexpectedly (exit {code}){_last_words(err_path)}; "
                         "re-export the file.")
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
