"""Texture lookups through the shared map (thesis eq. 3.10-3.11): the separable
reconstruction filters (nearest, bilinear, Catmull-Rom bicubic, lanczos3) under the four wrap
modes, the per-texel sampler with its footprint supersampling, and the per-triangle Jacobians
that size the footprint (``warp/resample.py`` is their face)."""

from __future__ import annotations

import numpy as np

from ..tolerances import LANCZOS_CENTRE, SINGULAR_JACOBIAN
from ._jit import inline, parallel, prange
from .geometry import st_to_pixel


@inline
def wrap(i, n, mode):
    """Texel index i of an axis of n texels under the wrap mode (0 repeat, 1 clamp, 2 mirror,
    3 black); -1 for 'black' outside."""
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


@inline
def catmull_rom(d):
    """Catmull-Rom (bicubic, a = -0.5) weight at distance d texels."""
    d = abs(d)
    if d < 1.0:
        return (1.5 * d - 2.5) * d * d + 1.0
    if d < 2.0:
        return ((-0.5 * d + 2.5) * d - 4.0) * d + 2.0
    return 0.0


@inline
def lanczos3_row(u, wts):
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


@inline
def lookup(texture, px, py, kind, radius, wrap_s, wrap_t, acc, wx, wy):
    """Add the filtered value at continuous pixel (px, py) into ``acc`` (ch,): separable
    kernel weights, normalised so a constant texture stays constant; 'black' taps read 0."""
    th, tw, ch = texture.shape
    if kind == 0:
        ix = wrap(int(np.floor(px + 0.5)), tw, wrap_s)
        iy = wrap(int(np.floor(py + 0.5)), th, wrap_t)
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
        norm = 1.0 / (lanczos3_row(px - fx, wx) * lanczos3_row(py - fy, wy))
    else:
        sx = 0.0
        sy = 0.0
        for i in range(n):
            wx[i] = catmull_rom(px - (x0 + i))
            sx += wx[i]
            wy[i] = catmull_rom(py - (y0 + i))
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
        iy = wrap(y0 + j, th, wrap_t)
        if iy < 0:
            continue
        for i in range(n):
            ix = wrap(x0 + i, tw, wrap_s)
            if ix < 0:
                continue
            wgt = wx[i] * wy[j] * norm
            for c in range(ch):
                acc[c] += wgt * texture[iy, ix, c]


@inline
def bilinear_into(texture, px, py, wrap_s, wrap_t, out, y, x):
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
    xa = wrap(x0, tw, wrap_s)
    xb = wrap(x0 + 1, tw, wrap_s)
    ya = wrap(y0, th, wrap_t)
    yb = wrap(y0 + 1, th, wrap_t)
    for c in range(ch):
        v00 = texture[ya, xa, c] if xa >= 0 and ya >= 0 else 0.0
        v01 = texture[ya, xb, c] if xb >= 0 and ya >= 0 else 0.0
        v10 = texture[yb, xa, c] if xa >= 0 and yb >= 0 else 0.0
        v11 = texture[yb, xb, c] if xb >= 0 and yb >= 0 else 0.0
        top = v00 + ax * (v01 - v00)
        bot = v10 + ax * (v11 - v10)
        out[y, x, c] = top + ay * (bot - top)


@inline
def bicubic_into(texture, px, py, out, y, x, lo):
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


@parallel
def sample(tri_id, inside, bary, src_tri_st, jac, subs, texture, wrap_s, wrap_t, kind, radius, out, lo=0.0):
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
    for y in prange(h):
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
                px, py = st_to_pixel(s, t, tw, th)
                # a run starts at a texel inside a triangle whose Jacobian is known
                last = k if inside[y, x] and (jac[k, 0, 0] != 0.0 or jac[k, 1, 0] != 0.0) else -1
            n = subs[k]
            if n <= 1 and kind == 1:
                bilinear_into(texture, px, py, wrap_s, wrap_t, out, y, x)
                continue
            if n <= 1 and kind == 2 and bicubic_into(texture, px, py, out, y, x, lo):
                continue
            for cc in range(ch):
                acc[cc] = 0.0
            if n <= 1:
                lookup(texture, px, py, kind, radius, wrap_s, wrap_t, acc, wx, wy)
                for cc in range(ch):  # negative lobes of the sharp filters must not make negative light
                    out[y, x, cc] = max(acc[cc], lo) if kind >= 2 else acc[cc]
                continue
            a, b, c2, d = jac[k, 0, 0], jac[k, 0, 1], jac[k, 1, 0], jac[k, 1, 1]
            for j in range(n):
                oy = (j + 0.5) / n - 0.5
                for i in range(n):
                    ox = (i + 0.5) / n - 0.5
                    lookup(texture, px + a * ox + b * oy, py + c2 * ox + d * oy, kind, radius, wrap_s, wrap_t, acc, wx, wy)
            inv = 1.0 / (n * n)
            for cc in range(ch):
                out[y, x, cc] = max(acc[cc] * inv, lo) if kind >= 2 else acc[cc] * inv


@parallel
def jacobians(shared_tri_st, input_tri_st, out_w, out_h, in_w, in_h, limit, slack, jac, subs):
    """Per triangle, d in_px / d out_px (zero where the shared triangle is flat) and the
    sub-samples per axis: its larger singular value less ``slack``, rounded up, in [1, limit]."""
    for k in prange(shared_tri_st.shape[0]):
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
