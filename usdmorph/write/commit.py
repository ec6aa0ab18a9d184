"""Outputs are staged beside the destination, verified, and committed by one rename; a failure
or a kill at any moment leaves the previous output as it was (shared/faults.md R3, R10).

Layout of one output ``morph/cat.usdc``::

    morph/cat.usdc                        the stage
    morph/cat_textures/<set>/*.exr        its EXRs; <set> is a digest of their bytes
    morph/.cat.usdc.lock                  only while a run writes it (hidden, like the staging folder)

Commit protocol, under the output's lock:
1. everything is written into ``morph/.cat.usdc.staging-XXXX/`` (same filesystem) and fsynced;
2. the texture set moves to ``morph/cat_textures/<set>/`` (a new name: nothing the current stage
   uses is touched);
3. the staged stage replaces ``morph/cat.usdc`` with ``os.replace``: the commit point;
4. texture sets the new stage does not use, and the staging folder, are removed.
A kill before 3 leaves the old stage with its old textures (plus a set nobody uses, which the
next run removes); a kill after 3 leaves the new output. Staging left by a killed run is removed
by the next run on the same output.
"""

from __future__ import annotations

import contextlib
import errno
import fcntl
import hashlib
import json
import os
import shutil
import signal
import socket
import tempfile
import threading
import time

from ..errors import LockedError, OutputError, WriteError, quote_path, safe_text
from ..files import hash_file

STAGE_EXTENSIONS = (".usda", ".usdc", ".usd")
_DISK_FULL = (errno.ENOSPC, errno.EDQUOT, errno.EFBIG)


def texture_dir_name(output: str) -> str:
    """The folder, beside ``output``, that holds its texture sets."""
    return os.path.splitext(os.path.basename(output))[0] + "_textures"


def _textures_of(output: str) -> str:
    return os.path.join(os.path.dirname(os.path.abspath(output)), texture_dir_name(output))


def _same(a: str, b: str) -> bool:
    try:
        return os.path.samefile(a, b)
    except OSError:
        return os.path.realpath(a) == os.path.realpath(b)


def os_error_text(exc: OSError) -> str:
    return safe_text(exc.strerror or exc)


def write_error(what: str, path: str, exc: OSError) -> WriteError:
    """A WriteError for an OSError, naming disk-full conditions plainly."""
    if exc.errno in _DISK_FULL:
        return WriteError(f"{what} {quote_path(path)} failed: {os_error_text(exc)} (disk full, quota or file-size limit); "
                          "free space or raise the limit. The previous output is unchanged.")
    return WriteError(f"{what} {quote_path(path)} failed: {os_error_text(exc)}; check the disk and permissions. "
                      "The previous output is unchanged.")


def check_output(output: str, inputs: list[str], force: bool) -> None:
    """Refuse an output that cannot be written, is an input, or exists without ``force``."""
    ext = os.path.splitext(output)[1].lower()
    if ext not in STAGE_EXTENSIONS:
        raise OutputError(f"output {quote_path(output)} must end in .usdc, .usda or .usd; change -o.")
    textures = _textures_of(output)
    for path in inputs:
        if not path:
            continue
        if os.path.exists(path) and os.path.exists(output) and _same(path, output):
            raise OutputError(f"output {quote_path(output)} is the input {quote_path(path)}; write to another file with -o.")
        if os.path.realpath(path).startswith(os.path.realpath(textures) + os.sep):
            raise OutputError(f"input {quote_path(path)} lies in the output's texture folder, which the morph replaces; "
                              "move it or change -o.")
    if os.path.isdir(output):
        raise OutputError(f"output {quote_path(output)} is a directory; give a file name like {os.path.join(output, 'morph.usdc')}.")
    if not force:
        for path in (output, textures):
            if os.path.exists(path):
                raise OutputError(f"output {quote_path(path)} exists; pass --force to replace it.")


def _writable_folder(path: str) -> str | None:
    """Why a file cannot be created at ``path`` (its folder missing, not a folder, read-only),
    or None when it can."""
    folder = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(folder):
        return f"its folder {quote_path(folder)} does not exist"
    if not os.access(folder, os.W_OK | os.X_OK):
        return f"its folder {quote_path(folder)} is not writable"
    if os.path.isdir(path):
        return "it is a folder"
    return None


def check_side_outputs(report: str | None, debug_images: str | None) -> None:
    """Refuse, before anything is written, a ``--report`` file or ``--debug-images`` folder that
    cannot be created: a run must not commit its output and then fail on them."""
    if report:
        problem = _writable_folder(report)
        if problem:
            raise OutputError(f"cannot write the report {quote_path(report)}: {problem}; choose another --report path.")
    if debug_images:
        folder = os.path.abspath(debug_images)
        if os.path.exists(folder) and not os.path.isdir(folder):
            raise OutputError(f"--debug-images {quote_path(debug_images)} is a file, not a folder; choose a folder.")
        existing = folder
        while not os.path.isdir(existing):
            existing = os.path.dirname(existing)
        if not os.access(existing, os.W_OK | os.X_OK):
            raise OutputError(f"cannot create the pictures in {quote_path(debug_images)}: {quote_path(existing)} is not "
                              "writable; choose another --debug-images folder.")


def check_free_space(output: str, needed_bytes: int) -> None:
    """Refuse to start when the output's filesystem cannot hold ``needed_bytes`` more."""
    folder = os.path.dirname(os.path.abspath(output))
    while not os.path.isdir(folder):
        folder = os.path.dirname(folder)
    try:
        st = os.statvfs(folder)
    except OSError:
        return
    free = st.f_bavail * st.f_frsize
    if free < needed_bytes:
        raise WriteError(f"{quote_path(folder)} has {free / 2**20:.0f} MiB free, the output needs up to "
                         f"{needed_bytes / 2**20:.0f} MiB; free space or write elsewhere. Nothing was written.")


def _fsync(path: str) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _fsync_tree(root: str) -> None:
    for folder, _dirs, files in os.walk(root):
        for name in files:
            _fsync(os.path.join(folder, name))
        with contextlib.suppress(OSError):
            _fsync(folder)


@contextlib.contextmanager
def signals_deferred():
    """Hold SIGINT/SIGTERM while the commit renames run (they take effect right after)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    sigs = {signal.SIGINT, signal.SIGTERM}
    old = signal.pthread_sigmask(signal.SIG_BLOCK, sigs)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


class OutputLock:
    """An exclusive lock on one output, held by ``flock`` on ``.<output name>.lock`` beside it.

    The kernel drops a killed holder's flock, so a SIGKILLed run never leaves the output stuck;
    the lock file itself is removed on release, on every exit path (a stale one, left by a
    SIGKILL, is hidden like the staging folder and reused by the next run). The holder's pid and
    host written into it are for messages only: a full disk does not stop the lock from working.
    flock is advisory and may not work across NFS clients: run one writer per output there.
    """

    def __init__(self, output: str, wait: float = 0.0):
        folder, name = os.path.split(os.path.abspath(output))
        self.path = os.path.join(folder, f".{name}.lock")
        self.output = os.path.abspath(output)
        self.wait = wait
        self.fd: int | None = None

    def _holder(self) -> str:
        try:
            with open(self.path, encoding="utf-8") as f:
                info = json.load(f)
            return f" (pid {info.get('pid')} on {info.get('host')})"
        except (OSError, ValueError):
            return ""

    def acquire(self) -> "OutputLock":
        deadline = time.monotonic() + self.wait
        while True:
            try:
                fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
            except OSError as exc:
                raise OutputError(f"cannot create the lock {quote_path(self.path)}: {os_error_text(exc)}; "
                                  "choose a writable -o.") from None
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                os.close(fd)
                if time.monotonic() >= deadline:
                    raise LockedError(f"another usdmorph{self._holder()} is writing {quote_path(self.output)}; "
                                      "try again when it is done, or pass --wait-lock SECONDS.") from None
                time.sleep(0.1)
                continue
            # the file may have been removed by its previous holder between our open and flock
            try:
                same = os.stat(self.path).st_ino == os.fstat(fd).st_ino
            except FileNotFoundError:
                same = False
            if not same:
                os.close(fd)
                continue
            with contextlib.suppress(OSError):  # who holds it, for messages; a full disk loses only that
                os.ftruncate(fd, 0)
                os.write(fd, json.dumps({"pid": os.getpid(), "host": socket.gethostname(), "since": time.time()}).encode())
            self.fd = fd
            return self

    def release(self) -> None:
        if self.fd is None:
            return
        with contextlib.suppress(OSError):
            os.unlink(self.path)
        os.close(self.fd)  # closing drops the flock
        self.fd = None

    def __enter__(self) -> "OutputLock":
        return self.acquire()

    def __exit__(self, *exc) -> None:
        self.release()


def ensure_parent(output: str) -> list[str]:
    """Create the output's missing parent folders; returns them, deepest first, so a failed
    run can remove exactly what it made."""
    created = []
    folder = os.path.dirname(os.path.abspath(output))
    while not os.path.isdir(folder):
        created.append(folder)
        folder = os.path.dirname(folder)
    for path in reversed(created):
        try:
            os.mkdir(path)
        except FileExistsError:
            pass
        except OSError as exc:
            raise OutputError(f"cannot create the folder {quote_path(path)}: {os_error_text(exc)}; choose a writable -o.") from None
    return created


def remove_if_empty(folders: list[str]) -> None:
    for path in folders:
        with contextlib.suppress(OSError):
            os.rmdir(path)


def remove_stale_staging(output: str) -> list[str]:
    """Remove what killed runs left beside ``output`` (call with the lock held)."""
    parent = os.path.dirname(os.path.abspath(output))
    prefix = "." + os.path.basename(output) + ".staging-"
    removed = []
    with contextlib.suppress(OSError):
        for name in os.listdir(parent):
            if name.startswith(prefix):
                shutil.rmtree(os.path.join(parent, name), ignore_errors=True)
                removed.append(name)
    return removed


class Staging:
    """A private folder beside the destination, mirroring the output's layout."""

    def __init__(self, output: str):
        self.output = os.path.abspath(output)
        self.parent = os.path.dirname(self.output)
        try:
            os.makedirs(self.parent, exist_ok=True)
            self.root = tempfile.mkdtemp(prefix="." + os.path.basename(output) + ".staging-", dir=self.parent)
        except OSError as exc:
            raise OutputError(f"cannot write in {quote_path(self.parent)}: {os_error_text(exc)}; choose a writable -o.") from None
        self.stage_path = os.path.join(self.root, os.path.basename(self.output))
        self.texture_dir = os.path.join(self.root, "textures")
        os.makedirs(self.texture_dir)
        self.texture_set: str | None = None

    def texture_path(self, name: str) -> str:
        return os.path.join(self.texture_dir, name)

    def seal_textures(self) -> str:
        """Name the texture set by a digest of its files; returns the set's folder relative to
        the output layer (``./cat_textures/<set>``)."""
        digest = hashlib.sha256()
        for name in sorted(os.listdir(self.texture_dir)):
            digest.update(name.encode("utf-8") + b"\0")
            hash_file(self.texture_path(name), digest)
        self.texture_set = digest.hexdigest()[:16]
        sealed = os.path.join(self.root, texture_dir_name(self.output), self.texture_set)
        os.makedirs(os.path.dirname(sealed))
        os.replace(self.texture_dir, sealed)  # the staged stage resolves its textures as the final one will
        self.texture_dir = sealed
        return "./" + texture_dir_name(self.output) + "/" + self.texture_set

    def commit(self) -> None:
        """Move the staged textures, then the stage, into place (see the module docstring)."""
        assert self.texture_set, "seal_textures() first"
        final_root = _textures_of(self.output)
        final_set = os.path.join(final_root, self.texture_set)
        created = False
        try:
            _fsync_tree(self.root)
            with signals_deferred():
                try:
                    os.makedirs(final_root, exist_ok=True)
                    if not os.path.isdir(final_set):
                        os.replace(self.texture_dir, final_set)
                        created = True
                    _fsync(final_root)
                    os.replace(self.stage_path, self.output)  # the commit point
                except BaseException:
                    if created:
                        shutil.rmtree(final_set, ignore_errors=True)
                    raise
                with contextlib.suppress(OSError):
                    _fsync(self.parent)
                    for name in os.listdir(final_root):  # sets the new stage does not use
                        if name != self.texture_set:
                            path = os.path.join(final_root, name)
                            shutil.rmtree(path) if os.path.isdir(path) else os.remove(path)
        except OSError as exc:
            raise write_error("moving the output into", self.output, exc) from None
        finally:
            self.discard()

    def discard(self) -> None:
        shutil.rmtree(self.root, ignore_errors=True)

    def __enter__(self) -> "Staging":
        return self

    def __exit__(self, *exc) -> None:
        self.discard()
