// Closest points on a triangle mesh: a bounding-volume hierarchy over the triangles (built
// once per surface) and queries that walk it nearest box first, on the room's threads.
//
// The tree is flat arrays the caller holds (correspond/surface.py): per node its box (lo, hi)
// and either its two children or, for a leaf, a run of the triangle order. A query keeps the
// best squared distance so far and skips every box farther than it.
#include "kernels.hpp"

namespace usdmorph {

namespace {

struct Builder {
    const View<double, 3>& tri;
    std::vector<double> centre;  // (t, 3)
    const View<double, 2>& lo;
    const View<double, 2>& hi;
    const View<std::int64_t, 2>& child;
    const View<std::int64_t, 1>& order;
    std::int64_t leaf;
    std::int64_t used = 0;

    std::int64_t build(std::int64_t first, std::int64_t last) {  // [first, last) of order
        const std::int64_t node = used++;
        double l[3] = {std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity(),
                       std::numeric_limits<double>::infinity()};
        double h[3] = {-l[0], -l[1], -l[2]};
        double cl[3] = {l[0], l[1], l[2]}, ch[3] = {h[0], h[1], h[2]};
        for (std::int64_t i = first; i < last; ++i) {
            const std::int64_t t = order(i);
            for (int k = 0; k < 3; ++k)
                for (int d = 0; d < 3; ++d) {
                    l[d] = std::min(l[d], tri(t, k, d));
                    h[d] = std::max(h[d], tri(t, k, d));
                }
            for (int d = 0; d < 3; ++d) {
                cl[d] = std::min(cl[d], centre[3 * t + d]);
                ch[d] = std::max(ch[d], centre[3 * t + d]);
            }
        }
        for (int d = 0; d < 3; ++d) {
            lo(node, d) = l[d];
            hi(node, d) = h[d];
        }
        if (last - first <= leaf) {
            child(node, 0) = -1 - first;  // a leaf: the run [first, last) of order
            child(node, 1) = last;
            return node;
        }
        int axis = 0;
        for (int d = 1; d < 3; ++d)
            if (ch[d] - cl[d] > ch[axis] - cl[axis]) axis = d;
        const std::int64_t mid = first + (last - first) / 2;
        std::int64_t* base = &order(0);
        std::nth_element(base + first, base + mid, base + last, [&](std::int64_t a, std::int64_t b) {
            return centre[3 * a + axis] < centre[3 * b + axis];
        });
        const std::int64_t left = build(first, mid);
        const std::int64_t right = build(mid, last);
        child(node, 0) = left;
        child(node, 1) = right;
        return node;
    }
};

inline double box_distance2(const View<double, 2>& lo, const View<double, 2>& hi, std::int64_t node, const double* p) {
    double s = 0.0;
    for (int d = 0; d < 3; ++d) {
        const double v = p[d] < lo(node, d) ? lo(node, d) - p[d] : (p[d] > hi(node, d) ? p[d] - hi(node, d) : 0.0);
        s += v * v;
    }
    return s;
}

// The point of triangle (a, b, c) closest to p, by its Voronoi regions (Ericson, Real-Time
// Collision Detection, 5.1.5): (squared distance, barycentrics).
inline double closest_on_triangle(const double* p, const double* a, const double* b, const double* c, double* w) {
    double ab[3], ac[3], ap[3];
    for (int d = 0; d < 3; ++d) {
        ab[d] = b[d] - a[d];
        ac[d] = c[d] - a[d];
        ap[d] = p[d] - a[d];
    }
    auto dot = [](const double* x, const double* y) { return x[0] * y[0] + x[1] * y[1] + x[2] * y[2]; };
    const double d1 = dot(ab, ap), d2 = dot(ac, ap);
    if (d1 <= 0.0 && d2 <= 0.0) {
        w[0] = 1.0, w[1] = 0.0, w[2] = 0.0;
    } else {
        double bp[3], cp[3];
        for (int d = 0; d < 3; ++d) {
            bp[d] = p[d] - b[d];
            cp[d] = p[d] - c[d];
        }
        const double d3 = dot(ab, bp), d4 = dot(ac, bp);
        const double d5 = dot(ab, cp), d6 = dot(ac, cp);
        const double vc = d1 * d4 - d3 * d2;
        const double vb = d5 * d2 - d1 * d6;
        const double va = d3 * d6 - d5 * d4;
        if (d3 >= 0.0 && d4 <= d3) {
            w[0] = 0.0, w[1] = 1.0, w[2] = 0.0;
        } else if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) {
            const double v = d1 / (d1 - d3);
            w[0] = 1.0 - v, w[1] = v, w[2] = 0.0;
        } else if (d6 >= 0.0 && d5 <= d6) {
            w[0] = 0.0, w[1] = 0.0, w[2] = 1.0;
        } else if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) {
            const double v = d2 / (d2 - d6);
            w[0] = 1.0 - v, w[1] = 0.0, w[2] = v;
        } else if (va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0) {
            const double v = (d4 - d3) / ((d4 - d3) + (d5 - d6));
            w[0] = 0.0, w[1] = 1.0 - v, w[2] = v;
        } else {
            const double den = va + vb + vc;
            if (den > 0.0) {
                const double v = vb / den, u = vc / den;
                w[0] = 1.0 - v - u, w[1] = v, w[2] = u;
            } else {  // a degenerate triangle: its first corner
                w[0] = 1.0, w[1] = 0.0, w[2] = 0.0;
            }
        }
    }
    double s = 0.0;
    for (int d = 0; d < 3; ++d) {
        const double q = w[0] * a[d] + w[1] * b[d] + w[2] * c[d] - p[d];
        s += q * q;
    }
    return s;
}

}  // namespace

std::int64_t build_tree(const View<double, 3>& tri, std::int64_t leaf, const View<double, 2>& lo, const View<double, 2>& hi,
                        const View<std::int64_t, 2>& child, const View<std::int64_t, 1>& order) {
    const std::int64_t t = tri.size(0);
    if (t == 0) return 0;
    Builder b{tri, std::vector<double>(3 * t), lo, hi, child, order, std::max<std::int64_t>(1, leaf)};
    for (std::int64_t i = 0; i < t; ++i) {
        order(i) = i;
        for (int d = 0; d < 3; ++d) b.centre[3 * i + d] = (tri(i, 0, d) + tri(i, 1, d) + tri(i, 2, d)) / 3.0;
    }
    b.build(0, t);
    return b.used;
}

bool closest_points(const Parallel& par, const View<double, 3>& tri, const View<double, 2>& lo, const View<double, 2>& hi,
                    const View<std::int64_t, 2>& child, const View<std::int64_t, 1>& order, const View<double, 2>& queries,
                    const View<double, 1>& dist2, const View<std::int64_t, 1>& out_tri, const View<double, 2>& bary) {
    const std::int64_t nodes = lo.size(0);
    return par.for_each(queries.size(0), [&](std::int64_t q) {
        const double p[3] = {queries(q, 0), queries(q, 1), queries(q, 2)};
        double best = std::numeric_limits<double>::infinity();
        std::int64_t best_tri = -1;
        double best_w[3] = {1.0, 0.0, 0.0};
        std::int64_t stack[128];
        int top = 0;
        if (nodes > 0) stack[top++] = 0;
        while (top > 0) {
            const std::int64_t node = stack[--top];
            if (box_distance2(lo, hi, node, p) >= best) continue;
            if (child(node, 0) < 0) {
                for (std::int64_t i = -1 - child(node, 0); i < child(node, 1); ++i) {
                    const std::int64_t t = order(i);
                    double w[3];
                    const double a[3] = {tri(t, 0, 0), tri(t, 0, 1), tri(t, 0, 2)};
                    const double b[3] = {tri(t, 1, 0), tri(t, 1, 1), tri(t, 1, 2)};
                    const double c[3] = {tri(t, 2, 0), tri(t, 2, 1), tri(t, 2, 2)};
                    const double s = closest_on_triangle(p, a, b, c, w);
                    if (s < best || (s == best && t < best_tri)) {
                        best = s;
                        best_tri = t;
                        best_w[0] = w[0], best_w[1] = w[1], best_w[2] = w[2];
                    }
                }
                continue;
            }
            const std::int64_t l = child(node, 0), r = child(node, 1);
            const double dl = box_distance2(lo, hi, l, p), dr = box_distance2(lo, hi, r, p);
            if (top + 2 > 128) continue;  // deeper than any balanced tree of 2^60 triangles
            if (dl < dr) {  // the nearer child on top: visited first
                if (dr < best) stack[top++] = r;
                if (dl < best) stack[top++] = l;
            } else {
                if (dl < best) stack[top++] = l;
                if (dr < best) stack[top++] = r;
            }
        }
        dist2(q) = best_tri < 0 ? std::numeric_limits<double>::infinity() : best;
        out_tri(q) = best_tri;
        for (int d = 0; d < 3; ++d) bary(q, d) = best_w[d];
    });
}

}  // namespace usdmorph
