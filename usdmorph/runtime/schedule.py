"""One owner for what a run overlaps: its threads, its child processes and the library
settings it holds, all started through one ``Schedule`` and all ended when it closes.

A run (``pipeline.morph``) opens one; each overlap is started through it (the kernels' preload,
the shared map built beside the decoding, the verifier's child) and the settings it holds for
the run's length (the libraries' thread counts) are entered into it. When the run ends, however
it ends (its result, a user's error, Ctrl-C, SIGTERM), the schedule sets ``cancelled`` (work
that looks at it stops early), waits for its threads, ends its children and restores the
settings, innermost first; a thread's failure is raised where its result is taken.
"""

from __future__ import annotations

import contextlib
import threading
from typing import Any, Callable


class Task:
    """Work running on a thread of a ``Schedule``: ``result()`` waits for it and returns its
    value or raises what it raised."""

    def __init__(self, fn: Callable[..., Any], args: tuple, name: str):
        self._value: Any = None
        self._error: BaseException | None = None
        self._thread = threading.Thread(target=self._main, args=(fn, args), name=name, daemon=True)
        self._thread.start()

    def _main(self, fn, args) -> None:
        try:
            self._value = fn(*args)
        except BaseException as exc:  # noqa: BLE001 - raised again in the caller by result()
            self._error = exc

    def done(self) -> bool:
        return not self._thread.is_alive()

    def join(self) -> None:
        self._thread.join()

    def result(self) -> Any:
        self._thread.join()
        if self._error is not None:
            error, self._error = self._error, None
            raise error
        return self._value


class Schedule:
    """See the module. Use as a context manager; ``enter`` a context for the run's length,
    ``start`` a function on a thread, ``own`` anything with a ``close()`` (a child process)."""

    def __init__(self) -> None:
        self._stack = contextlib.ExitStack()
        self.cancelled = threading.Event()

    def __enter__(self) -> Schedule:
        return self

    def __exit__(self, *exc) -> bool:
        self.cancelled.set()
        return self._stack.__exit__(*exc)

    def enter(self, context):
        """``context`` entered now and exited when the schedule closes; returns its value."""
        return self._stack.enter_context(context)

    def start(self, fn: Callable[..., Any], *args, name: str = "usdmorph-task") -> Task:
        """``fn(*args)`` on a thread of its own, waited for when the schedule closes (a task
        whose result nobody took and that failed is dropped: the run already has its outcome)."""
        task = Task(fn, args, name)
        self._stack.callback(task.join)
        return task

    def own(self, thing):
        """``thing.close()`` when the schedule closes; returns ``thing``."""
        self._stack.callback(thing.close)
        return thing
