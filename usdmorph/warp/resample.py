"""Re-sampling a texture through the shared UV map (inverse mapping, thesis eq. 3.10-3.11).

For every texel of the output image: the shared-map triangle K that covers it and the
barycentric coordinates there (``raster.rasterize``), the same barycentric point of the
input-map triangle J, and a filtered lookup of the input texture at that point (lanczos3,
Catmull-Rom bicubic, bilinear or the thesis's nearest copy; supersampled over the texel's
footprint where the map shrinks the texture). Texels within two texels of a triangle take its
border's colour (``raster`` ring), or, near a seam, the surface across it (``seams``); the
rest of the gutter takes the colour of the nearest texel that has one (``gutter``).
"""

from __future__ import annotations

import numba
import numpy as np

from ..options import FILTERS
from ..tolerances import LANCZOS_CENTRE, SINGULAR_JACOBIAN
from .coverage import Coverage
from .gutter import _dilate, _nearest_known

#: the separable reconstruction kernels: code, support radius in texels
_KERNEL = {"nearest": (0, 0), "bilinear": (1, 1), "bicubic": (2, 2), "lanczos3": (3, 3)}


#: at most this many sub-samples per axis where the shared map shrinks the texture
MAX_SUPERSAMPLES = 8


#: stretches up to this much past a whole number of texels round down (see ``supersamples``)
SUPERSAMPLE_SLACK = 0.25


WRAP_MODES = ("repeat", "clamp", "mirror", "black")


_WRAP_CODE = {m: i for i, m in enumerate(WRAP_MODES)}


def set_threads(count: int) -> None:
    """Cap the compiled kernels' thread pool (0: leave numba's default, all cores)."""
    if count:
        numba.set_num_threads(max(1, min(int(count), numba.config.NUMBA_NUM_THREADS)))


@numba.njit(cache=True, nogil=True, inline="always")
def _wrap(i, n, mode):
    # returns -1 for 'black' outside
    if mode == 0:  # repeat
        i = i % n
        return i + n if i < 0 else i
    if mode == 1:  # clamp
        return min(max(i, 0), n - 1)
    if mode == 2:  # mirror
        period = 2 * n
        i = i % period
        if i < 0:
            i += period
        return i if i < n else period - 1 - i
    if i < 0 or i >= n:
        return -1
    return i


@numba.njit(cache=True, nogil=True, inline="always")
def _catmull_rom(d):
    """Catmull-Rom (bicubic, a = -0.5) weight at distance d texels."""
    d = abs(d)
    if d < 1.0:
        return (1.5 * d - 2.5) * d * d + 1.0
    if d < 2.0:
        return ((-0.5 * d + 2.5) * d - 4.0) * d + 2.0
    return 0.0


@numba.njit(cache=True, nogil=True, inline="always")
def _lanczos3_row(u, wts):
    """The six lanczos3 weights of taps at distances u + 2, u + 1, u, u - 1, u - 2, u - 3
    (u in [0, 1)) from two sines: sin(pi (u - k)) = (-1)^k sin(pi u), and sin(pi (u - k) / 3)
    repeats with period 3 up to sign. Returns their sum."""
    if u < LANCZOS_CENTRE:
        for i in range(6):
            wts[i] = 0.0
        wts[2] = 1.0
        return 1.0
    s1 = np.sin(np.pi * u)
    total = 0.0
    for i in range(6):
        d = u + 2.0 - i  # distance of tap i
        sign = 1.0 if (i % 2) == 0 else -1.0  # sin(pi d) = sin(pi u + pi (2 - i))
        wt = 3.0 * sign * s1 * np.sin(np.pi * d / 3.0) / (np.pi * np.pi * d * d)
        wts[i] = wt
        total += wt
    return total


@numba.njit(cache=True, nogil=True, inline="always")
def _lookup(texture, px, py, kind, radius, wrap_s, wrap_t, acc, wx, wy):
    """Add the filtered value at continuous pixel (px, py) into ``acc`` (ch,): separable
    kernel weights, normalised so a constant texture stays constant; 'black' taps read 0."""
    th, tw, ch = texture.shape
    if kind == 0:
        ix = _wrap(int(np.floor(px + 0.5)), tw, wrap_s)
        iy = _wrap(int(np.floor(py + 0.5)), th, wrap_t)
        if ix >= 0 and iy >= 0:
            for c in range(ch):
                acc[c] += texture[iy, ix, c]
        return
    fx = np.floor(px)
    fy = np.floor(py)
    x0 = int(fx) - radius + 1
    y0 = int(fy) - radius + 1
    n = 2 * radius
    if kind == 1:
        wx[0] = 1.0 - (px - fx)
        wx[1] = px - fx
        wy[0] = 1.0 - (py - fy)
        wy[1] = py - fy
        norm = 1.0
    elif kind == 3:
        norm = 1.0 / (_lanczos3_row(px - fx, wx) * _lanczos3_row(py - fy, wy))
    else:
        sx = 0.0
        sy = 0.0
        for i in range(n):
            wx[i] = _catmull_rom(px - (x0 + i))
            sx += wx[i]
            wy[i] = _catmull_rom(py - (y0 + i))
            sy += wy[i]
        norm = 1.0 / (sx * sy)
    if x0 >= 0 and y0 >= 0 and x0 + n <= tw and y0 + n <= th:  # all taps inside: no wrapping
        for j in range(n):
            for i in range(n):
                wgt = wx[i] * wy[j] * norm
                for c in range(ch):
                    acc[c] += wgt * texture[y0 + j, x0 + i, c]
        return
    for j in range(n):
        iy = _wrap(y0 + j, th, wrap_t)
        if iy < 0:
            continue
        for i in range(n):
            ix = _wrap(x0 + i, tw, wrap_s)
            if ix < 0:
                continue
            wgt = wx[i] * wy[j] * norm
            for c in range(ch):
                acc[c] += wgt * texture[iy, ix, c]


@numba.njit(cache=True, nogil=True, inline="always")
def _bilinear_into(texture, px, py, wrap_s, wrap_t, out, y, x):
    """The bilinear value at continuous pixel (px, py), written to out[y, x] (the hot path of
    the bilinear filter: four taps, no weight arrays)."""
    th, tw, ch = texture.shape
    fx = np.floor(px)
    fy = np.floor(py)
    ax = px - fx
    ay = py - fy
    x0 = int(fx)
    y0 = int(fy)
    if x0 >= 0 and y0 >= 0 and x0 + 1 < tw and y0 + 1 < th:
        for c in range(ch):
            top = texture[y0, x0, c] + ax * (texture[y0, x0 + 1, c] - texture[y0, x0, c])
            bot = texture[y0 + 1, x0, c] + ax * (texture[y0 + 1, x0 + 1, c] - texture[y0 + 1, x0, c])
            out[y, x, c] = top + ay * (bot - top)
        return
    xa = _wrap(x0, tw, wrap_s)
    xb = _wrap(x0 + 1, tw, wrap_s)
    ya = _wrap(y0, th, wrap_t)
    yb = _wrap(y0 + 1, th, wrap_t)
    for c in range(ch):
        v00 = texture[ya, xa, c] if xa >= 0 and ya >= 0 else 0.0
        v01 = texture[ya, xb, c] if xb >= 0 and ya >= 0 else 0.0
        v10 = texture[yb, xa, c] if xa >= 0 and yb >= 0 else 0.0
        v11 = texture[yb, xb, c] if xb >= 0 and yb >= 0 else 0.0
        top = v00 + ax * (v01 - v00)
        bot = v10 + ax * (v11 - v10)
        out[y, x, c] = top + ay * (bot - top)


@numba.njit(cache=True, nogil=True, inline="always")
def _bicubic_into(texture, px, py, out, y, x, lo):
    """Catmull-Rom at continuous pixel (px, py) into out[y, x], clamped at 0, when all 4 x 4
    taps lie inside the texture (returns False otherwise): the weights as cubic polynomials of
    the fraction, which sum to 1 by construction."""
    th, tw, ch = texture.shape
    fx = np.floor(px)
    fy = np.floor(py)
    x0 = int(fx) - 1
    y0 = int(fy) - 1
    if x0 < 0 or y0 < 0 or x0 + 4 > tw or y0 + 4 > th:
        return False
    u = px - fx
    v = py - fy
    u2, v2 = u * u, v * v
    u3, v3 = u2 * u, v2 * v
    a0 = 0.5 * (-u3 + 2.0 * u2 - u)
    a1 = 0.5 * (3.0 * u3 - 5.0 * u2 + 2.0)
    a2 = 0.5 * (-3.0 * u3 + 4.0 * u2 + u)
    a3 = 0.5 * (u3 - u2)
    b0 = 0.5 * (-v3 + 2.0 * v2 - v)
    b1 = 0.5 * (3.0 * v3 - 5.0 * v2 + 2.0)
    b2 = 0.5 * (-3.0 * v3 + 4.0 * v2 + v)
    b3 = 0.5 * (v3 - v2)
    for c in range(ch):
        r0 = a0 * texture[y0, x0, c] + a1 * texture[y0, x0 + 1, c] + a2 * texture[y0, x0 + 2, c] + a3 * texture[y0, x0 + 3, c]
        r1 = (a0 * texture[y0 + 1, x0, c] + a1 * texture[y0 + 1, x0 + 1, c] + a2 * texture[y0 + 1, x0 + 2, c]
              + a3 * texture[y0 + 1, x0 + 3, c])
        r2 = (a0 * texture[y0 + 2, x0, c] + a1 * texture[y0 + 2, x0 + 1, c] + a2 * texture[y0 + 2, x0 + 2, c]
              + a3 * texture[y0 + 2, x0 + 3, c])
        r3 = (a0 * texture[y0 + 3, x0, c] + a1 * texture[y0 + 3, x0 + 1, c] + a2 * texture[y0 + 3, x0 + 2, c]
              + a3 * texture[y0 + 3, x0 + 3, c])
        out[y, x, c] = max(b0 * r0 + b1 * r1 + b2 * r2 + b3 * r3, lo)
    return True


@numba.njit(cache=True, nogil=True, parallel=True)
def _sample(tri_id, inside, bary, src_tri_st, jac, subs, texture, wrap_s, wrap_t, kind, radius, out, lo=0.0):
    """Per output texel: the same barycentric point of the input triangle (thesis eq. 3.11),
    looked up with the filter; where the shared map shrinks the texture, the ``subs[k]`` x
    ``subs[k]`` sub-samples of triangle k, spread over the texel's footprint through its
    Jacobian ``jac`` (t, 2, 2) (input texels per output texel), are averaged.

    Along a row, inside one triangle (``inside``: the texel centre lies in it), the input
    point moves by the Jacobian's first column from texel to texel: it is found from the
    barycentrics once per run and stepped after (float64, exact to 1e-12 texels over a
    4096-texel run, where the float32 barycentrics carry 1e-4)."""
    h, w = tri_id.shape
    th, tw, ch = texture.shape
    for y in numba.prange(h):
        acc = np.zeros(ch)
        wx = np.zeros(8)
        wy = np.zeros(8)
        last = -1
        px = 0.0
        py = 0.0
        for x in range(w):
            k = tri_id[y, x]
            if k < 0:
                last = -1
                continue
            if k == last and inside[y, x]:
                px += jac[k, 0, 0]
                py += jac[k, 1, 0]
            else:
                s = (bary[y, x, 0] * src_tri_st[k, 0, 0] + bary[y, x, 1] * src_tri_st[k, 1, 0]
                     + bary[y, x, 2] * src_tri_st[k, 2, 0])
                t = (bary[y, x, 0] * src_tri_st[k, 0, 1] + bary[y, x, 1] * src_tri_st[k, 1, 1]
                     + bary[y, x, 2] * src_tri_st[k, 2, 1])
                px = s * tw - 0.5
                py = (1.0 - t) * th - 0.5
                # a run starts at a texel inside a triangle whose Jacobian is known
                last = k if inside[y, x] and (jac[k, 0, 0] != 0.0 or jac[k, 1, 0] != 0.0) else -1
            n = subs[k]
            if n <= 1 and kind == 1:
                _bilinear_into(texture, px, py, wrap_s, wrap_t, out, y, x)
                continue
            if n <= 1 and kind == 2 and _bicubic_into(texture, px, py, out, y, x, lo):
                continue
            for cc in range(ch):
                acc[cc] = 0.0
            if n <= 1:
                _lookup(texture, px, py, kind, radius, wrap_s, wrap_t, acc, wx, wy)
                for cc in range(ch):  # negative lobes of the sharp filters must not make negative light
                    out[y, x, cc] = max(acc[cc], lo) if kind >= 2 else acc[cc]
                continue
            a, b, c2, d = jac[k, 0, 0], jac[k, 0, 1], jac[k, 1, 0], jac[k, 1, 1]
            for j in range(n):
                oy = (j + 0.5) / n - 0.5
                for i in range(n):
                    ox = (i + 0.5) / n - 0.5
                    _lookup(texture, px + a * ox + b * oy, py + c2 * ox + d * oy, kind, radius, wrap_s, wrap_t, acc, wx, wy)
            inv = 1.0 / (n * n)
            for cc in range(ch):
                out[y, x, cc] = max(acc[cc] * inv, lo) if kind >= 2 else acc[cc] * inv


@numba.njit(cache=True, nogil=True, parallel=True)
def _jacobians(shared_tri_st, input_tri_st, out_w, out_h, in_w, in_h, limit, slack, jac, subs):
    """Per triangle, d in_px / d out_px (zero where the shared triangle is flat) and the
    sub-samples per axis: its larger singular value less ``slack``, rounded up, in [1, limit]."""
    for k in numba.prange(shared_tri_st.shape[0]):
        # edge vectors in pixels (y down in both images: the flips cancel in the product)
        a00 = (shared_tri_st[k, 1, 0] - shared_tri_st[k, 0, 0]) * out_w
        a10 = -(shared_tri_st[k, 1, 1] - shared_tri_st[k, 0, 1]) * out_h
        a01 = (shared_tri_st[k, 2, 0] - shared_tri_st[k, 0, 0]) * out_w
        a11 = -(shared_tri_st[k, 2, 1] - shared_tri_st[k, 0, 1]) * out_h
        b00 = (input_tri_st[k, 1, 0] - input_tri_st[k, 0, 0]) * in_w
        b10 = -(input_tri_st[k, 1, 1] - input_tri_st[k, 0, 1]) * in_h
        b01 = (input_tri_st[k, 2, 0] - input_tri_st[k, 0, 0]) * in_w
        b11 = -(input_tri_st[k, 2, 1] - input_tri_st[k, 0, 1]) * in_h
        det = a00 * a11 - a01 * a10
        if abs(det) <= SINGULAR_JACOBIAN:
            jac[k, 0, 0] = jac[k, 0, 1] = jac[k, 1, 0] = jac[k, 1, 1] = 0.0
            subs[k] = 1
            continue
        i00, i01, i10, i11 = a11 / det, -a01 / det, -a10 / det, a00 / det
        a = b00 * i00 + b01 * i10
        b = b00 * i01 + b01 * i11
        c = b10 * i00 + b11 * i10
        d = b10 * i01 + b11 * i11
        jac[k, 0, 0], jac[k, 0, 1], jac[k, 1, 0], jac[k, 1, 1] = a, b, c, d
        e = 0.5 * (a * a + b * b + c * c + d * d)  # the larger singular value, in closed form
        sv = np.sqrt(e + np.sqrt(max(e * e - (a * d - b * c) ** 2, 0.0)))
        subs[k] = min(max(int(np.ceil(sv - slack)), 1), limit)


def pixel_jacobians(shared_tri_st: np.ndarray, input_tri_st: np.ndarray, out_size: tuple[int, int],
                    in_size: tuple[int, int], limit: int = MAX_SUPERSAMPLES) -> tuple[np.ndarray, np.ndarray]:
    """Per triangle: (t, 2, 2) input-texture pixels per output pixel (d in_px / d out_px; zero
    for triangles of no area in the shared map), and (t,) int32 sub-samples per axis: the
    Jacobian's larger singular value (input texels one output texel spans) rounded up after
    ``SUPERSAMPLE_SLACK`` (a map at equal resolution rounds to 1.0001, and 2 x 2 sub-samples
    there would only blur), 1 where it does not shrink, at most ``limit``."""
    n = len(shared_tri_st)
    jac = np.empty((n, 2, 2))
    subs = np.empty(n, dtype=np.int32)
    _jacobians(np.ascontiguousarray(shared_tri_st, dtype=np.float64), np.ascontiguousarray(input_tri_st, dtype=np.float64),
               float(out_size[0]), float(out_size[1]), float(in_size[0]), float(in_size[1]), int(limit),
               SUPERSAMPLE_SLACK, jac, subs)
    return jac, subs


def warp_texture(
    texture: np.ndarray,
    coverage: Coverage,
    input_tri_st: np.ndarray,
    wrap: tuple[str, str] = ("repeat", "repeat"),
    filter: str = "bilinear",
    supersample: bool = True,
    signed: bool = False,
    at_texels: tuple[np.ndarray, np.ndarray] | None = None,
) -> np.ndarray:
    """Re-sample ``texture`` from its own UV map into the shared map.

    texture : (th, tw, ch) float32 scene-linear, rows from the top.
    input_tri_st : (t, 3, 2) float64, the triangles in the texture's own map, in the same
    order as the shared-map triangles ``coverage`` was computed from.
    ``filter``: lanczos3, bicubic (Catmull-Rom), bilinear or nearest reconstruction; where the
    shared map shrinks the texture, each texel averages n x n filtered sub-samples spread over
    its footprint (``supersample``; n follows the triangle's Jacobian, at most 8). The sharp
    filters' negative lobes are clamped at 0 (no negative light) unless the values are
    ``signed`` (normals, displacement). ``at_texels``: (flat texel indices (k,), st (k, 2)),
    texels whose point in the texture is given one by one instead (a surface correspondence's
    seams, ``warp/transfer.py``), looked up with the filter and no footprint.
    Returns (h, w, ch) float32 with every texel defined (gutter filled).
    """
    if filter not in FILTERS:
        raise ValueError(f"unknown filter {filter!r}; choose from {', '.join(FILTERS)}")
    h, w = coverage.shape
    tex = np.ascontiguousarray(texture, dtype=np.float32)
    src = np.ascontiguousarray(input_tri_st, dtype=np.float64)
    supersample = supersample and filter != "nearest"  # the thesis's copy stays a plain copy
    if coverage.tri_st is not None and supersample:
        jac, subs = pixel_jacobians(coverage.tri_st, src, (w, h), (tex.shape[1], tex.shape[0]))
    else:
        jac = np.zeros((len(src), 2, 2))
        subs = np.ones(len(src), dtype=np.int32)
    kind, radius = _KERNEL[filter]
    offsets = coverage.gutter_offsets
    if offsets is None:  # every texel has a triangle, or none has
        hit = coverage.tri_id >= 0
        if not hit.any():  # nothing to sample or fill from
            return np.zeros((h, w, tex.shape[2]), dtype=np.float32)
        if not hit.all():  # a Coverage made without its offsets
            offsets = _nearest_known(hit)
    out = np.empty((h, w, tex.shape[2]), dtype=np.float32)  # every texel is sampled or filled
    _sample(coverage.tri_id, coverage.inside, coverage.bary, src, jac, subs, tex, _WRAP_CODE[wrap[0]],
            _WRAP_CODE[wrap[1]], kind, radius, out, -np.inf if signed else 0.0)
    if at_texels is not None and len(at_texels[0]):
        texels, st = at_texels
        out.reshape(-1, tex.shape[2])[texels] = sample_at(tex, st, wrap, filter, signed)
    if offsets is not None:
        _dilate(out, offsets)
    return out


def sample_at(texture: np.ndarray, st: np.ndarray, wrap: tuple[str, str] = ("repeat", "repeat"),
              filter: str = "bilinear", signed: bool = False) -> np.ndarray:
    """(k, ch) float32: ``texture`` looked up with the filter at each of ``st`` (k, 2), one
    sample each (each point a triangle of three equal corners through the warp's kernel)."""
    k = len(st)
    tex = np.ascontiguousarray(texture, dtype=np.float32)
    out = np.empty((1, k, tex.shape[2]), dtype=np.float32)
    if k == 0:
        return out[0]
    corners = np.repeat(np.asarray(st, dtype=np.float64)[:, None, :], 3, axis=1)
    bary = np.zeros((1, k, 3), dtype=np.float32)
    bary[..., 0] = 1.0
    kind, radius = _KERNEL[filter]
    _sample(np.arange(k, dtype=np.int32)[None, :], np.zeros((1, k), dtype=np.bool_), bary,
            np.ascontiguousarray(corners), np.zeros((k, 2, 2)),
            np.ones(k, dtype=np.int32), tex, _WRAP_CODE[wrap[0]], _WRAP_CODE[wrap[1]], kind, radius, out,
            -np.inf if signed else 0.0)
    return out[0]

