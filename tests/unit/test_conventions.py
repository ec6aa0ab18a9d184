"""The st <-> pixel convention lives in raster.uv_to_pixel / pixel_to_uv (docs/conventions.md)."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from usdmorph import raster


def test_texel_centres_follow_the_documented_formula():
    w, h = 4, 2
    c = raster.texel_centres(w, h)
    # texel (x, y-from-top) has s = (x + 0.5) / W, t = 1 - (y + 0.5) / H
    assert np.allclose(c[0, 0], [0.125, 0.75])
    assert np.allclose(c[1, 3], [0.875, 0.25])


def test_st_origin_is_the_bottom_left_of_the_image():
    px = raster.uv_to_pixel(np.array([[0.0, 0.0], [1.0, 1.0]]), 8, 4)
    # bottom-left corner of the image: x = -0.5, y = H - 0.5 (rows count from the top)
    assert np.allclose(px[0], [-0.5, 3.5])
    assert np.allclose(px[1], [7.5, -0.5])


@settings(max_examples=200, deadline=None, derandomize=True)
@given(st.floats(-2, 2), st.floats(-2, 2), st.integers(1, 4096), st.integers(1, 4096))
def test_uv_pixel_round_trip(s, t, w, h):
    uv = np.array([[s, t]])
    back = raster.pixel_to_uv(raster.uv_to_pixel(uv, w, h), w, h)
    assert np.allclose(back, uv, atol=1e-12)


def test_texel_centres_map_to_integer_pixels():
    c = raster.texel_centres(5, 3)
    px = raster.uv_to_pixel(c.reshape(-1, 2), 5, 3).reshape(3, 5, 2)
    assert np.allclose(px[..., 0], np.arange(5)[None, :])
    assert np.allclose(px[..., 1], np.arange(3)[:, None])
