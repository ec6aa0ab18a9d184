"""The texture-coordinate transforms against the networks' own definitions, written out here
step by step (UsdPreviewSurface's UsdTransform2d; MaterialX's place2d and tiledimage node graphs,
whose rotate2d turns (x, y) into (c x + s y, -s x + c y))."""

from __future__ import annotations

import numpy as np
import pytest

from usdmorph import texcoord

ST = np.random.default_rng(1).uniform(-1.0, 2.0, (50, 2))


def _rotate2d(v, degrees):  # MaterialX's mx_rotate_vector2
    a = np.radians(degrees)
    c, s = np.cos(a), np.sin(a)
    return np.stack([c * v[:, 0] + s * v[:, 1], -s * v[:, 0] + c * v[:, 1]], axis=1)


def test_transform2d_scales_then_turns_counter_clockwise_then_translates():
    t = texcoord.transform2d((2.0, 0.5), 90.0, (0.1, 0.2))
    got = texcoord.apply(t, np.array([[1.0, 1.0]]))
    assert np.allclose(got, [[0.1 - 0.5, 0.2 + 2.0]])


@pytest.mark.parametrize("order", [0, 1])
def test_place2d_is_materialx_node_graph(order):
    pivot, scale, rotate, offset = np.array([0.3, 0.6]), np.array([2.0, 0.25]), 37.0, np.array([0.05, -0.4])
    if order == 0:
        want = _rotate2d((ST - pivot) / scale, rotate) - offset + pivot
    else:
        want = _rotate2d((ST - pivot) - offset, rotate) / scale + pivot
    got = texcoord.apply(texcoord.place2d(pivot, scale, rotate, offset, order), ST)
    assert np.allclose(got, want, atol=1e-12)


def test_tiledimage_and_composition():
    tiled = texcoord.tiled((3.0, 2.0), (0.5, 0.25))
    place = texcoord.place2d((0.0, 0.0), (1.0, 1.0), 90.0, (0.0, 0.0))
    both = texcoord.compose(tiled, place)  # the image reads tiled(place(st))
    want = _rotate2d(ST, 90.0) * np.array([3.0, 2.0]) - np.array([0.5, 0.25])
    assert np.allclose(texcoord.apply(both, ST), want, atol=1e-12)


def test_nothing_authored_is_the_identity_and_changes_nothing():
    assert texcoord.transform2d() == () and texcoord.place2d() == () and texcoord.tiled() == ()
    assert texcoord.compose((), ()) == ()
    assert texcoord.apply((), ST) is ST
