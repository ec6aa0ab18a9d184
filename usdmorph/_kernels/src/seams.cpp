// The seam sweep: gutter texels near a seam take the point across it (_kernels/seams.py;
// warp/seams.py says why). Sequential over seam edges: ties go to the earlier edge.
#include "kernels.hpp"

namespace usdmorph {

bool continue_across(const Parallel& par, const View<double, 3>& tri_px, const View<std::int64_t, 1>& tri_a,
                     const View<std::int64_t, 1>& tri_b, const View<std::int64_t, 2>& a, const View<std::int64_t, 2>& b,
                     const View<std::int64_t, 1>& chart, const View<bool, 2>& inside, const View<std::int32_t, 2>& tri_id,
                     const View<float, 3>& bary, double reach, const View<double, 2>& best, double pixel_area,
                     double seam_edge_length2, double seam_slack) {
    const std::int64_t h = inside.size(0), w = inside.size(1);
    for (std::int64_t y = 0; y < h; ++y)
        for (std::int64_t x = 0; x < w; ++x) best(y, x) = std::numeric_limits<double>::infinity();
    const std::int64_t edges = tri_a.size(0);
    Parallel one{1, par.interrupted};  // sequential: the order decides ties; still stoppable
    return one.for_each(edges, [&](std::int64_t e) {
        const std::int64_t ka = tri_a(e), kb = tri_b(e);
        const double ax0 = tri_px(ka, a(e, 0), 0), ay0 = tri_px(ka, a(e, 0), 1);
        const double ax1 = tri_px(ka, a(e, 1), 0), ay1 = tri_px(ka, a(e, 1), 1);
        const std::int64_t third = 3 - a(e, 0) - a(e, 1);
        const double ax2 = tri_px(ka, third, 0), ay2 = tri_px(ka, third, 1);
        const double bx0 = tri_px(kb, b(e, 0), 0), by0 = tri_px(kb, b(e, 0), 1);
        const double bx1 = tri_px(kb, b(e, 1), 0), by1 = tri_px(kb, b(e, 1), 1);
        const std::int64_t third_b = 3 - b(e, 0) - b(e, 1);
        const double bx2 = tri_px(kb, third_b, 0), by2 = tri_px(kb, third_b, 1);
        const double dax = ax1 - ax0, day = ay1 - ay0;
        const double dbx = bx1 - bx0, dby = by1 - by0;
        const double la = dax * dax + day * day;
        if (la < seam_edge_length2 || dbx * dbx + dby * dby < seam_edge_length2) return;
        const double side_a = dax * (ay2 - ay0) - day * (ax2 - ax0);
        const double side_b = dbx * (by2 - by0) - dby * (bx2 - bx0);
        if (side_a == 0.0 || side_b == 0.0) return;
        const bool mirror = (side_a > 0) == (side_b > 0);
        double rr, ri;
        if (mirror) {
            rr = (dbx * dax - dby * day) / la;
            ri = (dby * dax + dbx * day) / la;
        } else {
            rr = (dbx * dax + dby * day) / la;
            ri = (dby * dax - dbx * day) / la;
        }
        const std::int64_t xmin = py_max(to_int(std::ceil(py_min(ax0, ax1) - reach)), std::int64_t(0));
        const std::int64_t xmax = py_min(to_int(std::floor(py_max(ax0, ax1) + reach)), w - 1);
        const std::int64_t ymin = py_max(to_int(std::ceil(py_min(ay0, ay1) - reach)), std::int64_t(0));
        const std::int64_t ymax = py_min(to_int(std::floor(py_max(ay0, ay1) + reach)), h - 1);
        const double r2 = reach * reach;
        for (std::int64_t y = ymin; y <= ymax; ++y) {
            for (std::int64_t x = xmin; x <= xmax; ++x) {
                if (inside(y, x)) continue;
                const double fx = static_cast<double>(x), fy = static_cast<double>(y);
                double gx = fx - ax0;
                double gy = fy - ay0;
                if ((dax * gy - day * gx) * side_a > 0) continue;  // on A's own side of the edge
                double u;
                const double d = closest_on_segment(fx, fy, ax0, ay0, ax1, ay1, u);
                if (d > r2 || d >= best(y, x)) continue;
                if (mirror) gy = -gy;
                const double qx = bx0 + rr * gx - ri * gy;
                const double qy = by0 + ri * gx + rr * gy;
                double l0, l1, l2;
                bool ok = barycentric_in(qx, qy, tri_px, kb, pixel_area, l0, l1, l2);
                std::int64_t k = kb;
                if (!(ok && l0 >= -seam_slack && l1 >= -seam_slack && l2 >= -seam_slack)) {
                    const std::int64_t ix = to_int(std::floor(qx + 0.5));
                    const std::int64_t iy = to_int(std::floor(qy + 0.5));
                    bool found = false;
                    if (0 <= ix && ix < w && 0 <= iy && iy < h && inside(iy, ix)) {
                        const std::int64_t kk = tri_id(iy, ix);
                        if (chart(kk) == chart(kb)) {
                            double m0, m1, m2;
                            if (barycentric_in(qx, qy, tri_px, kk, pixel_area, m0, m1, m2)) {
                                k = kk;
                                l0 = m0;
                                l1 = m1;
                                l2 = m2;
                                found = true;
                            }
                        }
                    }
                    if (!found) {
                        if (!ok) continue;
                        l0 = py_max(l0, 0.0);
                        l1 = py_max(l1, 0.0);
                        l2 = py_max(l2, 0.0);
                        const double s = l0 + l1 + l2;
                        if (s <= 0.0) continue;
                        l0 = l0 / s;
                        l1 = l1 / s;
                        l2 = l2 / s;
                    }
                }
                best(y, x) = d;
                tri_id(y, x) = static_cast<std::int32_t>(k);
                bary(y, x, 0) = static_cast<float>(l0);
                bary(y, x, 1) = static_cast<float>(l1);
                bary(y, x, 2) = static_cast<float>(l2);
            }
        }
    });
}

}  // namespace usdmorph
