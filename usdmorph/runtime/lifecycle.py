"""How a usdmorph process lives and dies: SIGTERM turned into an exception that cleanup code
sees, and a batch row that ends when the batch that started it dies (even by SIGKILL)."""

from __future__ import annotations

import os
import signal
import sys
import threading

#: set by ``usdmorph batch`` for its rows: the pid of the process that started the row
PARENT_ENV = "USDMORPH_BATCH_PARENT"


class Terminated(BaseException):
    """SIGTERM, raised like KeyboardInterrupt: a BaseException, so that no ``except Exception``
    on the way (logging's own handler among them) swallows it before the cleanup runs."""


#: the signals the run has been told of and not yet ended by (``raise_pending``)
_pending: list[int] = []


def on_sigterm(signum, frame):  # noqa: ARG001 - the signal handler's signature
    _pending.append(signal.SIGTERM)
    raise Terminated()


def on_sigint(signum, frame):  # noqa: ARG001 - the signal handler's signature
    _pending.append(signal.SIGINT)
    raise KeyboardInterrupt()


def raise_pending() -> None:
    """Raise again a signal's exception that something on its way swallowed: Python raises a
    handler's exception wherever the main thread is, and inside a finaliser, a weakref callback
    or a library's blanket ``except`` it is printed or dropped, and the run went on (issue 24:
    a SIGINT at "warping" once ended with the output written and exit 0). Called at every
    step's start and end; a no-op until a signal came."""
    if _pending:
        raise Terminated() if _pending[-1] == signal.SIGTERM else KeyboardInterrupt()


def signals_handled() -> None:
    """The command line has reported the signal (or is starting afresh): nothing is pending."""
    _pending.clear()


def main_thread() -> bool:
    """Signal handlers can only be set from the main thread (a TD's script may call main()
    from another)."""
    return threading.current_thread() is threading.main_thread()


def die_with_parent() -> bool:
    """A batch row asks Linux to send it SIGTERM when the batch that started it dies, even by
    SIGKILL, so a killed batch leaves no row running on (the SIGTERM handler then cleans up).
    False when that parent is already gone."""
    parent = os.environ.get(PARENT_ENV)
    if not parent or not sys.platform.startswith("linux"):
        return True
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, int(signal.SIGTERM), 0, 0, 0)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        return True
    return str(os.getppid()) == parent  # it may have died before the prctl
