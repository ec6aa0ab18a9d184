// The gutter's nearest-known-texel search (an exact Euclidean feature transform, Felzenszwalb
// and Huttenlocher 2012) and the gather that fills it (_kernels/gutter.py).
#include "kernels.hpp"

namespace usdmorph {

static constexpr std::int64_t COLUMN_BLOCK = 16;

bool nearest_known(const Parallel& par, const View<bool, 2>& known, const View<std::int32_t, 3>& off) {
    const std::int64_t h = known.size(0), w = known.size(1);
    std::vector<std::int32_t> near_row(static_cast<std::size_t>(h * w));
    auto nr = [&](std::int64_t y, std::int64_t x) -> std::int32_t& { return near_row[static_cast<std::size_t>(y * w + x)]; };
    const std::int64_t blocks = (w + COLUMN_BLOCK - 1) / COLUMN_BLOCK;
    if (!par.for_each(blocks, [&](std::int64_t blk) {
            const std::int64_t x0 = blk * COLUMN_BLOCK;
            const std::int64_t x1 = std::min(x0 + COLUMN_BLOCK, w);
            std::vector<std::int64_t> last(x1 - x0, -1), nxt(x1 - x0, -1);
            for (std::int64_t y = 0; y < h; ++y)
                for (std::int64_t x = x0; x < x1; ++x) {
                    if (known(y, x)) last[x - x0] = y;
                    nr(y, x) = static_cast<std::int32_t>(last[x - x0]);
                }
            for (std::int64_t y = h - 1; y >= 0; --y)
                for (std::int64_t x = x0; x < x1; ++x) {
                    if (known(y, x)) nxt[x - x0] = y;
                    const std::int64_t below = nxt[x - x0];
                    const std::int64_t above = nr(y, x);
                    if (below >= 0 && (above < 0 || below - y < y - above)) nr(y, x) = static_cast<std::int32_t>(below);
                }
        }))
        return false;
    const double inf = std::numeric_limits<double>::infinity();
    return par.for_each(h, [&](std::int64_t y) {
        std::vector<double> f(w), z(w + 1);
        std::vector<std::int64_t> v(w);
        for (std::int64_t u = 0; u < w; ++u) {
            const std::int64_t r = nr(y, u);
            f[u] = r < 0 ? inf : static_cast<double>((r - y) * (r - y));
        }
        std::int64_t k = -1;
        for (std::int64_t q = 0; q < w; ++q) {
            if (f[q] == inf) continue;
            if (k < 0) {
                k = 0;
                v[0] = q;
                z[0] = -inf;
                z[1] = inf;
                continue;
            }
            const double fq = f[q] + static_cast<double>(q * q);
            double sq = (fq - (f[v[k]] + static_cast<double>(v[k] * v[k]))) / (2.0 * q - 2.0 * v[k]);
            while (sq <= z[k]) {
                k -= 1;
                sq = (fq - (f[v[k]] + static_cast<double>(v[k] * v[k]))) / (2.0 * q - 2.0 * v[k]);
            }
            k += 1;
            v[k] = q;
            z[k] = sq;
            z[k + 1] = inf;
        }
        std::int64_t j = 0;
        for (std::int64_t x = 0; x < w; ++x) {
            while (z[j + 1] < static_cast<double>(x)) j += 1;
            const std::int64_t u = v[j];
            off(y, x, 0) = static_cast<std::int32_t>(nr(y, u) - y);
            off(y, x, 1) = static_cast<std::int32_t>(u - x);
        }
    });
}

bool dilate(const Parallel& par, const View<float, 3>& img, const View<std::int32_t, 3>& off) {
    const std::int64_t h = img.size(0), w = img.size(1), ch = img.size(2);
    return par.for_each(h, [&](std::int64_t y) {
        for (std::int64_t x = 0; x < w; ++x) {
            const std::int64_t dy = off(y, x, 0), dx = off(y, x, 1);
            if (dy != 0 || dx != 0)
                for (std::int64_t c = 0; c < ch; ++c) img(y, x, c) = img(y + dy, x + dx, c);
        }
    });
}

}  // namespace usdmorph
