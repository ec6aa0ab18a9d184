"""The published assets in ../shared/assets/usdwg_* as a new user hands them over (skipped when
absent): no option but the layers and the variants, and each end of the morph measured against
the input's own material evaluated by ``tools/asset_fidelity.py`` (pxr, OpenImageIO and MaterialX
directly, none of usdmorph's readers) at 4000 surface points."""

from __future__ import annotations

import json
import os
import sys

import pytest
from conftest import ASSETS, ROOT

from usdmorph.cli import main

pytestmark = pytest.mark.skipif(not os.path.isdir(os.path.join(ASSETS, "usdwg_mini_car_kit")),
                                reason=f"no published assets at {ASSETS}")

CHESS = os.path.join(ASSETS, "usdwg_openchessset")
TEAPOT = os.path.join(ASSETS, "usdwg_teapot_asset", "Teapot.usd")
CARS = os.path.join(ASSETS, "usdwg_mini_car_kit", "assets", "vehicles")


def _fidelity(output: str) -> dict:
    sys.path.insert(0, os.path.join(ROOT, "tools"))
    try:
        import asset_fidelity
    finally:
        sys.path.pop(0)
    return asset_fidelity.measure(output, samples=4000)


def _meets_the_goals(tmp_path, source: str, target: str, *options: str) -> None:
    """The morph runs with only ``options`` and each end meets issue 25's goal (35 / 30 dB)."""
    out = str(tmp_path / "out.usdc")
    assert main([source, target, "-o", out, *options, "-q"]) == 0
    got = _fidelity(out)
    assert got["first_frame"]["psnr_db"] >= 35.0 and got["last_frame"]["psnr_db"] >= 30.0, got


def _car(name: str) -> str:
    return os.path.join(CARS, name, "asset", f"{name}FullAsset.usda")


@pytest.mark.usd_warnings  # the measuring tool opens King.usd: usd-core cannot compose its .mtlx reference
def test_king_into_queen_white_by_its_shading_variant(tmp_path):
    _meets_the_goals(tmp_path, os.path.join(CHESS, "King", "King.usd"), os.path.join(CHESS, "Queen", "Queen.usd"),
                     "--variant", "shadingVariant=White")


def test_utah_into_fancy_by_the_model_variant(tmp_path):
    _meets_the_goals(tmp_path, TEAPOT, TEAPOT, "--source-variant", "modelVariant=Utah",
                     "--target-variant", "modelVariant=Fancy")


def test_the_ambulance_whole_onto_itself_keeps_every_mesh_and_every_material(tmp_path):
    from pxr import Usd, UsdGeom

    out = str(tmp_path / "ambulance.usdc")
    assert main([_car("ambulance"), _car("ambulance"), "-o", out, "-q"]) == 0
    stage = Usd.Stage.Open(out)
    meshes = sorted(str(p.GetPath()) for p in stage.Traverse() if p.IsA(UsdGeom.Mesh))
    assert meshes == ["/ambulance/ambulance/geo"] + [f"/ambulance/wheel{k}/wheelWideAsset/geo/wheelWide" for k in range(1, 5)]
    body = UsdGeom.Mesh(stage.GetPrimAtPath("/ambulance/ambulance/geo"))
    assert len(UsdGeom.Subset.GetAllGeomSubsets(body)) == 7  # the seven material subsets kept
    got = _fidelity(out)
    assert got["first_frame"]["psnr_db"] >= 35.0 and got["last_frame"]["psnr_db"] >= 35.0, got


def test_the_sedan_into_the_formula_car_is_refused_as_too_loose_a_fit_unless_accepted(tmp_path, capsys):
    """The meshes pair (body with body, wheel with wheel), but the sedan's body does not fit the
    racing car's closely enough (86 % covered in 0.8; at least 90 % must be); the refusal is one
    line, exit 65, naming the worst pair."""
    out = tmp_path / "out" / "car.usdc"
    code = main([_car("sedan"), _car("formula"), "-o", str(out), "-q"])
    err = capsys.readouterr().err
    assert code == 65
    line = [x for x in err.splitlines() if x.startswith("usdmorph: error: ")]
    assert len(line) == 1 and "mesh by mesh" in line[0] and "</sedanAsset>" in line[0], err
    assert "the worst pair" in line[0] and "--accept-poor-match" in line[0]
    assert not out.exists() and not (tmp_path / "out").exists()
    # a user who knows writes it as it is, warned with the figure
    assert main([_car("sedan"), _car("formula"), "-o", str(out), "--accept-poor-match"]) == 0
    assert "written as it is (--accept-poor-match)" in capsys.readouterr().err and out.exists()


def test_the_ambulance_into_the_sedan_fits_without_help_and_looks_like_each_car_at_each_end(tmp_path, capsys):
    """0.7 refused this pair (80.7 % of the sedan covered, mean 0.92 %); the dense bend of 0.8
    covers 97 % with a mean of 0.3 % (issue 25's goals: at least 90 %, at most 0.5 %), and the
    colours meet issue 25's goals at both ends."""
    out = str(tmp_path / "car.usdc")
    report = str(tmp_path / "car.json")
    assert main([_car("ambulance"), _car("sedan"), "-o", out, "--report", report, "-q"]) == 0
    figures = json.loads(open(report).read())["correspondence"]
    assert figures["target_covered"] >= 0.9 and figures["target_to_fitted"]["mean"] <= 0.005, figures
    got = _fidelity(out)
    assert got["first_frame"]["psnr_db"] >= 35.0 and got["last_frame"]["psnr_db"] >= 30.0, got
