"""A technical director's process after ``usdmorph.morph()`` and ``main()``: as it was (issue 23).

A morph sets OpenImageIO's, OpenEXR's and the kernels' thread counts and OpenImageIO's limits
for its own length, points fd 2 away only while the command line owns it, and starts threads and
children through one schedule that ends them; ``main()`` puts the "usdmorph" logger and the
console back. Two morphs may run at once in two threads of one process."""

from __future__ import annotations

import hashlib
import logging
import os
import threading

import OpenEXR
import OpenImageIO as oiio
import pytest
from conftest import SAMPLES

import usdmorph
from usdmorph import _kernels
from usdmorph.cli import main
from usdmorph.runtime import console

BOX = [os.path.join(SAMPLES, "box_to_sphere", n) for n in ("box.usda", "sphere.usda")]
BLOB = [os.path.join(SAMPLES, "blob_to_peanut", n) for n in ("blob.usda", "peanut.usda")]


def _process_state() -> dict:
    fd2 = os.fstat(2)
    logger = logging.getLogger("usdmorph")
    return {
        "oiio": {n: oiio.get_int_attribute(n) for n in ("threads", "exr_threads", "try_all_readers", "limits:imagesize_MB",
                                                        "limits:resolution", "limits:channels")},
        "openexr_threads": OpenEXR.global_thread_count(),
        "kernel_threads": _kernels.thread_count(),
        "fd2": (fd2.st_dev, fd2.st_ino),
        "handlers": list(logger.handlers), "level": logger.level, "propagate": logger.propagate,
        "guarded": console.may_catch(),
        "environ": dict(os.environ),
        "threads": sorted(t.name for t in threading.enumerate()),
    }


@pytest.fixture
def unusual_settings():
    """Settings no morph would choose, so that one it left behind shows."""
    saved = (oiio.get_int_attribute("threads"), oiio.get_int_attribute("exr_threads"), OpenEXR.global_thread_count())
    oiio.attribute("threads", 3)
    oiio.attribute("exr_threads", 5)
    OpenEXR.set_global_thread_count(7)
    yield
    oiio.attribute("threads", saved[0])
    oiio.attribute("exr_threads", saved[1])
    OpenEXR.set_global_thread_count(saved[2])


def test_a_morph_leaves_the_process_as_it_found_it(tmp_path, unusual_settings):
    usdmorph.morph(*BOX, str(tmp_path / "warm.usdc"))  # the kernels and the libraries loaded: nothing left to start
    before = _process_state()
    result = usdmorph.morph(*BOX, str(tmp_path / "m.usdc"), threads=1)
    assert result.report["shared_uv"]["quality"]["charts"] >= 1
    assert _process_state() == before


def test_main_gives_the_logger_and_the_console_back(tmp_path, capsys, unusual_settings):
    main([*BOX, "-o", str(tmp_path / "warm.usdc"), "--no-progress", "-q"])
    before = _process_state()
    assert main([*BOX, "-o", str(tmp_path / "m.usdc"), "--no-progress", "--threads", "1"]) == 0
    assert "usdmorph: wrote" in capsys.readouterr().err
    assert _process_state() == before
    # a refused run too: it ends the early reader child that no read took
    from usdmorph.read import inputs

    assert main([*BOX, "-o", str(tmp_path / "m.usdc"), "--no-progress"]) == 73
    assert _process_state() == before
    assert inputs._ahead == []


def _digests(folder) -> dict:
    out = {}
    for root, _dirs, files in os.walk(folder):
        for name in files:
            path = os.path.join(root, name)
            out[os.path.relpath(path, folder)] = hashlib.sha256(open(path, "rb").read()).hexdigest()
    return out


def test_two_morphs_in_two_threads_give_what_each_gives_alone(tmp_path):
    for name, pair in (("box", BOX), ("blob", BLOB)):
        usdmorph.morph(*pair, str(tmp_path / "alone" / name / "m.usdc"), threads=1)
    errors = []

    def one(name, pair):
        try:
            usdmorph.morph(*pair, str(tmp_path / "together" / name / "m.usdc"), threads=1)
        except BaseException as exc:  # noqa: BLE001 - reported below
            errors.append(exc)

    workers = [threading.Thread(target=one, args=(n, p)) for n, p in (("box", BOX), ("blob", BLOB))]
    for w in workers:
        w.start()
    for w in workers:
        w.join()
    assert errors == []
    for name in ("box", "blob"):
        assert _digests(tmp_path / "together" / name) == _digests(tmp_path / "alone" / name)
