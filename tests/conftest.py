import os
import sys

import pytest

import usdmorph  # noqa: F401  registers the schema before any test opens a stage

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "tests", "helpers"))  # builders, fidelity, stage_checks ...
sys.path.insert(0, os.path.join(ROOT, "tests"))  # conftest itself, for `from conftest import run`
SAMPLES = os.path.join(ROOT, "sample_stages")
ASSETS = os.path.abspath(os.path.join(ROOT, "..", "shared", "assets"))


@pytest.fixture(autouse=True)
def no_unexpected_usd_warnings(request):
    """Fail a test on any Tf warning or error it did not expect (mark it ``usd_warnings``)."""
    from pxr import UsdUtils

    delegate = UsdUtils.CoalescingDiagnosticDelegate()
    yield
    diagnostics = delegate.TakeUncoalescedDiagnostics()
    if request.node.get_closest_marker("usd_warnings"):
        return
    texts = [d.commentary for d in diagnostics]
    assert not texts, f"unexpected USD diagnostics: {texts}"


def pytest_configure(config):
    config.addinivalue_line("markers", "usd_warnings: the test expects USD to print warnings")
    config.addinivalue_line("markers", "assets: uses the public models in ../shared/assets")


@pytest.fixture
def samples():
    return SAMPLES


def run(argv, capsys):
    """Run the CLI in-process; returns (exit code, stdout, stderr)."""
    from usdmorph.cli import main

    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err
