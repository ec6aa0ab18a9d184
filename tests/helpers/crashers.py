"""Functions that misbehave the way libraries do on bad input, for the child-process tests."""

import ctypes
import time

from usdmorph.errors import InputError


def segfault():
    ctypes.string_at(0)  # SIGSEGV, as Usd.Stage.Open does on some corrupt .usdc files


def hang():
    time.sleep(3600)  # as Usd.Stage.Open does on others


def eat_memory():
    return bytearray(1 << 40)  # beyond any address-space cap: MemoryError


def refuse():
    raise InputError("the child's own error, passed through")


def answer(x):
    return {"x": x}
