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


def on_sigterm(signum, frame):  # noqa: ARG001 - the signal handler's signature
    raise Terminated()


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
