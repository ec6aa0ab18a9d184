"""The surface correspondence against exact answers: pairs of one smooth surface tessellated
twice (``helpers/pairs.py``), posed, scaled, moved and bent by known maps, so each source
vertex's true place on the target is known."""

from __future__ import annotations

import json

import numpy as np
import pytest

from tests.helpers.pairs import pair_meshes
from tests.helpers.shapes import rotation
from usdmorph.correspond import align
from usdmorph.correspond.match import resolve, surface_match
from usdmorph.correspond.surface import Surface
from usdmorph.errors import InputError, InputNotFoundError, TopologyMismatchError, UsageError
from usdmorph.mesh import triangulate
from usdmorph.model import MeshData, UVSet


def _mesh(points, tris, st, name="/World/Mesh", layer="a.usda") -> MeshData:
    counts = np.full(len(tris), 3, dtype=np.int64)
    uv = UVSet("st", np.asarray(st, dtype=np.float64), np.arange(len(st), dtype=np.int64), "faceVarying")
    return MeshData(layer=layer, prim_path=name, points=np.asarray(points, dtype=np.float64), face_counts=counts,
                    face_indices=tris.reshape(-1).astype(np.int64), orientation="rightHanded",
                    subdivision_scheme="none", uv=uv, texture=None, up_axis="Y", meters_per_unit=1.0)


def _match(source, target, landmarks=None):
    src = _mesh(source[1], source[2], source[3], layer="source.usda")
    tgt = _mesh(target[1], target[2], target[3], name="/World/Other", layer="target.usda")
    return src, surface_match(src, tgt, triangulate(src.face_counts).corners, landmarks)


def _errors(end, truth, target):
    diag = Surface(target[1], target[2]).diagonal
    e = np.linalg.norm(end - truth, axis=1) / diag
    return float(e.mean()), float(np.percentile(e, 95))


def test_umeyama_recovers_a_similarity_and_never_reflects():
    rng = np.random.default_rng(0)
    a = rng.normal(size=(50, 3))
    r = rotation([0.3, -1.0, 2.0], 150.0)
    b = 1.7 * a @ r.T + [1.0, 2.0, -3.0]
    rot, scale, offset = align.umeyama(a, b)
    assert np.allclose(rot, r, atol=1e-9) and abs(scale - 1.7) < 1e-9 and np.allclose(offset, [1, 2, -3], atol=1e-9)
    mirrored = a * [-1.0, 1.0, 1.0]
    rot, _s, _o = align.umeyama(a, mirrored)
    assert np.linalg.det(rot) > 0


def test_a_level_of_detail_pair_in_another_pose_lands_on_its_true_places():
    # one surface, two tessellations, turned 130 degrees about a tilted axis, scaled 2.5, moved
    source, target, truth = pair_meshes(rings=24, levels=4)
    src, (wrapped, match) = _match(source, target)
    mean, p95 = _errors(wrapped.points, truth, target)
    assert mean <= 0.003 and p95 <= 0.01, (mean, p95)
    f = match.figures
    assert f["alignment"]["method"] == "automatic" and abs(f["alignment"]["scale"] - 2.5) < 0.02
    assert abs(f["alignment"]["rotation_degrees"] - 130.0) < 1.0
    assert f["target_to_end"]["mean"] <= 0.005 and f["target_to_end"]["p99"] <= 0.02
    assert f["inverted_share"] <= 0.005
    # the wrapped target has the source's topology and the target's UVs at its corners
    assert np.array_equal(wrapped.face_indices, src.face_indices) and len(wrapped.uv.corners()) == len(src.face_indices)


def test_a_similar_shape_bent_and_posed_is_matched_without_help():
    source, target, truth = pair_meshes(rings=30, levels=4, amount=0.05)
    _src, (wrapped, match) = _match(source, target)
    mean, p95 = _errors(wrapped.points, truth, target)
    assert mean <= 0.01 and p95 <= 0.03, (mean, p95)
    assert match.figures["target_covered"] >= 0.99


def _landmark_file(tmp_path, source, truth, count=24, seed=0, **extra):
    rng = np.random.default_rng(seed)
    picks = rng.choice(len(source[1]), size=count, replace=False)
    entries = [{"name": f"p{k}", "source": {"vertex": int(v)}, "target": truth[v].tolist()} for k, v in enumerate(picks)]
    path = tmp_path / "pairs.json"
    path.write_text(json.dumps({"landmarks": entries, **extra}))
    return str(path)


def test_landmarks_carry_a_strong_bend_and_are_met(tmp_path):
    source, target, truth = pair_meshes(rings=24, levels=4, amount=0.3)
    path = _landmark_file(tmp_path, source, truth)
    _src, (wrapped, match) = _match(source, target, path)
    mean, p95 = _errors(wrapped.points, truth, target)
    assert mean <= 0.02 and p95 <= 0.05, (mean, p95)
    residuals = [lm["residual"] for lm in match.figures["landmarks"]]
    assert len(residuals) == 24 and max(residuals) <= 0.005
    assert match.figures["alignment"]["method"] == "landmarks"


def test_without_landmarks_a_strong_bend_is_worse(tmp_path):
    # the reason landmarks exist: the same pair matched automatically lands farther off
    source, target, truth = pair_meshes(rings=24, levels=4, amount=0.3)
    _src, (wrapped, _m) = _match(source, target)
    mean, _p95 = _errors(wrapped.points, truth, target)
    assert mean > 0.02


def test_a_poor_match_is_refused_with_the_figures_and_the_hint():
    # the target has a second part far away that no fit of the one-part source can reach
    source, target, _truth = pair_meshes(rings=16, levels=3)
    points = np.vstack([target[1], target[1] * 0.6 + [12.0, 0.0, 0.0]])
    tris = np.vstack([target[2], target[2] + len(target[1])])
    with pytest.raises(InputError) as exc:
        _match(source, (None, points, tris, np.vstack([target[3], target[3]])))
    text = exc.value.message
    assert "source.usda" in text and "</World/Mesh>" in text and "target.usda" in text and "--landmarks" in text
    # the dense bend reaches the second part only by tearing the source across the gap: the end
    # surface bridges it, far from the target (0.7's fit left 57 % of the target uncovered)
    assert "of the end surface's area" in text and "across a gap" in text and "--accept-poor-match" in text


@pytest.mark.parametrize("content, needles", [
    ("{not json", ["is not JSON", "line 1"]),
    ('{"pairs": []}', ['"landmarks" list']),
    ('{"landmarks": []}', ["no landmarks"]),
    ('{"landmarks": [{"name": "eye", "source": [0, 0, 0]}]}', ['entry 0 ("eye")', 'no "target"']),
    ('{"landmarks": [{"name": "eye", "source": {"vertex": 1}, "target": {"vertex": 2}}, '
     '{"name": "eye", "source": {"vertex": 3}, "target": {"vertex": 4}}]}', ['entry 1 ("eye")', "repeats the name"]),
    ('{"landmarks": [{"name": "tail", "source": {"vertex": 99999}, "target": {"vertex": 2}}]}',
     ['entry 0 ("tail")', "vertex 99999 is outside", "<"]),
    ('{"landmarks": [{"name": "nose", "source": [1, "x", 0], "target": {"vertex": 2}}]}',
     ['entry 0 ("nose")', '"source" must be']),
    ('{"landmarks": [{"name": "nose", "source": [100, 0, 0], "target": {"vertex": 2}}]}',
     ['entry 0 ("nose")', "of the diagonal from", "at most 2%"]),
])
def test_a_bad_landmarks_file_is_refused_naming_it_and_the_entry(tmp_path, content, needles):
    source, target, _truth = pair_meshes(rings=8, levels=2)
    path = tmp_path / "bad.json"
    path.write_text(content)
    with pytest.raises(InputError) as exc:
        _match(source, target, str(path))
    assert "bad.json" in exc.value.message and int(exc.value.exit_code) == 65
    for needle in needles:
        assert needle in exc.value.message, (needle, exc.value.message)


def test_a_missing_landmarks_file_is_a_missing_input(tmp_path):
    source, target, _truth = pair_meshes(rings=8, levels=2)
    with pytest.raises(InputNotFoundError):
        _match(source, target, str(tmp_path / "none.json"))


def test_landmark_positions_are_snapped_onto_the_surface(tmp_path):
    source, target, truth = pair_meshes(rings=16, levels=3)
    normal = source[1][5] / np.linalg.norm(source[1][5])
    off = (source[1][5] + 0.01 * normal).tolist()  # 1 cm off a ~3.5 m diagonal: snapped
    path = tmp_path / "near.json"
    path.write_text(json.dumps({"landmarks": [{"name": "a", "source": off, "target": truth[5].tolist()}]}))
    _src, (_w, match) = _match(source, target, str(path))
    (lm,) = match.figures["landmarks"]
    assert 0 < lm["snapped"][0] < 0.02 and lm["residual"] <= 0.005


def test_which_correspondence_auto_picks_and_what_index_refuses():
    source, target, _truth = pair_meshes(rings=8, levels=2)
    a = _mesh(source[1], source[2], source[3])
    b = _mesh(target[1], target[2], target[3])
    assert resolve("auto", None, a, a) == "index"
    assert resolve("auto", "pairs.json", a, a) == "surface"
    assert resolve("auto", None, a, b) == "surface"
    with pytest.raises(TopologyMismatchError):
        resolve("index", None, a, b)
    with pytest.raises(UsageError):
        resolve("index", "pairs.json", a, a)
