"""The process's stderr (fd 2), shared between usdmorph's own lines and the C libraries that
print there themselves (libpng's 'libpng error: ...', which ``read/image_read`` catches by
pointing fd 2 at a file while it decodes).

fd 2 is the process's: only the command line, which owns it, points it away (``guard`` until
``unguard``, as long as its ``main()`` runs). While the run's caller decodes with fd 2 caught, the
shared map is built in a second thread, which must not be swallowed: usdmorph's log handlers
and its progress bar write only while no decoder is catching fd 2; a line said meanwhile is held
and written, in order, when the decoder lets go. A library caller's fd 2 and handlers are not
usdmorph's to touch: without ``guard`` nothing is caught (a library's own line then reaches the
caller's stderr, and the error still carries OpenImageIO's message)."""

from __future__ import annotations

import contextlib
import logging
import threading

_mutex = threading.Lock()
_catch = threading.Lock()  # one decoder at a time points fd 2 away
_state = {"catching": 0, "flushing": False, "guarded": False}
_held: list = []  # (emit, record) said while fd 2 was caught


def guard(logger: logging.Logger) -> None:
    """Make ``logger``'s handlers write only while fd 2 is not caught (see the module)."""
    for handler in logger.handlers:
        if getattr(handler, "_usdmorph_guarded", False):
            continue
        emit = handler.emit

        def guarded(record, emit=emit):
            with _mutex:
                if _state["catching"] or _state["flushing"]:
                    _held.append((emit, record))
                    return
                emit(record)

        handler.emit = guarded
        handler._usdmorph_guarded = True
    _state["guarded"] = True


def unguard(logger: logging.Logger) -> None:
    """Undo ``guard``: ``logger``'s handlers write as they did, and fd 2 is no longer caught."""
    for handler in logger.handlers:
        if getattr(handler, "_usdmorph_guarded", False):
            del handler.emit  # the class's own again
            del handler._usdmorph_guarded
    _state["guarded"] = False


def may_catch() -> bool:
    """Whether fd 2 may be pointed away to catch a library's lines: only while the command line
    owns it (``guard``)."""
    return _state["guarded"]


@contextlib.contextmanager
def catching():
    """Around pointing fd 2 away and back: usdmorph's own lines wait meanwhile."""
    with _catch:
        with _mutex:
            _state["catching"] += 1
        try:
            yield
        finally:
            with _mutex:
                _state["catching"] -= 1
                _state["flushing"] = True  # lines said from now on queue behind the held ones
            try:
                while True:  # written outside the mutex: a handler's own lock is taken in there
                    with _mutex:
                        if not _held:
                            _state["flushing"] = False
                            break
                        emit, record = _held.pop(0)
                    emit(record)
            except BaseException:
                with _mutex:
                    _state["flushing"] = False
                raise


@contextlib.contextmanager
def free():
    """Yields whether fd 2 is usdmorph's to write on now (a progress bar's refresh skips
    itself otherwise); no decoder starts catching it meanwhile."""
    with _mutex:
        yield not _state["catching"]
