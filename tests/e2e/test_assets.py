"""usdmorph on the public models in ../shared/assets (skipped when they are absent).

Each model is paired with a bent copy whose UV map is the original's rotated by 150 degrees and
scaled, its texture the original image moved the same way by OpenImageIO and tinted (see
tools/try_assets.py). The two warped textures must then agree, the rotation must be found, and
the stage must pass every check of the output."""

import os
import sys

import pytest
from conftest import ASSETS, ROOT

pytestmark = [
    pytest.mark.assets,
    pytest.mark.skipif(not os.path.isdir(ASSETS), reason=f"no public models at {ASSETS}"),
]
sys.path.insert(0, os.path.join(ROOT, "tools"))


@pytest.mark.parametrize("model", ["spot", "knight", "teapot"])
def test_real_model_with_a_rotated_copy(model, tmp_path):
    import try_assets

    # 512²: at 256² the teapot's hard-edged checker, resampled twice along different paths
    # (OpenImageIO for the copy, usdmorph for both warps), differs by more than the warp does
    row = try_assets.run_one(model, "similar", str(tmp_path / "work"), 512, str(tmp_path / "out"))
    assert row["exit"] == 0, row
    assert row["rotation_deg"] == pytest.approx(150.0, abs=0.01)
    assert row["flipped"] <= min(row["input_flipped"]) and row["degenerate"] <= max(row["input_degenerate"])
    assert row["validator_errors"] == 0 and row["materialx_errors"] == 0
    assert row["contract_errors"] == [], row
    assert row["agreement_mean_abs"] < 0.01, row


def test_real_model_with_an_xatlas_copy_gets_a_shared_map_without_folds(tmp_path):
    pytest.importorskip("xatlas")
    import try_assets

    row = try_assets.run_one("teapot", "xatlas", str(tmp_path / "work"), 256, str(tmp_path / "out"))
    assert row["exit"] == 0, row
    assert row["validator_errors"] == 0 and row["materialx_errors"] == 0
    assert row["contract_errors"] == [], row
    assert row["triangles"] == 2472
    assert row["input_flipped"][1] > 0  # the copy's quads split by xatlas fold in its own map
    # the arap shared map folds nothing and overlaps nothing, where rotate folds hundreds
    assert row["flipped"] == 0 and row["overlap"] == 0.0 and row["degenerate"] == 0
    rotate = try_assets.run_one("teapot", "xatlas", str(tmp_path / "work"), 256, str(tmp_path / "out"), "rotate")
    assert rotate["flipped"] > 100
    assert max(row["angle_p95"]) < max(rotate["angle_p95"]) and max(row["area_p95"]) < max(rotate["area_p95"])


def test_the_knights_own_quads_against_an_xatlas_copy_keep_the_whole_map_guarantee(tmp_path):
    """The knight's own map collapses triangles where the xatlas copy folds, and the other way
    round: chart by chart the better piece alone leaves the whole map with more degenerate
    triangles than the copy (1,048 against 356 before the charts were laid out afresh)."""
    pytest.importorskip("xatlas")
    import try_assets

    row = try_assets.run_one("knight", "xatlas", str(tmp_path / "work"), 256, str(tmp_path / "out"))
    assert row["exit"] == 0, row
    assert row["contract_errors"] == [], row
    assert row["input_flipped"][1] > 0 and row["input_degenerate"][0] > row["input_degenerate"][1]
    assert row["untangled_charts"] > 0
    assert row["flipped"] <= min(row["input_flipped"]), row
    assert row["degenerate"] <= min(row["input_degenerate"]), row
    assert row["crossings"] <= min(row["input_crossings"]), row
    assert row["overlap"] <= min(row["input_overlap"]), row
