// Texture lookups through the shared map (thesis eq. 3.10-3.11): the separable reconstruction
// filters under the four wrap modes, the per-texel sampler with its footprint supersampling,
// and the per-triangle Jacobians (_kernels/sampling.py).
#include "kernels.hpp"

namespace usdmorph {

static const double PI = 3.141592653589793;

// Texel index of an axis of n texels under the wrap mode (0 repeat, 1 clamp, 2 mirror, 3 black);
// -1 for 'black' outside.
static inline std::int64_t wrap(std::int64_t i, std::int64_t n, std::int64_t mode) {
    if (mode == 0) return py_mod(i, n);
    if (mode == 1) return py_min(py_max(i, std::int64_t(0)), n - 1);
    if (mode == 2) {
        const std::int64_t period = 2 * n;
        i = py_mod(i, period);
        return i < n ? i : period - 1 - i;
    }
    if (i < 0 || i >= n) return -1;
    return i;
}

// Catmull-Rom (bicubic, a = -0.5) weight at distance d texels.
static inline double catmull_rom(double d) {
    d = std::fabs(d);
    if (d < 1.0) return (1.5 * d - 2.5) * d * d + 1.0;
    if (d < 2.0) return ((-0.5 * d + 2.5) * d - 4.0) * d + 2.0;
    return 0.0;
}

// The six lanczos3 weights of taps at distances u + 2 ... u - 3 (u in [0, 1)); their sum.
static inline double lanczos3_row(double u, double* wts, double lanczos_centre) {
    if (u < lanczos_centre) {
        for (int i = 0; i < 6; ++i) wts[i] = 0.0;
        wts[2] = 1.0;
        return 1.0;
    }
    const double s1 = std::sin(PI * u);
    double total = 0.0;
    for (int i = 0; i < 6; ++i) {
        const double d = u + 2.0 - i;
        const double sign = (i % 2) == 0 ? 1.0 : -1.0;
        const double wt = 3.0 * sign * s1 * std::sin(PI * d / 3.0) / (PI * PI * d * d);
        wts[i] = wt;
        total += wt;
    }
    return total;
}

struct Texture {
    const View<float, 3>& t;
    std::int64_t th, tw, ch;
};

// Add the filtered value at continuous pixel (px, py) into acc (ch,).
static inline void lookup(const Texture& tex, double px, double py, std::int64_t kind, std::int64_t radius,
                          std::int64_t wrap_s, std::int64_t wrap_t, double* acc, double* wx, double* wy,
                          double lanczos_centre) {
    const auto& texture = tex.t;
    const std::int64_t th = tex.th, tw = tex.tw, ch = tex.ch;
    if (kind == 0) {
        const std::int64_t ix = wrap(to_int(std::floor(px + 0.5)), tw, wrap_s);
        const std::int64_t iy = wrap(to_int(std::floor(py + 0.5)), th, wrap_t);
        if (ix >= 0 && iy >= 0)
            for (std::int64_t c = 0; c < ch; ++c) acc[c] += texture(iy, ix, c);
        return;
    }
    const double fx = std::floor(px);
    const double fy = std::floor(py);
    const std::int64_t x0 = to_int(fx) - radius + 1;
    const std::int64_t y0 = to_int(fy) - radius + 1;
    const std::int64_t n = 2 * radius;
    double norm;
    if (kind == 1) {
        wx[0] = 1.0 - (px - fx);
        wx[1] = px - fx;
        wy[0] = 1.0 - (py - fy);
        wy[1] = py - fy;
        norm = 1.0;
    } else if (kind == 3) {
        norm = 1.0 / (lanczos3_row(px - fx, wx, lanczos_centre) * lanczos3_row(py - fy, wy, lanczos_centre));
    } else {
        double sx = 0.0, sy = 0.0;
        for (std::int64_t i = 0; i < n; ++i) {
            wx[i] = catmull_rom(px - static_cast<double>(x0 + i));
            sx += wx[i];
            wy[i] = catmull_rom(py - static_cast<double>(y0 + i));
            sy += wy[i];
        }
        norm = 1.0 / (sx * sy);
    }
    if (x0 >= 0 && y0 >= 0 && x0 + n <= tw && y0 + n <= th) {
        for (std::int64_t j = 0; j < n; ++j)
            for (std::int64_t i = 0; i < n; ++i) {
                const double wgt = wx[i] * wy[j] * norm;
                for (std::int64_t c = 0; c < ch; ++c) acc[c] += wgt * texture(y0 + j, x0 + i, c);
            }
        return;
    }
    for (std::int64_t j = 0; j < n; ++j) {
        const std::int64_t iy = wrap(y0 + j, th, wrap_t);
        if (iy < 0) continue;
        for (std::int64_t i = 0; i < n; ++i) {
            const std::int64_t ix = wrap(x0 + i, tw, wrap_s);
            if (ix < 0) continue;
            const double wgt = wx[i] * wy[j] * norm;
            for (std::int64_t c = 0; c < ch; ++c) acc[c] += wgt * texture(iy, ix, c);
        }
    }
}

// The bilinear value at continuous pixel (px, py) into `o` (ch floats: out[y, x]).
static inline void bilinear_into(const Texture& tex, double px, double py, std::int64_t wrap_s, std::int64_t wrap_t, float* o) {
    const float* base = tex.t.data;
    const std::int64_t th = tex.th, tw = tex.tw, ch = tex.ch;
    const double fx = std::floor(px);
    const double fy = std::floor(py);
    const double ax = px - fx;
    const double ay = py - fy;
    const std::int64_t x0 = to_int(fx);
    const std::int64_t y0 = to_int(fy);
    if (x0 >= 0 && y0 >= 0 && x0 + 1 < tw && y0 + 1 < th) {
        const float* r0 = base + (y0 * tw + x0) * ch;  // texels (x0, y0) and (x0 + 1, y0)
        const float* r1 = r0 + tw * ch;  // the row below
        for (std::int64_t c = 0; c < ch; ++c) {
            const double top = r0[c] + ax * static_cast<float>(r0[ch + c] - r0[c]);
            const double bot = r1[c] + ax * static_cast<float>(r1[ch + c] - r1[c]);
            o[c] = static_cast<float>(top + ay * (bot - top));
        }
        return;
    }
    const std::int64_t xa = wrap(x0, tw, wrap_s);
    const std::int64_t xb = wrap(x0 + 1, tw, wrap_s);
    const std::int64_t ya = wrap(y0, th, wrap_t);
    const std::int64_t yb = wrap(y0 + 1, th, wrap_t);
    for (std::int64_t c = 0; c < ch; ++c) {
        // numba unified each value's type with the 0.0 of its other branch: float64
        const double v00 = (xa >= 0 && ya >= 0) ? static_cast<double>(base[(ya * tw + xa) * ch + c]) : 0.0;
        const double v01 = (xb >= 0 && ya >= 0) ? static_cast<double>(base[(ya * tw + xb) * ch + c]) : 0.0;
        const double v10 = (xa >= 0 && yb >= 0) ? static_cast<double>(base[(yb * tw + xa) * ch + c]) : 0.0;
        const double v11 = (xb >= 0 && yb >= 0) ? static_cast<double>(base[(yb * tw + xb) * ch + c]) : 0.0;
        const double top = v00 + ax * (v01 - v00);
        const double bot = v10 + ax * (v11 - v10);
        o[c] = static_cast<float>(top + ay * (bot - top));
    }
}

// Catmull-Rom at (px, py) into `o` (out[y, x]), clamped at lo, when all 4 x 4 taps lie inside.
static inline bool bicubic_into(const Texture& tex, double px, double py, float* o, double lo) {
    const float* base = tex.t.data;
    const std::int64_t th = tex.th, tw = tex.tw, ch = tex.ch;
    const double fx = std::floor(px);
    const double fy = std::floor(py);
    const std::int64_t x0 = to_int(fx) - 1;
    const std::int64_t y0 = to_int(fy) - 1;
    if (x0 < 0 || y0 < 0 || x0 + 4 > tw || y0 + 4 > th) return false;
    const double u = px - fx, v = py - fy;
    const double u2 = u * u, v2 = v * v;
    const double u3 = u2 * u, v3 = v2 * v;
    const double a0 = 0.5 * (-u3 + 2.0 * u2 - u);
    const double a1 = 0.5 * (3.0 * u3 - 5.0 * u2 + 2.0);
    const double a2 = 0.5 * (-3.0 * u3 + 4.0 * u2 + u);
    const double a3 = 0.5 * (u3 - u2);
    const double b0 = 0.5 * (-v3 + 2.0 * v2 - v);
    const double b1 = 0.5 * (3.0 * v3 - 5.0 * v2 + 2.0);
    const double b2 = 0.5 * (-3.0 * v3 + 4.0 * v2 + v);
    const double b3 = 0.5 * (v3 - v2);
    const std::int64_t row = tw * ch;
    const float* p0 = base + (y0 * tw + x0) * ch;
    for (std::int64_t c = 0; c < ch; ++c) {
        double r[4];
        for (int j = 0; j < 4; ++j) {
            const float* p = p0 + j * row + c;
            r[j] = a0 * p[0] + a1 * p[ch] + a2 * p[2 * ch] + a3 * p[3 * ch];
        }
        o[c] = static_cast<float>(py_max(b0 * r[0] + b1 * r[1] + b2 * r[2] + b3 * r[3], lo));
    }
    return true;
}

bool sample(const Parallel& par, const View<std::int32_t, 2>& tri_id, const View<bool, 2>& inside, const View<float, 3>& bary,
            const View<double, 3>& src_tri_st, const View<double, 3>& jac, const View<std::int32_t, 1>& subs,
            const View<float, 3>& texture, std::int64_t wrap_s, std::int64_t wrap_t, std::int64_t kind, std::int64_t radius,
            const View<float, 3>& out, double lo, double lanczos_centre) {
    const std::int64_t h = tri_id.size(0), w = tri_id.size(1);
    const Texture tex{texture, texture.size(0), texture.size(1), texture.size(2)};
    const std::int64_t ch = tex.ch;
    const double th = static_cast<double>(tex.th), tw = static_cast<double>(tex.tw);
    return par.for_each(h, [&](std::int64_t y) {
        std::vector<double> acc(ch, 0.0);
        double wx[8] = {0}, wy[8] = {0};
        std::int64_t last = -1;
        double px = 0.0, py = 0.0;
        const std::int32_t* id_row = tri_id.data + y * w;
        const bool* in_row = inside.data + y * w;
        const float* bary_row = bary.data + y * w * 3;
        float* out_row = out.data + y * w * ch;
        const double* J = jac.data;  // (t, 2, 2)
        const double* S = src_tri_st.data;  // (t, 3, 2)
        for (std::int64_t x = 0; x < w; ++x) {
            const std::int64_t k = id_row[x];
            if (k < 0) {
                last = -1;
                continue;
            }
            if (k == last && in_row[x]) {
                px += J[4 * k];
                py += J[4 * k + 2];
            } else {
                const float* l = bary_row + 3 * x;
                const double* c = S + 6 * k;
                const double s = (l[0] * c[0] + l[1] * c[2] + l[2] * c[4]);
                const double t = (l[0] * c[1] + l[1] * c[3] + l[2] * c[5]);
                px = s * tw - 0.5;
                py = (1.0 - t) * th - 0.5;
                last = (in_row[x] && (J[4 * k] != 0.0 || J[4 * k + 2] != 0.0)) ? k : -1;
            }
            const std::int64_t n = subs.data[k];
            float* o = out_row + x * ch;
            if (n <= 1 && kind == 1) {
                bilinear_into(tex, px, py, wrap_s, wrap_t, o);
                continue;
            }
            if (n <= 1 && kind == 2 && bicubic_into(tex, px, py, o, lo)) continue;
            for (std::int64_t cc = 0; cc < ch; ++cc) acc[cc] = 0.0;
            if (n <= 1) {
                lookup(tex, px, py, kind, radius, wrap_s, wrap_t, acc.data(), wx, wy, lanczos_centre);
                for (std::int64_t cc = 0; cc < ch; ++cc)
                    out(y, x, cc) = static_cast<float>(kind >= 2 ? py_max(acc[cc], lo) : acc[cc]);
                continue;
            }
            const double a = jac(k, 0, 0), b = jac(k, 0, 1), c2 = jac(k, 1, 0), d = jac(k, 1, 1);
            for (std::int64_t j = 0; j < n; ++j) {
                const double oy = (static_cast<double>(j) + 0.5) / static_cast<double>(n) - 0.5;
                for (std::int64_t i = 0; i < n; ++i) {
                    const double ox = (static_cast<double>(i) + 0.5) / static_cast<double>(n) - 0.5;
                    lookup(tex, px + a * ox + b * oy, py + c2 * ox + d * oy, kind, radius, wrap_s, wrap_t, acc.data(), wx, wy,
                           lanczos_centre);
                }
            }
            const double inv = 1.0 / static_cast<double>(n * n);
            for (std::int64_t cc = 0; cc < ch; ++cc)
                out(y, x, cc) = static_cast<float>(kind >= 2 ? py_max(acc[cc] * inv, lo) : acc[cc] * inv);
        }
    });
}

bool jacobians(const Parallel& par, const View<double, 3>& shared_tri_st, const View<double, 3>& input_tri_st, double out_w,
               double out_h, double in_w, double in_h, std::int64_t limit, double slack, const View<double, 3>& jac,
               const View<std::int32_t, 1>& subs, double singular_jacobian) {
    return par.for_each(shared_tri_st.size(0), [&](std::int64_t k) {
        const double a00 = (shared_tri_st(k, 1, 0) - shared_tri_st(k, 0, 0)) * out_w;
        const double a10 = -(shared_tri_st(k, 1, 1) - shared_tri_st(k, 0, 1)) * out_h;
        const double a01 = (shared_tri_st(k, 2, 0) - shared_tri_st(k, 0, 0)) * out_w;
        const double a11 = -(shared_tri_st(k, 2, 1) - shared_tri_st(k, 0, 1)) * out_h;
        const double b00 = (input_tri_st(k, 1, 0) - input_tri_st(k, 0, 0)) * in_w;
        const double b10 = -(input_tri_st(k, 1, 1) - input_tri_st(k, 0, 1)) * in_h;
        const double b01 = (input_tri_st(k, 2, 0) - input_tri_st(k, 0, 0)) * in_w;
        const double b11 = -(input_tri_st(k, 2, 1) - input_tri_st(k, 0, 1)) * in_h;
        const double det = a00 * a11 - a01 * a10;
        if (std::fabs(det) <= singular_jacobian) {
            jac(k, 0, 0) = jac(k, 0, 1) = jac(k, 1, 0) = jac(k, 1, 1) = 0.0;
            subs(k) = 1;
            return;
        }
        const double i00 = a11 / det, i01 = -a01 / det, i10 = -a10 / det, i11 = a00 / det;
        const double a = b00 * i00 + b01 * i10;
        const double b = b00 * i01 + b01 * i11;
        const double c = b10 * i00 + b11 * i10;
        const double d = b10 * i01 + b11 * i11;
        jac(k, 0, 0) = a;
        jac(k, 0, 1) = b;
        jac(k, 1, 0) = c;
        jac(k, 1, 1) = d;
        const double e = 0.5 * (a * a + b * b + c * c + d * d);
        const double ad_bc = a * d - b * c;
        const double sv = std::sqrt(e + std::sqrt(py_max(e * e - ad_bc * ad_bc, 0.0)));
        subs(k) = static_cast<std::int32_t>(py_min(py_max(to_int(std::ceil(sv - slack)), std::int64_t(1)), limit));
    });
}

}  // namespace usdmorph
