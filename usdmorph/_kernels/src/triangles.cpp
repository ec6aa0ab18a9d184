// Per-triangle figures of (t, 3, 2) float64 triangles, and welding a per-corner UV map
// (_kernels/triangles.py).
#include "kernels.hpp"

namespace usdmorph {

void signed_areas(const View<double, 3>& t, const View<double, 1>& out) {
    for (std::int64_t i = 0; i < t.size(0); ++i) {
        const double a0 = t(i, 1, 0) - t(i, 0, 0), a1 = t(i, 1, 1) - t(i, 0, 1);
        const double b0 = t(i, 2, 0) - t(i, 0, 0), b1 = t(i, 2, 1) - t(i, 0, 1);
        out(i) = 0.5 * (a0 * b1 - a1 * b0);
    }
}

void degenerate(const View<double, 3>& t, double k_area, double k_noise, const View<bool, 1>& out) {
    for (std::int64_t i = 0; i < t.size(0); ++i) {
        const double a0 = t(i, 1, 0) - t(i, 0, 0), a1 = t(i, 1, 1) - t(i, 0, 1);
        const double b0 = t(i, 2, 0) - t(i, 0, 0), b1 = t(i, 2, 1) - t(i, 0, 1);
        const double c0 = b0 - a0, c1 = b1 - a1;
        const double longest2 = py_max(py_max(a0 * a0 + a1 * a1, b0 * b0 + b1 * b1), c0 * c0 + c1 * c1);
        out(i) = std::fabs(a0 * b1 - a1 * b0) <= k_area * longest2 + k_noise * std::sqrt(longest2);
    }
}

std::int64_t weld(const View<std::int64_t, 1>& points, const View<double, 2>& st, const View<double, 2>& values,
                  const View<std::int64_t, 1>& corner_index) {
    const std::int64_t n = points.size(0);
    std::int64_t most = 0;
    for (std::int64_t i = 0; i < n; ++i) most = std::max(most, points(i));
    std::vector<std::int64_t> start(static_cast<std::size_t>(most + 2), 0);
    for (std::int64_t i = 0; i < n; ++i) start[points(i) + 1] += 1;
    for (std::size_t p = 1; p < start.size(); ++p) start[p] += start[p - 1];
    std::vector<std::int64_t> fill(start.begin(), start.end() - 1), order(static_cast<std::size_t>(n));
    for (std::int64_t i = 0; i < n; ++i) order[fill[points(i)]++] = i;
    for (std::size_t p = 0; p + 1 < start.size(); ++p) {
        for (std::int64_t j = start[p] + 1; j < start[p + 1]; ++j) {  // insertion sort by (s, t), stable
            const std::int64_t c = order[j];
            std::int64_t k = j - 1;
            while (k >= start[p] && (st(order[k], 0) > st(c, 0) || (st(order[k], 0) == st(c, 0) && st(order[k], 1) > st(c, 1)))) {
                order[k + 1] = order[k];
                k -= 1;
            }
            order[k + 1] = c;
        }
    }
    std::int64_t group = -1;
    for (std::int64_t j = 0; j < n; ++j) {
        const std::int64_t c = order[j];
        if (j == 0 || points(c) != points(order[j - 1]) || st(c, 0) != st(order[j - 1], 0) || st(c, 1) != st(order[j - 1], 1)) {
            group += 1;
            values(group, 0) = st(c, 0);
            values(group, 1) = st(c, 1);
        }
        corner_index(c) = group;
    }
    return group + 1;
}

}  // namespace usdmorph
