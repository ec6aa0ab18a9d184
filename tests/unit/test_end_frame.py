"""The last frame is the target (issue 26), against exact answers: analytic targets with a detail
the source lacks (a thin spike, a thin flange), whose surfaces are known by construction, and an
alignment the surfaces cannot decide. Each test also runs 0.7's fit (the proxy annealed to its
softest, then each vertex projected, ``match.DENSE`` off) to show that what it asserts is what
the dense stage brings: 0.7 fails the same bound."""

from __future__ import annotations

import numpy as np
import pytest

from tests.helpers.pairs import cube_uvs, icosphere, latlong
from tests.unit.test_correspond import _mesh
from usdmorph.correspond import fit, match, reach
from usdmorph.correspond.surface import Surface
from usdmorph.errors import InputError
from usdmorph.mesh import triangulate

STIFFNESS_0_7 = (50.0, 20.0, 8.0, 3.0, 1.5, 0.8, 0.4, 0.2)


def _sphere_source(rings: int = 24):
    unit, tris, st = latlong(rings, 2 * rings)
    return _mesh(unit, tris, st, layer="source.usda"), tris


def _target(points, unit, tris):
    return _mesh(points, tris, cube_uvs(unit, tris), name="/World/Target", layer="target.usda")


def _run(src, tgt, dense: bool, monkeypatch, **kw):
    with monkeypatch.context() as m:
        if not dense:
            m.setattr(match, "DENSE", False)
            m.setattr(fit, "STIFFNESS", STIFFNESS_0_7)
        return match.surface_match(src, tgt, triangulate(src.face_counts).corners, None, **kw)


def _target_to_end(end: Surface, target: Surface) -> np.ndarray:
    pts, _w = target.samples(20000, seed=1)
    return end.closest(pts).distance / target.diagonal


def spiked(unit: np.ndarray, height: float = 0.6, width: float = 0.3) -> np.ndarray:
    """The unit sphere with a cone of ``height`` rising along +x, ``width`` radians wide."""
    angle = np.arccos(np.clip(unit[:, 0], -1.0, 1.0))
    return unit * (1.0 + height * np.maximum(0.0, 1.0 - angle / width))[:, None]


def test_a_thin_spike_the_source_lacks_is_reached_and_the_source_is_not_changed(monkeypatch):
    src, tris = _sphere_source()
    unit, t_tris = icosphere(4)
    target = Surface(spiked(unit), t_tris)
    tgt = _target(target.points, unit, t_tris)
    tip = np.array([[1.6, 0.0, 0.0]])
    wrapped, m = _run(src, tgt, True, monkeypatch)
    end = Surface(m.end, tris)
    d = _target_to_end(end, target)
    assert end.closest(tip).distance[0] / target.diagonal <= 0.002  # the tip itself has an end vertex on it
    assert np.percentile(d, 99) <= 0.006 and d.max() <= 0.012, (np.percentile(d, 99), d.max())
    assert not reach.against_target(end, target).any()
    assert np.array_equal(src.points, _sphere_source()[0].points)  # the source (the first frame) untouched
    assert np.array_equal(wrapped.face_indices, src.face_indices) and len(wrapped.points) == len(src.points)
    # 0.7's fit rounds the spike off: its tip is 14 % of the diagonal from the end surface
    _w, old = _run(src, tgt, False, monkeypatch)
    old_end = Surface(old.end, tris)
    assert old_end.closest(tip).distance[0] / target.diagonal > 0.1
    assert _target_to_end(old_end, target).max() > 0.1


def test_a_thin_flange_is_covered_and_almost_no_end_triangle_faces_against_it(monkeypatch):
    # a flange 0.3 high and about 0.1 thick around the equator: projecting a fit that stops short
    # of it folds the triangles around its rim
    src, tris = _sphere_source()
    unit, t_tris = icosphere(5)
    target = Surface(unit * (1.0 + 0.3 * np.exp(-(unit[:, 2] / 0.06) ** 2))[:, None], t_tris)
    tgt = _target(target.points, unit, t_tris)
    _w, m = _run(src, tgt, True, monkeypatch)
    end = Surface(m.end, tris)
    d = _target_to_end(end, target)
    against = reach.against_target(end, target)
    assert end.areas @ against / end.area <= 0.005  # the goal; 0.14 % here
    assert np.percentile(d, 99) <= 0.005 and d.max() <= 0.012, (np.percentile(d, 99), d.max())
    assert m.figures["inverted_area_share"] <= 0.005 and m.figures["target_covered"] >= 0.99
    _w, old = _run(src, tgt, False, monkeypatch, poor="warn")
    old_end = Surface(old.end, tris)
    assert old_end.areas @ reach.against_target(old_end, target) / old_end.area > 0.01  # 0.7: 3 % faces against
    assert np.percentile(_target_to_end(old_end, target), 99) > 0.02


def test_against_target_forgives_a_thin_wall_but_not_a_face_turned_over():
    # a wall 0.1 % of the diagonal thick: the outer sheet faces out, the inner one in. An end
    # surface just inside the wall has the inner sheet under it (facing against), but the outer
    # one faces its way within the tolerance: forgiven, unless the tolerance is smaller than the
    # wall; the same surface turned over faces against the outer sheet too
    unit, t_tris = icosphere(3)
    wall = Surface(np.vstack([unit, unit * 0.999]), np.vstack([t_tris, t_tris[:, ::-1] + len(unit)]))
    inside = Surface(unit * 0.9985, t_tris)
    under = wall.closest(inside.points[inside.tris].mean(axis=1)).tri
    assert (under >= len(t_tris)).all()  # the inner sheet is what lies under every end triangle
    assert not reach.against_target(inside, wall, flip=False).any()  # 0.2 % of the diagonal: forgiven
    assert reach.against_target(inside, wall, tolerance=1e-5, flip=False).all()  # thinner than the wall: counted
    target = Surface(unit, t_tris)
    assert reach.against_target(Surface(unit * 0.9985, t_tris[:, ::-1]), target, flip=False).all()  # turned over
    assert reach.wound_against(Surface(unit, t_tris[:, ::-1]), target)  # wound the other way as a whole:
    assert not reach.against_target(Surface(unit, t_tris[:, ::-1]), target).any()  # reconciled first


def knobbed(unit: np.ndarray, ends=(1.0,)) -> np.ndarray:
    """An ellipsoid 2 x 1 x 0.8 with a knob at each of ``ends`` (+1: the +x end, -1: the -x)."""
    bump = sum(np.exp(-np.sum((unit - np.array([e, 0.0, 0.0])) ** 2, axis=1) / 0.15) for e in ends)
    return unit * np.array([2.0, 1.0, 0.8]) * (1.0 + 0.5 * bump)[:, None]


def test_an_alignment_the_surfaces_cannot_decide_is_refused_with_the_figures(monkeypatch):
    # a one-knobbed club onto a two-knobbed one: its knob fits either end as well (a rival 2 %
    # better), and the two turns put it 1.6 % of its diagonal apart; nothing says which is meant
    unit, tris = icosphere(3)
    t_unit, t_tris = icosphere(4)
    src = _mesh(knobbed(unit), tris, cube_uvs(unit, tris), layer="source.usda")
    tgt = _target(knobbed(t_unit, (1.0, -1.0)) * 1.3, t_unit, t_tris)
    with pytest.raises(InputError) as exc:
        _run(src, tgt, True, monkeypatch)
    text = exc.value.message
    assert "source.usda" in text and "target.usda" in text and "</World/Mesh>" in text
    assert "with any certainty" in text and "degrees" in text and "--landmarks" in text and "--accept-poor-match" in text
    _w, m = _run(src, tgt, True, monkeypatch, poor="warn")  # accepted: the figures are in the report
    amb = m.figures["alignment"]["ambiguous"]
    assert amb["rival_turn_degrees"] > 90 and amb["source_apart"] > 0.01
    # onto a turned, scaled one-knobbed club there is one answer (the rival fits 46 times worse)
    turned = knobbed(t_unit) @ np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]).T * 1.5
    _w, m = _run(src, _target(turned, t_unit, t_tris), True, monkeypatch)
    assert "ambiguous" not in m.figures["alignment"]
    # and a turn the source is symmetric under is no rival: the club about its long axis
    plain = _mesh(unit * np.array([2.0, 1.0, 1.0]), tris, cube_uvs(unit, tris), layer="source.usda")
    _w, m = _run(plain, _target(t_unit * np.array([2.6, 1.3, 1.3]), t_unit, t_tris), True, monkeypatch)
    assert "ambiguous" not in m.figures["alignment"]


def _two_part(big_at, small_at, names, layer, rings=None):
    """Two spheres as one mesh, radius 1 at ``big_at`` and 0.5 at ``small_at``, their faces the
    GeomSubsets ``names`` (big, small)."""
    from usdmorph.model import FaceSubset

    if rings:
        unit, tris, _st = latlong(rings, 2 * rings)
    else:
        unit, tris = icosphere(3)
    points = np.vstack([unit + big_at, 0.5 * unit + small_at])
    all_tris = np.vstack([tris, tris + len(unit)])
    mesh = _mesh(points, all_tris, cube_uvs(np.vstack([unit, unit]), all_tris), layer=layer)
    t = len(tris)
    subsets = (FaceSubset(names[0], "", np.arange(t)), FaceSubset(names[1], "", np.arange(t, 2 * t)))
    import dataclasses

    return dataclasses.replace(mesh, subsets=subsets), all_tris, t


def test_parts_go_onto_their_namesakes_when_both_meshes_name_them(monkeypatch, tmp_path):
    # the source's big part is its Body, the target's big part its head: by shape alone the body
    # goes onto the head; the names (case aside) say otherwise
    src, s_tris, ts = _two_part([0.0, 0.0, 0.0], [1.9, 0.0, 0.0], ("Body", "Head"), "source.usda", rings=16)
    tgt, t_tris, tt = _two_part([0.0, 0.0, 0.0], [1.9, 0.0, 0.0], ("head", "body"), "target.usda")
    tgt_surface = Surface(tgt.points, t_tris)

    def landed(m):
        hit = tgt_surface.closest(m.end)
        on_big = hit.tri < tt
        v_body = np.zeros(len(src.points), bool)
        v_body[s_tris[:ts].ravel()] = True
        return float(on_big[v_body].mean()), float((~on_big[~v_body]).mean())

    _w, m = _run(src, tgt, True, monkeypatch, poor="warn")
    assert m.figures["regions"]["pairs"] == [{"source": "Body", "target": "body"}, {"source": "Head", "target": "head"}]
    body_on_head, head_on_body = landed(m)
    assert body_on_head == 0.0 and head_on_body == 0.0  # Body's every vertex on body (the small sphere)
    _w, off = _run(src, tgt, True, monkeypatch, poor="warn", regions="off")
    assert "regions" not in off.figures and landed(off)[0] > 0.9  # by shape: the Body lands on the head
    # a file pairs names that differ; a name no subset has is refused naming the file and the prim
    path = tmp_path / "parts.json"
    path.write_text('{"regions": {"Body": "body", "Head": "head"}}')
    _w, filed = _run(src, tgt, True, monkeypatch, poor="warn", regions=str(path))
    assert landed(filed) == (0.0, 0.0)
    path.write_text('{"regions": {"Torso": "body"}}')
    with pytest.raises(InputError) as exc:
        _run(src, tgt, True, monkeypatch, poor="warn", regions=str(path))
    assert "parts.json" in exc.value.message and "'Torso'" in exc.value.message and "</World/Mesh>" in exc.value.message
