// Per-texel passes over (h, w, c) float32 images: the cross-fade (thesis eq. 3.13), float32 ->
// IEEE 754 half bits, and unit normals re-expressed in the shared map's frames (_kernels/pixels.py).
#include <cstring>

#include "kernels.hpp"

namespace usdmorph {

bool cross_fade(const Parallel& par, const View<float, 3>& a, const View<float, 3>& b, double w, const View<float, 3>& out) {
    const std::int64_t h = a.size(0), n = a.size(1) * a.size(2);
    return par.for_each(h, [&](std::int64_t y) {
        const float* pa = a.data + y * n;
        const float* pb = b.data + y * n;
        float* o = out.data + y * n;
        for (std::int64_t i = 0; i < n; ++i) o[i] = static_cast<float>((1.0 - w) * pa[i] + w * pb[i]);
    });
}

// The half's bits for a float32's bits: round to nearest, ties to even.
static inline std::uint16_t half_bits(std::uint32_t bits) {
    const std::uint16_t sign = static_cast<std::uint16_t>((bits >> 16) & 0x8000u);
    const std::uint32_t mag = bits & 0x7FFFFFFFu;
    if (mag > 0x7F800000u) return sign | 0x7E00u;  // NaN
    if (mag >= 0x477FF000u) return sign | 0x7C00u;  // 65520 and beyond round to infinity
    if (mag < 0x38800000u) {  // below 2^-14: a subnormal half, in units of 2^-24
        const std::int64_t exponent = static_cast<std::int64_t>(mag >> 23);
        if (exponent < 102) return sign;  // below 2^-25 (and 2^-25 itself, a tie, to even): zero
        const std::int64_t mantissa = static_cast<std::int64_t>(mag & 0x7FFFFFu) | 0x800000;
        const std::int64_t shift = 126 - exponent;  // 14..24
        std::int64_t q = mantissa >> shift;
        const std::int64_t r = mantissa & ((std::int64_t(1) << shift) - 1);
        const std::int64_t half = std::int64_t(1) << (shift - 1);
        if (r > half || (r == half && (q & 1))) q += 1;
        return static_cast<std::uint16_t>(sign | static_cast<std::uint16_t>(q));
    }
    std::uint32_t base = (mag >> 13) - 0x1C000u;  // rebias the exponent 127 -> 15
    const std::uint32_t rest = mag & 0x1FFFu;
    if (rest > 0x1000u || (rest == 0x1000u && (base & 1u))) base += 1u;
    return static_cast<std::uint16_t>(sign | static_cast<std::uint16_t>(base));
}

// half_bits of the value clamped to half's range first (NaN stays NaN).
static inline std::uint16_t half_bits_clamped(std::uint32_t bits) {
    const std::uint32_t mag = bits & 0x7FFFFFFFu;
    if (mag > 0x477FE000u && mag <= 0x7F800000u)
        return static_cast<std::uint16_t>(((bits >> 16) & 0x8000u) | 0x7BFFu);
    return half_bits(bits);
}

bool to_half(const Parallel& par, const View<std::uint32_t, 3>& bits, const View<std::uint16_t, 3>& out, bool clamp) {
    const std::int64_t h = bits.size(0), w = bits.size(1), c = bits.size(2);
    return par.for_each(h, [&](std::int64_t y) {
        const std::uint32_t* in = bits.data + y * w * c;
        for (std::int64_t k = 0; k < c; ++k) {  // plane by plane: each output row written in order
            std::uint16_t* o = out.data + (k * h + y) * w;
            if (clamp)
                for (std::int64_t x = 0; x < w; ++x) o[x] = half_bits_clamped(in[x * c + k]);
            else
                for (std::int64_t x = 0; x < w; ++x) o[x] = half_bits(in[x * c + k]);
        }
    });
}

bool blend_to_half(const Parallel& par, const View<float, 3>& a, const View<float, 3>& b, double weight,
                   const View<std::uint16_t, 3>& out) {
    const std::int64_t h = a.size(0), w = a.size(1), c = a.size(2);
    return par.for_each(h, [&](std::int64_t y) {
        const float* pa = a.data + y * w * c;
        const float* pb = b.data + y * w * c;
        for (std::int64_t k = 0; k < c; ++k) {
            std::uint16_t* o = out.data + (k * h + y) * w;
            for (std::int64_t x = 0; x < w; ++x) {
                const float v = static_cast<float>((1.0 - weight) * pa[x * c + k] + weight * pb[x * c + k]);
                std::uint32_t u;
                std::memcpy(&u, &v, sizeof u);
                o[x] = half_bits_clamped(u);
            }
        }
    });
}

bool reframe(const Parallel& par, const View<float, 3>& img, const View<std::int32_t, 2>& tri_id,
             const View<std::int32_t, 3>& offsets, bool has_offsets, const View<double, 3>& u, double zero_length) {
    const std::int64_t h = tri_id.size(0), w = tri_id.size(1);
    return par.for_each(h, [&](std::int64_t y) {
        for (std::int64_t x = 0; x < w; ++x) {
            std::int64_t k = tri_id(y, x);
            if (k < 0 && has_offsets) k = tri_id(y + offsets(y, x, 0), x + offsets(y, x, 1));
            double nx = img(y, x, 0), ny = img(y, x, 1);  // float64 in numba (unified with the turn's)
            const float nz = img(y, x, 2);
            if (k >= 0) {
                const double tx = u(k, 0, 0) * nx + u(k, 0, 1) * ny;
                const double ty = u(k, 1, 0) * nx + u(k, 1, 1) * ny;
                nx = tx;
                ny = ty;
            }
            const double norm = std::sqrt(nx * nx + ny * ny + static_cast<double>(nz * nz));
            if (norm > zero_length) {
                img(y, x, 0) = static_cast<float>(nx / norm);
                img(y, x, 1) = static_cast<float>(ny / norm);
                img(y, x, 2) = static_cast<float>(nz / norm);
            } else {
                img(y, x, 0) = 0.0f;
                img(y, x, 1) = 0.0f;
                img(y, x, 2) = 1.0f;
            }
        }
    });
}

bool normalise(const Parallel& par, const View<float, 3>& img, double zero_length) {
    const std::int64_t h = img.size(0), w = img.size(1);
    return par.for_each(h, [&](std::int64_t y) {
        for (std::int64_t x = 0; x < w; ++x) {
            const float a = img(y, x, 0), b = img(y, x, 1), c = img(y, x, 2);
            const float n = std::sqrt(a * a + b * b + c * c);  // float32 throughout, as numba had it
            if (n > zero_length) {
                img(y, x, 0) = a / n;
                img(y, x, 1) = b / n;
                img(y, x, 2) = c / n;
            } else {
                img(y, x, 0) = 0.0f;
                img(y, x, 1) = 0.0f;
                img(y, x, 2) = 1.0f;
            }
        }
    });
}

}  // namespace usdmorph
