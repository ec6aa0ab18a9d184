"""The shape's path (issue 17): rotation-aware interpolation against exact deformations of a
closed bar, and thinning judged through USD's own interpolation."""

from __future__ import annotations

import numpy as np
import pytest
from shapes import bar, bend, rotation, twist

from usdmorph.shape.path import ArapPath, arap_samples, path_figures, thin_samples

START, END = 1.0, 48.0


def _worst(figures: dict) -> dict:
    rows = figures["frames"]
    return {"volume": max(abs(r["volume_ratio"] - 1) for r in rows), "area": max(abs(r["area_ratio"] - 1) for r in rows),
            "edge_mean": max(r["edge_deviation_mean"] for r in rows), "edge_p95": max(r["edge_deviation_p95"] for r in rows),
            "inverted": max(r["inverted_faces"] for r in rows)}


def _linear(source, target):
    return [(f, source + (f - START) / (END - START) * (target - source)) for f in np.arange(START, END + 1)]


def test_a_rigid_turn_past_170_degrees_stays_rigid():
    points, tris = bar(n_long=24)
    turn = rotation([1.0, 2.0, 0.5], 170.0)
    target = points @ turn.T + [3.0, -1.0, 2.0]
    samples = arap_samples(points, target, tris, START, END)
    diagonal = np.linalg.norm(np.ptp(points, axis=0))
    for _t, p in samples:  # Procrustes: the best rigid fit of the source leaves no residual
        a, b = points - points.mean(0), p - p.mean(0)
        u, _s, vt = np.linalg.svd(a.T @ b)
        r = u @ vt
        assert np.linalg.det(r) > 0
        assert np.abs(a @ r - b).max() <= 1e-3 * diagonal
    figures = path_figures(samples, tris, closed=True)
    assert _worst(figures)["volume"] <= 0.005
    assert _worst(path_figures(_linear(points, target), tris, closed=True))["volume"] > 0.9  # linear: < 1 % left


@pytest.mark.parametrize("name, deform, limits", [
    ("twist 180", lambda p: twist(p, 180.0), {"volume": 0.03, "area": 0.03, "edge_mean": 0.03, "edge_p95": 0.08}),
    ("bend 120", lambda p: bend(p, 120.0), {"volume": 0.03, "area": 0.03, "edge_mean": 0.03, "edge_p95": 0.08}),
    # past 180 degrees a face's shortest turn goes the wrong way; the branches are made
    # consistent across neighbours. Measured: volume 1.8 %, area 1.1 %, edges 2.1 % / 7.1 %
    # (with J(t) e's own lengths, before they followed the straight path: 4.5 % and 3.6 %)
    ("twist 270", lambda p: twist(p, 270.0), {"volume": 0.03, "area": 0.03, "edge_mean": 0.03, "edge_p95": 0.10}),
])
def test_twists_and_bends_keep_volume_area_and_edge_lengths(name, deform, limits):
    points, tris = bar(n_long=48)
    target = deform(points)
    arap = _worst(path_figures(arap_samples(points, target, tris, START, END), tris, closed=True))
    linear = _worst(path_figures(_linear(points, target), tris, closed=True))
    assert arap["inverted"] == 0
    for key, limit in limits.items():
        assert arap[key] <= limit, (name, key, arap, linear)
    if "twist" in name:
        assert linear["volume"] > 0.3  # the candy wrapper: linear loses a third to a half


def test_the_ends_are_exact_and_the_centroid_is_linear():
    points, tris = bar(n_long=12)
    target = twist(points, 90.0) * 1.5 + 2.0
    path = ArapPath(points, target, tris)
    assert np.array_equal(path.at(0.0), points) and np.array_equal(path.at(1.0), target)
    mid = path.at(0.5)
    assert np.allclose(mid.mean(0), 0.5 * (points.mean(0) + target.mean(0)))


def test_thinning_keeps_what_linear_interpolation_cannot_stand_in_for():
    points, tris = bar(n_long=12)
    samples = arap_samples(points, twist(points, 180.0), tris, START, END)
    tol = 1e-3 * np.linalg.norm(np.ptp(points, axis=0))
    kept = thin_samples(samples, tol)
    assert kept[0] is samples[0] and kept[-1] is samples[-1] and 2 < len(kept) < len(samples)
    times = [t for t, _ in kept]
    for t, p in samples:  # every frame, as USD interpolates between the kept samples
        i = max(0, np.searchsorted(times, t, side="right") - 1)
        j = min(i + 1, len(kept) - 1)
        w = 0.0 if j == i else (t - times[i]) / (times[j] - times[i])
        assert np.linalg.norm((1 - w) * kept[i][1] + w * kept[j][1] - p, axis=1).max() <= tol * (1 + 1e-9)
    # a linear motion needs only its ends
    assert len(thin_samples(_linear(points, points + 1.0), tol)) == 2
