"""The shared map on inputs the thesis did not foresee: charts, per-chart alignment, ARAP,
the never-worse guarantee, repair, packing, odd input maps and the quality report."""

import dataclasses
import os

import numpy as np
import pytest
import uv_cases
from builders import analytic, analytic_image, write_mesh_layer, write_texture
from fidelity import bilinear, interior_points, psnr
from hypothesis import given, settings
from hypothesis import strategies as st

import usdmorph
from usdmorph.model import UVSet
from usdmorph.read import image_read
from usdmorph.triangles import count_orientation, islands, signed_areas, weld
from usdmorph.uv.charts import align_charts, chart_labels
from usdmorph.uv.injectivity import boundary_crossings, boundary_edges, repair_chart
from usdmorph.uv.packing import default_padding
from usdmorph.uv.quality import distortion
from usdmorph.uv.rotate import shared_corner_index
from usdmorph.uv.shared_map import build_shared_map

SIZE = 256


def shared_of(case, method="arap", blend=0.5, size=SIZE):
    return build_shared_map(case.source, case.target, case.tris, case.points, case.points, case.indices,
                            method=method, blend=blend, size=size)


def guarantee_holds(shared, case):
    """Section 4: no more folds, degenerate triangles or overlap than the better input map."""
    q = shared.quality
    src, tgt = q["inputs"]["source"], q["inputs"]["target"]
    assert q["flipped_triangles"] <= min(src["flipped_triangles"], tgt["flipped_triangles"]), q
    assert q["degenerate_triangles"] <= min(src["degenerate_triangles"], tgt["degenerate_triangles"]), q
    assert q["overlap"] <= min(src["overlap"], tgt["overlap"]), q
    assert q["boundary_crossings"] == 0 and q["inside_unit_square"], q
    # and independently of the report: recount from the values
    tri = shared.corners()[case.tris.corners]
    flipped, _deg = count_orientation(tri, shared.corner_index[case.tris.corners])
    assert flipped == q["flipped_triangles"]
    assert tri.min() >= 0.0 and tri.max() <= 1.0


# -- charts ----------------------------------------------------------------------------------

def test_charts_are_one_piece_in_both_maps():
    case = uv_cases.differently_cut(12, 24)
    s, t = weld(case.source, case.indices), weld(case.target, case.indices)
    _pairs, corner_index, _i = shared_corner_index(s, t)
    count, labels = chart_labels(corner_index[case.tris.corners])
    n_src, _ = islands(s.corner_index[case.tris.corners])
    n_tgt, _ = islands(t.corner_index[case.tris.corners])
    assert count >= max(n_src, n_tgt) > 1
    for c in range(count):
        sel = labels == c
        assert islands(s.corner_index[case.tris.corners][sel])[0] == 1
        assert islands(t.corner_index[case.tris.corners][sel])[0] == 1


def test_corners_with_equal_st_at_one_point_are_welded():
    """Exporters write one value per face corner: that is no seam."""
    case = uv_cases.twisted_island(6)
    st = case.source.corners()
    loose = UVSet("st", st, np.arange(len(st)), "faceVarying")  # every corner its own value
    assert islands(loose.corner_index[case.tris.corners])[0] == len(case.counts)
    assert islands(weld(loose, case.indices).corner_index[case.tris.corners])[0] == 1


def test_alignment_recovers_each_charts_turn_scale_and_mirror():
    case = uv_cases.two_islands_opposite(6)
    _p, corner_index, _i = shared_corner_index(case.source, case.target)
    count, labels = chart_labels(corner_index[case.tris.corners])
    src, tgt = case.source.corners()[case.tris.corners], case.target.corners()[case.tris.corners]
    al = align_charts(src, tgt, labels, count, np.ones(len(labels)))
    turns = sorted(np.round(np.degrees(al.angle)).tolist())
    assert turns == [-90.0, 90.0] and not al.mirrored.any()
    # the source pieces were 0.45 x 0.9 of a sheet, the target's 0.8 x 0.8 (of the same cells)
    assert np.allclose(al.scale, np.sqrt(0.8 * 0.8 / (0.45 * 0.9)), rtol=1e-6)
    m = uv_cases.mirrored_island(6)
    _p, ci, _i = shared_corner_index(m.source, m.target)
    count, labels = chart_labels(ci[m.tris.corners])
    al = align_charts(m.source.corners()[m.tris.corners], m.target.corners()[m.tris.corners], labels, count,
                      np.ones(len(labels)))
    assert sorted(al.mirrored.tolist()) == [False, True]


def test_similar_pieces_give_an_undistorted_map():
    """Each chart's target piece is a similarity of its source piece: ARAP must keep the
    shapes exactly (angle distortion 1), whatever the per-chart turns."""
    case = uv_cases.large(32)
    shared = shared_of(case)
    for role in ("source", "target"):
        d = shared.quality["inputs"][role]["distortion"]
        assert d["angle"]["max"] < 1.0 + 1e-4 and d["area"]["max"] < 1.0 + 1e-3, d
    assert shared.quality["charts"] == 16


# -- the guarantee and the repair ------------------------------------------------------------

@pytest.mark.parametrize("name", ["opposite", "twisted", "twisted_fold", "mirrored", "differently_cut"])
def test_arap_keeps_the_guarantee_on_the_corpus(name):
    case = uv_cases.CORPUS[name]()
    shared = shared_of(case)
    guarantee_holds(shared, case)
    assert shared.quality["overlap"] == 0.0 and shared.flipped == 0


@pytest.mark.parametrize("name", ["opposite", "twisted", "twisted_fold", "mirrored", "differently_cut"])
def test_arap_distorts_no_more_than_rotate(name):
    """An interpolated map trades distortion against one input for distortion against the
    other, so the measure is the worse of the two (95th percentiles)."""
    case = uv_cases.CORPUS[name]()
    a, r = shared_of(case, "arap"), shared_of(case, "rotate")

    def worse(shared, kind):
        return max(shared.quality["inputs"][role]["distortion"][kind]["p95"] for role in ("source", "target"))

    for kind in ("angle", "area"):
        assert worse(a, kind) <= worse(r, kind) * 1.001, (kind, worse(a, kind), worse(r, kind))


def test_where_plain_interpolation_folds_the_shared_map_does_not():
    case = uv_cases.CORPUS["twisted_fold"]()  # a 300 degree twist; both input maps clean
    plain = 0.5 * (case.source.corners() + case.target.corners())
    assert count_orientation(plain[case.tris.corners])[0] > 100  # the linear blend folds
    rotate = shared_of(case, "rotate")
    assert rotate.flipped > 100  # and so does the thesis's method
    shared = shared_of(case)
    guarantee_holds(shared, case)
    assert shared.flipped == 0 and shared.degenerate == 0
    for role in ("source", "target"):
        for kind in ("angle", "area"):
            assert (shared.quality["inputs"][role]["distortion"][kind]["p95"]
                    < rotate.quality["inputs"][role]["distortion"][kind]["p95"])


def test_a_chart_the_interpolation_folds_is_repaired():
    """A 400 degree twist on a coarse mesh: the target map itself folds (68 triangles), and so
    does the interpolation; the repair starts from the clean source piece."""
    case = uv_cases.twisted_island(24, twist=400.0)
    assert shared_of(case, "rotate").flipped > 20
    shared = shared_of(case)
    assert shared.quality["inputs"]["target"]["flipped_triangles"] > 0
    guarantee_holds(shared, case)
    assert shared.flipped == 0 and shared.degenerate == 0
    assert shared.repaired_charts == shared.quality["repaired_charts"]["count"] == 1
    assert shared.quality["repaired_charts"]["charts"][0]["start"] == "source"


def test_repair_never_ends_worse_than_its_start():
    """A folded end layout: the repair stops on the injective side of the first fold."""
    case = uv_cases.twisted_island(10)
    _p, ci, _i = shared_corner_index(case.source, case.target)
    tri_values = ci[case.tris.corners]
    start = case.source.values.copy()
    end = start.copy()
    fold = 0.65
    end[:, 0] = np.where(end[:, 0] > fold, 2 * fold - end[:, 0], end[:, 0])  # the right part folded over
    assert count_orientation(end[tri_values])[0] > 0
    values, step, _rounds = repair_chart(start, end, tri_values, lambda stiff, s: end)
    assert 0.0 <= step < 1.0
    assert count_orientation(values[tri_values])[0] == 0
    areas = signed_areas(values[tri_values])
    assert areas.min() > 0  # still turned like the start, none flat
    edges = boundary_edges(tri_values)
    assert boundary_crossings(values, edges, np.zeros(len(edges), np.int64), 1)[0] == 0


def test_boundary_crossings_are_counted():
    # a square's boundary, and a bow tie whose two edges cross
    values = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float)
    square = np.array([[0, 1], [1, 2], [2, 3], [3, 0]])
    bowtie = np.array([[0, 2], [2, 1], [1, 3], [3, 0]])
    assert boundary_crossings(values, square, np.zeros(4, np.int64), 1)[0] == 0
    assert boundary_crossings(values, bowtie, np.zeros(4, np.int64), 1)[0] == 1
    assert boundary_crossings(values, bowtie, np.array([0, 0, 1, 1]), 2).tolist() == [0, 0]  # other charts


@settings(max_examples=12, deadline=None, derandomize=True)
@given(st.lists(st.floats(-180, 180), min_size=4, max_size=4), st.floats(0.0, 1.0), st.booleans())
def test_the_guarantee_holds_for_any_turns_blend_and_mirroring(turns, blend, mirror):
    points, counts, indices, xy = uv_cases.grid(8, 8)
    cell = np.floor(np.repeat(xy.reshape(-1, 4, 2).mean(axis=1), 4, axis=0) * 2).clip(0, 1)
    src = (xy - cell / 2) * 0.8 + cell / 2 + 0.05
    tgt = src.copy()
    for k, turn in enumerate(turns):
        sel = (cell[:, 0] + 2 * cell[:, 1]) == k
        centre = (cell[sel][0] + 0.5) / 2
        tgt[sel] = uv_cases._rot(src[sel], turn, centre)
        if mirror and k == 0:
            tgt[sel, 0] = 2 * centre[0] - tgt[sel, 0]
    case = uv_cases.Case("random", points, counts, indices, uv_cases._uvset(src), uv_cases._uvset(tgt))
    shared = shared_of(case, blend=blend)
    guarantee_holds(shared, case)
    assert shared.quality["charts"] == 4 and shared.mirrored_charts == int(mirror)


# -- packing ---------------------------------------------------------------------------------

def test_charts_are_packed_apart_by_the_padding():
    from scipy import ndimage

    from usdmorph.raster import rasterize

    case = uv_cases.differently_cut(12, 24)
    shared = shared_of(case, size=512)
    tri = shared.corners()[case.tris.corners]
    _n, labels = chart_labels(shared.corner_index[case.tris.corners])
    tri_id, _b, inside = rasterize(tri, 512, 512, ring=0)
    chart = np.where(inside, labels[np.maximum(tri_id, 0)], -1)
    pad = default_padding(512)
    for c in np.unique(chart[chart >= 0]):
        others = (chart >= 0) & (chart != c)
        dist = ndimage.distance_transform_edt(~others)
        assert dist[chart == c].min() >= pad - 0.5, (c, dist[chart == c].min())


def test_each_chart_keeps_its_share_of_the_inputs():
    """Two islands, one with four times the other's area in both inputs: the shared map
    gives it four times the area too (texel density kept chart by chart)."""
    case = uv_cases.two_islands_opposite(6, grow_left=2.0)
    shared = shared_of(case)
    _n, labels = chart_labels(shared.corner_index[case.tris.corners])
    area = np.bincount(labels, weights=np.abs(signed_areas(shared.corners()[case.tris.corners])))
    assert max(area) / min(area) == pytest.approx(4.0, rel=1e-3)


# -- odd inputs (section 6) ------------------------------------------------------------------

def test_uvs_outside_the_unit_square_are_handled():
    case = uv_cases.two_islands_opposite(6)
    shifted = UVSet("st", case.source.values + [3.0, -2.0], case.source.corner_index, "faceVarying")
    case = uv_cases.Case("tiles", case.points, case.counts, case.indices, shifted, case.target)
    shared = shared_of(case)
    guarantee_holds(shared, case)
    assert shared.quality["inputs"]["source"]["distortion"]["area"]["max"] < 1.01


def test_zero_area_triangles_of_one_input_take_the_other_inputs_shape():
    case = uv_cases.twisted_island(8, twist=60)
    corners = case.source.corners().copy()
    quads = corners.reshape(-1, 4, 2)
    quads[:5] = quads[:5].mean(axis=1, keepdims=True)  # five faces with no UV area in the source
    src = UVSet("st", quads.reshape(-1, 2), np.arange(len(corners)), "faceVarying")
    case = uv_cases.Case("zero", case.points, case.counts, case.indices, src, case.target)
    shared = shared_of(case)
    assert shared.quality["inputs"]["source"]["degenerate_triangles"] == 10
    assert shared.degenerate == 0 and shared.flipped == 0
    guarantee_holds(shared, case)


def test_faces_with_no_uv_area_in_either_map_stay_without_and_break_nothing():
    case = uv_cases.twisted_island(8, twist=60)
    maps = []
    for m in (case.source, case.target):
        quads = m.corners().copy().reshape(-1, 4, 2)
        quads[10:14] = 0.0  # "no UVs": all corners at the origin, as exporters write them
        maps.append(UVSet("st", quads.reshape(-1, 2), np.arange(quads.size // 2), "faceVarying"))
    case = uv_cases.Case("none", case.points, case.counts, case.indices, *maps)
    shared = shared_of(case)
    assert shared.degenerate == 8 and shared.flipped == 0
    guarantee_holds(shared, case)


# -- the quality measures --------------------------------------------------------------------

def test_distortion_of_a_known_stretch():
    tri = np.array([[[0, 0], [1, 0], [0, 1]], [[1, 0], [1, 1], [0, 1]]], float) * 0.5
    stretched = tri * [2.0, 1.0]
    d = distortion(stretched, tri, np.ones(2))
    assert d["angle"]["max"] == pytest.approx(2.0) and d["area"]["max"] == pytest.approx(1.0)
    half = tri.copy()
    half[1] = (half[1] - half[1].mean(0)) * np.sqrt(0.5) + half[1].mean(0)  # one triangle half as big
    d = distortion(half, tri, np.ones(2))
    # the map as a whole shrinks to 3/4: one triangle keeps 2/3 of its share, the other gets 4/3
    assert d["area"]["max"] == pytest.approx(1.5) and d["area"]["mean"] == pytest.approx((1.5 + 4 / 3) / 2)
    assert d["angle"]["max"] == pytest.approx(1.0)


# -- end to end ------------------------------------------------------------------------------

def _write_case(folder, case, size=SIZE):
    os.makedirs(folder, exist_ok=True)
    paths = []
    for role, uv, phase in (("src", case.source, 0.0), ("tgt", case.target, 0.37)):
        tex = write_texture(os.path.join(folder, f"{role}.exr"), analytic_image(size, phase))
        pts = case.points if role == "src" else case.points * [1.0, 1.2, 1.0] + [0.0, 0.0, 0.3]
        paths.append(write_mesh_layer(os.path.join(folder, f"{role}.usda"), pts, case.counts, case.indices,
                                      uv.values, uv.corner_index, "faceVarying", tex, root=role.title()))
    return paths


@pytest.mark.parametrize("name", ["opposite", "mirrored", "differently_cut"])
def test_end_to_end_fidelity_on_multi_island_and_differently_cut_inputs(name, tmp_path):
    """Through the whole pipeline: each warped texture, sampled at the shared st of interior
    surface points, equals the analytic input texture at that point's st in its own map."""
    case = uv_cases.CORPUS[name]()
    s, t = _write_case(str(tmp_path / "in"), case)
    r = usdmorph.morph(s, t, str(tmp_path / "m.usdc"), texture_size=512)
    q = r.report["shared_uv"]["quality"]
    assert q["flipped_triangles"] == 0 and q["overlap"] == 0.0
    u_tri = r.shared_uv.corners()[case.tris.corners]
    for uv, path, phase in ((case.source, r.textures[0], 0.0), (case.target, r.textures[1], 0.37)):
        warped = image_read.read_texture(path).pixels
        at_shared, at_input = interior_points(u_tri, uv.corners()[case.tris.corners], 20000, seed=5)
        db = psnr(bilinear(warped, at_shared), analytic(at_input, phase))
        print(f"{name} end-to-end PSNR (phase {phase}): {db:.1f} dB")
        assert db > 80.0, db  # the default bicubic filter


def test_overlap_counts_texels_covered_twice_and_not_shared_edges():
    from usdmorph.uv.quality import overlap

    square = np.array([[[0.1, 0.1], [0.9, 0.1], [0.9, 0.9]], [[0.1, 0.1], [0.9, 0.9], [0.1, 0.9]]])
    assert overlap(square, (64, 64)) == 0.0  # the diagonal runs through texel centres
    doubled = np.concatenate([square, square[:1]])
    assert overlap(doubled, (64, 64)) == pytest.approx(0.5, abs=0.03)


def test_faces_whose_uv_indices_say_no_value_are_refused_with_the_prim_named(tmp_path):
    """An index of -1 is how some exporters write "this face has no UVs": refused (65), one
    line, naming the file, the prim and the index."""
    case = uv_cases.two_islands_opposite(4)
    s, t = _write_case(str(tmp_path / "in"), case)
    from pxr import Usd, UsdGeom, Vt

    stage = Usd.Stage.Open(t)
    pv = UsdGeom.PrimvarsAPI(stage.GetPrimAtPath("/Tgt/Mesh")).GetPrimvar("st")
    idx = list(pv.GetIndices())
    idx[8:12] = [-1] * 4
    pv.SetIndices(Vt.IntArray(idx))
    stage.Save()
    with pytest.raises(usdmorph.UsdMorphError) as err:
        usdmorph.morph(s, t, str(tmp_path / "m.usdc"))
    assert err.value.exit_code == 65
    assert "</Tgt/Mesh>" in err.value.message and "indices[8] = -1" in err.value.message
    assert not (tmp_path / "m.usdc").exists()


@pytest.mark.parametrize("tiles", [1, 3, 12])
def test_udim_packing_keeps_charts_whole_inside_tiles(tiles):
    """Packed into UDIM tiles: every chart lies inside one tile, no more tiles than asked, no
    overlap or fold, and more tiles hold more texels per unit of surface (up to the point
    where the longest chart fills a tile)."""
    from usdmorph.udim import tiles_used

    case = uv_cases.differently_cut()
    one = build_shared_map(case.source, case.target, case.tris, case.points, case.points, case.indices, size=512)
    sh = build_shared_map(case.source, case.target, case.tris, case.points, case.points, case.indices, size=512,
                          tiles=tiles)
    tri = sh.corners()[case.tris.corners]
    count, labels = chart_labels(sh.corner_index[case.tris.corners])
    tile_of = np.floor(tri.mean(axis=1))
    for c in range(count):
        mine = tri[labels == c].reshape(-1, 2)
        lo = tile_of[labels == c][0]
        assert np.all(mine >= lo - 1e-9) and np.all(mine <= lo + 1 + 1e-9), f"chart {c} leaves its tile"
    used = tiles_used(tri)
    assert 1 <= len(used) <= tiles and set(used) <= set(range(1001, 1001 + tiles))
    q, q1 = sh.quality, one.quality
    assert q["overlap"] == 0.0 and q["flipped_triangles"] == 0
    dens = q["inputs"]["source"]["texel_density_retained"]["mean"]
    dens1 = q1["inputs"]["source"]["texel_density_retained"]["mean"]
    assert dens >= 0.9 * dens1 if tiles == 1 else dens > 1.3 * dens1


def _folded_target(case):
    """The case with one value of its target map pushed across its triangle: a fold the source
    map does not have, so the two inputs' reports differ."""
    values = case.target.values.copy()
    a, b, c = case.target.corner_index[case.tris.corners[len(case.tris.corners) // 2]]
    values[a] = values[b] + values[c] - values[a]  # a reflected through the edge's midpoint
    return dataclasses.replace(case, target=dataclasses.replace(case.target, values=values))


@pytest.mark.parametrize("make", [lambda: _folded_target(uv_cases.differently_cut(12, 24)),
                                  lambda: uv_cases.twisted_island(48, twist=300.0)],
                         ids=["differently cut, one input folded", "twisted fold"])
def test_the_report_measured_beside_the_build_is_the_report_measured_after_it(make):
    # build_shared_map measures the input maps in a second thread while it builds, reuses the
    # build's own count of the shared map's faults, and the two distortions side by side
    from usdmorph.uv.shared_map import assess

    case = make()
    shared = shared_of(case)
    s, t = weld(case.source, case.indices), weld(case.target, case.indices)
    facts = {k: v for k, v in shared.quality.items() if k not in
             ("charts", "flipped_triangles", "degenerate_triangles", "boundary_crossings", "overlap", "space_used",
              "inside_unit_square", "inputs")}
    alone = assess(shared, s, t, case.tris, case.points, case.indices, SIZE, ((1024, 1024), (1024, 1024)), facts)
    assert alone == shared.quality


def test_a_single_island_map_is_packed_in_one_xatlas_run(monkeypatch):
    # the area's first guess assumes 60 % packing; one rectangle-like piece packs near 100 %,
    # which cost a second run (0.3-0.4 s at 100k triangles): one piece is scaled by its extent
    from usdmorph.uv import packing

    runs = []
    real = packing._run_xatlas

    def counted(*args):
        atlas = real(*args)
        runs.append((atlas.width, atlas.height))
        return atlas

    monkeypatch.setattr(packing, "_run_xatlas", counted)
    case = uv_cases.twisted_island(24)
    shared = shared_of(case, size=1024)
    assert shared.quality["charts"] == 1 and len(runs) == 1, runs
    w, h = runs[0]
    assert 0.85 * 1024 <= max(w, h) <= 1.03 * 1024
    guarantee_holds(shared, case)
