"""One exception tree for every failure a user can act on.

Each class carries the exit status the CLI returns for it (sysexits-style, see the README's
exit-code table). Library code raises these; only ``cli/`` turns them into a line on stderr.
"""

from __future__ import annotations

import enum


class ExitCode(enum.IntEnum):
    """Documented exit statuses of the ``usdmorph`` command."""

    OK = 0
    ROWS_FAILED = 1  # usdmorph batch: at least one row failed (the summary says which and why)
    RESOURCES = 33  # an input needs more memory than the budget allows
    USAGE = 64  # EX_USAGE: bad command line (unknown option, bad value)
    DATA = 65  # EX_DATAERR: an input is malformed or unsuitable (topology, UVs, image)
    NO_INPUT = 66  # EX_NOINPUT: an input file, prim or texture does not exist
    SOFTWARE = 70  # EX_SOFTWARE: a bug in usdmorph; please report it with --traceback
    CANT_CREATE = 73  # EX_CANTCREAT: the output cannot be created (exists, is an input, no dir)
    IO = 74  # EX_IOERR: writing or verifying the output failed (disk full, I/O error)
    LOCKED = 75  # EX_TEMPFAIL: another usdmorph is writing the same output; try again later
    INTERRUPTED = 130  # SIGINT
    TERMINATED = 143  # SIGTERM


class UsdMorphError(Exception):
    """Base of every error usdmorph reports to a user.

    ``message`` is a single line: what is wrong, where (file, prim), and how to fix it.
    """

    exit_code: ExitCode = ExitCode.SOFTWARE
    category: str = "error"

    def __init__(self, message: str):
        super().__init__(" ".join(str(message).split()))

    @property
    def message(self) -> str:
        return str(self.args[0])


class UsageError(UsdMorphError):
    """An option value that cannot work (bad frame range, blend out of range ...)."""

    exit_code = ExitCode.USAGE
    category = "usage"


class InputNotFoundError(UsdMorphError):
    """A named input file, prim or texture does not exist."""

    exit_code = ExitCode.NO_INPUT
    category = "missing input"


class InputError(UsdMorphError):
    """An input exists but cannot be used as it is (bad layer, topology, UVs, image)."""

    exit_code = ExitCode.DATA
    category = "bad input"


class TopologyMismatchError(InputError):
    """The source and target meshes do not share one topology."""

    category = "topology mismatch"


class ResourceError(UsdMorphError):
    """An input needs more memory (or time) than allowed."""

    exit_code = ExitCode.RESOURCES
    category = "resources"


class LockedError(UsdMorphError):
    """Another run holds the output's lock."""

    exit_code = ExitCode.LOCKED
    category = "busy"


class OutputError(UsdMorphError):
    """The output cannot be created where asked (exists, equals an input, no directory)."""

    exit_code = ExitCode.CANT_CREATE
    category = "output"


class WriteError(UsdMorphError):
    """Writing or verifying the output failed; the previous output, if any, is untouched."""

    exit_code = ExitCode.IO
    category = "write failed"


def library_text(value: object, limit: int = 300) -> str:
    """Library error text for a one-line message: decoded safely, on one line, and cut at
    ``limit`` characters (a parser may echo a whole 100 KB line back)."""
    text = " ".join(safe_text(value).split())
    return text if len(text) <= limit else text[: limit - 3] + "..."


def exception_text(exc: BaseException) -> str:
    """The text of a library exception (``Tf.ErrorException`` keeps it in ``args[i].commentary``,
    which itself may fail to decode: faults.md R4/D3), on one short line."""
    parts = []
    for arg in getattr(exc, "args", ()):
        try:
            parts.append(safe_text(getattr(arg, "commentary", arg)))
        except Exception:  # noqa: BLE001
            parts.append("(error text undecodable)")
    return library_text("; ".join(p for p in parts if p) or type(exc).__name__)


def safe_text(value: object) -> str:
    """Return ``str(value)`` without ever raising (library error text may not decode).

    See shared/faults.md D3: ``str(Tf.ErrorException)`` and ``oiio.geterror()`` can raise
    ``UnicodeDecodeError`` on undecodable bytes.
    """
    try:
        if isinstance(value, bytes):
            return value.decode("utf-8", errors="replace")
        text = str(value)
        return text.encode("utf-8", errors="replace").decode("utf-8")
    except Exception:  # noqa: BLE001 - this function must not fail
        return "(error text undecodable)"


def quote_path(path: object) -> str:
    """A file path as it appears in messages: single-quoted, never re-encoded."""
    return "'" + safe_text(path) + "'"
