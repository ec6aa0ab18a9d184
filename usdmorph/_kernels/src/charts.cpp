// Charts and the triangle graph: crossing boundary edges within a chart, the breadth-first walk
// over neighbouring triangles, the angle unwrapping along it (_kernels/charts.py).
#include "kernels.hpp"

namespace usdmorph {

static const double PI = 3.141592653589793;

static inline double orient(double ax, double ay, double bx, double by, double cx, double cy) {
    return (bx - ax) * (cy - ay) - (by - ay) * (cx - ax);
}

void crossings(const View<double, 2>& values, const View<std::int64_t, 2>& edges, const View<std::int64_t, 1>& chart,
               const View<std::int64_t, 1>& order, const View<std::int64_t, 1>& out, const View<bool, 1>& crossed) {
    const std::int64_t m = order.size(0);
    for (std::int64_t c = 0; c < out.size(0); ++c) out(c) = 0;
    for (std::int64_t oi = 0; oi < m; ++oi) {
        const std::int64_t i = order(oi);
        const std::int64_t a0 = edges(i, 0), a1 = edges(i, 1);
        const double ax = values(a0, 0), ay = values(a0, 1), bx = values(a1, 0), by = values(a1, 1);
        const double xmax = py_max(ax, bx);
        const double ymin = py_min(ay, by), ymax = py_max(ay, by);
        for (std::int64_t oj = oi + 1; oj < m; ++oj) {
            const std::int64_t j = order(oj);
            if (chart(j) != chart(i)) break;
            const std::int64_t b0 = edges(j, 0), b1 = edges(j, 1);
            const double cx = values(b0, 0), cy = values(b0, 1), dx = values(b1, 0), dy = values(b1, 1);
            if (py_min(cx, dx) > xmax) break;
            if (py_max(cy, dy) < ymin || py_min(cy, dy) > ymax) continue;
            if (b0 == a0 || b0 == a1 || b1 == a0 || b1 == a1) continue;
            const double d1 = orient(ax, ay, bx, by, cx, cy);
            const double d2 = orient(ax, ay, bx, by, dx, dy);
            const double d3 = orient(cx, cy, dx, dy, ax, ay);
            const double d4 = orient(cx, cy, dx, dy, bx, by);
            if (((d1 > 0 && d2 < 0) || (d1 < 0 && d2 > 0)) && ((d3 > 0 && d4 < 0) || (d3 < 0 && d4 > 0))) {
                out(chart(i)) += 1;
                crossed(i) = true;
                crossed(j) = true;
            }
        }
    }
}

std::int64_t breadth_first(const View<std::int64_t, 1>& indptr, const View<std::int64_t, 1>& indices,
                           const View<std::int64_t, 1>& seeds, const View<bool, 1>& use, const View<std::int64_t, 1>& order,
                           const View<std::int64_t, 1>& parent) {
    const std::int64_t t = use.size(0);
    std::vector<char> seen(static_cast<std::size_t>(t), 0);
    for (std::int64_t i = 0; i < t; ++i) parent(i) = -1;
    std::int64_t tail = 0;
    for (std::int64_t n = 0; n < seeds.size(0); ++n) {
        const std::int64_t s = seeds(n);
        if (seen[s] || !use(s)) continue;
        seen[s] = 1;
        std::int64_t head = tail;
        order(tail++) = s;
        while (head < tail) {
            const std::int64_t i = order(head++);
            for (std::int64_t p = indptr(i); p < indptr(i + 1); ++p) {
                const std::int64_t j = indices(p);
                if (seen[j] || !use(j)) continue;
                seen[j] = 1;
                parent(j) = i;
                order(tail++) = j;
            }
        }
    }
    return tail;
}

void unwrap_along(const View<double, 1>& gamma, const View<std::int64_t, 1>& order, const View<std::int64_t, 1>& parent,
                  const View<double, 1>& out) {
    for (std::int64_t i = 0; i < gamma.size(0); ++i) out(i) = gamma(i);
    for (std::int64_t n = 0; n < order.size(0); ++n) {
        const std::int64_t j = order(n);
        const std::int64_t i = parent(j);
        if (i < 0) continue;
        double d = out(j) - out(i);
        d -= 2.0 * PI * std::floor((d + PI) / (2.0 * PI));
        out(j) = out(i) + d;
    }
}

}  // namespace usdmorph
