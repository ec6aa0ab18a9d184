"""The option table: one declaration serves the CLI, morph()'s keywords, a manifest row, the
digest and the report, with the same checks and messages everywhere."""

from __future__ import annotations

import json
import os

import pytest
from conftest import run

from usdmorph import options
from usdmorph.errors import ExitCode, UsageError
from usdmorph.options import MorphOptions

BOX = ("box_to_sphere/box.usda", "box_to_sphere/sphere.usda")


def test_defaults_round_trip_through_flat():
    o = MorphOptions()
    assert MorphOptions.from_flat(o.flat()) == o
    assert o.animation.frames == (1.0, 48.0) and o.shared_uv.uv_method == "arap" and o.run.isolate is True
    assert MorphOptions.from_flat({"frames": "1:24"}).animation.frames == (1.0, 24.0)
    assert MorphOptions.from_flat({"frames": [1, 24]}) == MorphOptions.from_flat({"frames": "1:24"})


@pytest.mark.parametrize("flat, message", [
    ({"uv_blend": 1.5}, "--uv-blend 1.5 must lie in [0, 1]."),
    ({"frames": "48:1"}, "--frames '48:1' must have START < END; write it like 1:48."),
    ({"frames": "a:b"}, "--frames 'a:b' is not START:END; write it like 1:48."),
    ({"frames": (5, 5)}, "--frames 5:5 must have START < END."),
    ({"threads": -3}, "--threads -3 must be 0 (all cores) or more."),
    ({"filter": "box"}, "--filter 'box' is unknown; choose from bicubic, lanczos3, bilinear, nearest."),
    ({"udim_tiles": 3}, "--udim-tiles needs --udim-out."),
    ({"udim_out": True, "uv_method": "rotate"}, "--udim-out lays charts out over UDIM tiles"),
    ({"texture_size": 0}, "--texture-size 0 must lie in [1, 16384]."),
    ({"fps": 0.0}, "--fps 0.0 must be positive."),
    ({"read_memory_mb": 10}, "--read-memory-mb 10 is too small"),
    ({"texture_size": 2.5}, "--texture-size 2.5 is not a whole number."),
    ({"uv_blnd": 0.2}, "unknown morph option uv_blnd; see usdmorph morph --help"),
])
def test_each_check_has_its_message(flat, message):
    with pytest.raises(UsageError) as err:
        MorphOptions.from_flat(flat)
    assert err.value.message.startswith(message)


def test_the_first_problem_is_reported_in_the_documented_order():
    """frames first, then the MORPH_CHECKS order: a run with several wrong values names one."""
    with pytest.raises(UsageError, match="--frames"):
        MorphOptions.from_flat({"uv_blend": 2.0, "frames": "9:1"})
    with pytest.raises(UsageError, match="--uv-blend"):
        MorphOptions.from_flat({"uv_blend": 2.0, "threads": -1})


def test_the_digest_fields_are_the_result_shaping_options():
    fields = MorphOptions().digest_fields()
    assert "threads" not in fields and "report" not in fields and "source_texture" not in fields
    assert fields["frames"] == [1.0, 48.0]
    assert set(fields) == {o.name for o in options.MORPH_OPTIONS if o.spec.digest} - {
        "interpolation", "path_tolerance", "encoding", "correspondence", "variant", "source_variant", "target_variant",
        "end_tolerance", "regions"}
    # the path's options shape the result only off the linear path: hashed only there
    arap = MorphOptions.from_flat({"interpolation": "arap"}).digest_fields()
    assert arap["interpolation"] == "arap" and arap["path_tolerance"] == 1e-4


def test_the_job_digest_is_pinned(samples):
    """The job digest of the box sample at default options, committed: a change to the
    option table, the canonical form or the hashing that would make every existing output
    look stale fails here first (a version bump changes it on purpose: update the pin then)."""
    from usdmorph import __version__
    from usdmorph.write.digest import job_digest

    files = [os.path.join(samples, "box_to_sphere", n) for n in ("box.usda", "box.png", "sphere.usda", "sphere.exr")]
    assert __version__ == "0.8.0"
    assert job_digest(files, MorphOptions()) == PINNED_DIGEST
    assert job_digest(files, MorphOptions.from_flat({"threads": 2, "report": "x.json"})) == PINNED_DIGEST
    assert job_digest(files, MorphOptions.from_flat({"uv_blend": 0.25})) != PINNED_DIGEST
    # --end-tolerance is hashed only when it is not its default (0.7's outputs had none)
    assert job_digest(files, MorphOptions.from_flat({"end_tolerance": 0.002})) == PINNED_DIGEST
    assert job_digest(files, MorphOptions.from_flat({"end_tolerance": 0.004})) != PINNED_DIGEST


#: ``job_digest`` of the four files of the box sample at default options, usdmorph 0.8.0 (0.4.0's
#: was ffbf9f30..., 0.5.0's cc076702..., 0.6.0's d434e24f..., 0.7.0's a3225b9d...; only the
#: version in the hash changed: the options' canonical form is as then, and the variant options
#: and --end-tolerance are hashed only when given)
PINNED_DIGEST = "44ebafaff4be3a1defaf3d4e456e3aaadcd9546846aea063c0dea7d2bfb4dc01"


def test_threads_below_zero_is_a_usage_error(samples, tmp_path, capsys):
    code, _out, err = run([*(os.path.join(samples, p) for p in BOX), "-o", tmp_path / "m.usdc", "--threads", "-3"],
                          capsys)
    assert code == ExitCode.USAGE
    assert err.strip() == "usdmorph: error: usage: --threads -3 must be 0 (all cores) or more."
    assert not os.listdir(tmp_path)


@pytest.mark.parametrize("cell, message", [
    ({"uv_blend": 1.5}, "row 2: --uv-blend 1.5 must lie in [0, 1]; fix the row."),
    ({"frames": "48:1"}, "row 2: --frames '48:1' must have START < END; write it like 1:48; fix the row."),
    ({"udim_tiles": 2}, "row 2: --udim-tiles needs --udim-out; fix the row."),
    ({"threads": -1}, "row 2: --threads -1 must be 0 (all cores) or more; fix the row."),
    ({"skip_unchanged": True}, "row 2 sets 'skip_unchanged', which the batch sets for every row"),
    ({"isolate": False}, "row 2 has an unknown option 'isolate'"),
])
def test_a_manifest_row_is_checked_like_its_morph_when_the_manifest_is_read(samples, tmp_path, capsys, cell, message):
    good = {"source": os.path.join(samples, BOX[0]), "target": os.path.join(samples, BOX[1])}
    rows = [dict(good, output=str(tmp_path / "a.usdc")), dict(good, output=str(tmp_path / "b.usdc"), **cell)]
    manifest = tmp_path / "rows.json"
    manifest.write_text(json.dumps(rows))
    code, _out, err = run(["batch", manifest, "--no-progress"], capsys)
    assert code == ExitCode.USAGE
    assert message in err and err.count("\n") == 1
    assert sorted(os.listdir(tmp_path)) == ["rows.json"]  # nothing ran, not even row 1


def test_the_report_lists_every_option_by_group(samples, tmp_path):
    import usdmorph

    r = usdmorph.morph(*(os.path.join(samples, p) for p in BOX), str(tmp_path / "m.usdc"), texture_size=64,
                       frames="1:12")
    opts = r.report["options"]
    assert set(opts) == set(options.GROUPS)
    assert opts["shared_uv"]["texture_size"] == 64 and opts["animation"]["frames"] == [1.0, 12.0]
    assert {n for g in opts.values() for n in g} == set(MorphOptions().flat())


def test_morph_takes_an_options_object_and_keywords(samples, tmp_path):
    import usdmorph

    base = MorphOptions.from_flat({"texture_size": 64, "frames": "1:12"})
    r = usdmorph.morph(*(os.path.join(samples, p) for p in BOX), str(tmp_path / "m.usdc"), base, fps=30)
    assert r.report["fps"] == 30.0 and r.report["texture_size"] == [64, 64]
