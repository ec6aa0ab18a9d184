// Triangles into a texel grid: exact coverage, the gutter ring, the overlap count
// (_kernels/raster.py; one band sweep for the three).
#include "kernels.hpp"

namespace usdmorph {

static constexpr std::int64_t BAND = 32;

// Triangles per band of rows, each band's list in increasing triangle index (CSR).
static void bin_bands(const View<double, 3>& tri_px, std::int64_t height, double pad, std::vector<std::int64_t>& count,
                      std::vector<std::int64_t>& order) {
    const std::int64_t n = tri_px.size(0);
    const std::int64_t bands = (height + BAND - 1) / BAND;
    std::vector<std::int64_t> lo(n), hi(n);
    count.assign(bands + 1, 0);
    for (std::int64_t k = 0; k < n; ++k) {
        const double ymin = std::min({tri_px(k, 0, 1), tri_px(k, 1, 1), tri_px(k, 2, 1)}) - pad;
        const double ymax = std::max({tri_px(k, 0, 1), tri_px(k, 1, 1), tri_px(k, 2, 1)}) + pad;
        if (!(ymax >= 0.0 && ymin <= height - 1.0)) {  // also drops NaN
            lo[k] = 1;
            hi[k] = 0;
            continue;
        }
        lo[k] = std::max<std::int64_t>(to_int(std::ceil(ymin)), 0) / BAND;
        hi[k] = std::min<std::int64_t>(to_int(std::floor(ymax)), height - 1) / BAND;
        for (std::int64_t b = lo[k]; b <= hi[k]; ++b) count[b + 1] += 1;
    }
    for (std::int64_t b = 0; b < bands; ++b) count[b + 1] += count[b];
    order.assign(count[bands], 0);
    std::vector<std::int64_t> fill(count.begin(), count.begin() + bands);
    for (std::int64_t k = 0; k < n; ++k)
        for (std::int64_t b = lo[k]; b <= hi[k]; ++b) order[fill[b]++] = k;
}

// min/max as Python's builtins of three floats (numba's min(a, b, c)): the first of the smallest.
static inline double min3(double a, double b, double c) { return py_min(py_min(a, b), c); }
static inline double max3(double a, double b, double c) { return py_max(py_max(a, b), c); }

template <int mode>  // 0 cover, 1 ring, 2 count: one loop, compiled once for each
static bool sweep_as(const Parallel& par, const View<double, 3>& tri_px, std::int64_t height, std::int64_t width, double pad,
                     double radius, const View<bool, 2>& inside, const View<std::int32_t, 2>& tri_id, const View<float, 3>& bary,
                     const View<float, 2>& dist2, const View<std::int32_t, 2>& count, double edge_slack, double pixel_area,
                     double strictly_inside) {
    std::vector<std::int64_t> start, order;
    bin_bands(tri_px, height, pad, start, order);
    const std::int64_t bands = (height + BAND - 1) / BAND;
    const double r2 = radius * radius;
    return par.for_each(bands, [&](std::int64_t band) {
        const std::int64_t row0 = band * BAND;
        const std::int64_t row1 = std::min(row0 + BAND, height) - 1;
        for (std::int64_t j = start[band]; j < start[band + 1]; ++j) {
            const std::int64_t k = order[j];
            const double x0 = tri_px(k, 0, 0), y0 = tri_px(k, 0, 1);
            const double x1 = tri_px(k, 1, 0), y1 = tri_px(k, 1, 1);
            const double x2 = tri_px(k, 2, 0), y2 = tri_px(k, 2, 1);
            const std::int64_t ymin = py_max(to_int(std::ceil(min3(y0, y1, y2) - pad)), row0);
            const std::int64_t ymax = py_min(to_int(std::floor(max3(y0, y1, y2) + pad)), row1);
            const std::int64_t xmin = py_max(to_int(std::ceil(min3(x0, x1, x2) - pad)), std::int64_t(0));
            const std::int64_t xmax = py_min(to_int(std::floor(max3(x0, x1, x2) + pad)), width - 1);
            const double area = (x1 - x0) * (y2 - y0) - (x2 - x0) * (y1 - y0);
            if (!(ymin <= ymax && xmin <= xmax && std::fabs(area) >= pixel_area)) continue;
            const double inv = 1.0 / area;
            for (std::int64_t y = ymin; y <= ymax; ++y) {
                // the rows this mode writes (count mode gets dummies for them: never touched)
                std::int32_t* id_row = mode == 2 ? nullptr : tri_id.data + y * tri_id.shape[1];
                float* bary_row = mode == 2 ? nullptr : bary.data + y * bary.shape[1] * 3;
                const double fy = static_cast<double>(y);
                for (std::int64_t x = xmin; x <= xmax; ++x) {
                    const double fx = static_cast<double>(x);
                    if constexpr (mode == 0) {  // cover
                        if (id_row[x] >= 0) continue;
                        double l0, l1, l2;
                        barycentric(fx, fy, x0, y0, x1, y1, x2, y2, inv, l0, l1, l2);
                        if (l0 >= -edge_slack && l1 >= -edge_slack && l2 >= -edge_slack) {
                            id_row[x] = static_cast<std::int32_t>(k);
                            bary_row[3 * x] = static_cast<float>(l0);
                            bary_row[3 * x + 1] = static_cast<float>(l1);
                            bary_row[3 * x + 2] = static_cast<float>(l2);
                        }
                    } else if constexpr (mode == 1) {  // ring
                        if (inside.data[y * inside.shape[1] + x]) continue;
                        double u01, u12, u20;
                        const double d01 = closest_on_segment(fx, fy, x0, y0, x1, y1, u01);
                        const double d12 = closest_on_segment(fx, fy, x1, y1, x2, y2, u12);
                        const double d20 = closest_on_segment(fx, fy, x2, y2, x0, y0, u20);
                        double d = d01, b0 = 1.0 - u01, b1 = u01, b2 = 0.0;
                        if (d12 < d) { d = d12; b0 = 0.0; b1 = 1.0 - u12; b2 = u12; }
                        if (d20 < d) { d = d20; b0 = u20; b1 = 0.0; b2 = 1.0 - u20; }
                        float& best = dist2.data[y * dist2.shape[1] + x];
                        if (d <= r2 && d < static_cast<double>(best)) {
                            best = static_cast<float>(d);
                            id_row[x] = static_cast<std::int32_t>(k);
                            bary_row[3 * x] = static_cast<float>(b0);
                            bary_row[3 * x + 1] = static_cast<float>(b1);
                            bary_row[3 * x + 2] = static_cast<float>(b2);
                        }
                    } else {  // count
                        double l0, l1, l2;
                        barycentric(fx, fy, x0, y0, x1, y1, x2, y2, inv, l0, l1, l2);
                        if (l0 > strictly_inside && l1 > strictly_inside && l2 > strictly_inside) count.data[y * count.shape[1] + x] += 1;
                    }
                }
            }
        }
    });
}

bool sweep(const Parallel& par, int mode, const View<double, 3>& tri_px, std::int64_t height, std::int64_t width, double pad,
           double radius, const View<bool, 2>& inside, const View<std::int32_t, 2>& tri_id, const View<float, 3>& bary,
           const View<float, 2>& dist2, const View<std::int32_t, 2>& count, double edge_slack, double pixel_area,
           double strictly_inside) {
    if (mode == 0)
        return sweep_as<0>(par, tri_px, height, width, pad, radius, inside, tri_id, bary, dist2, count, edge_slack, pixel_area,
                           strictly_inside);
    if (mode == 1)
        return sweep_as<1>(par, tri_px, height, width, pad, radius, inside, tri_id, bary, dist2, count, edge_slack, pixel_area,
                           strictly_inside);
    return sweep_as<2>(par, tri_px, height, width, pad, radius, inside, tri_id, bary, dist2, count, edge_slack, pixel_area,
                       strictly_inside);
}

}  // namespace usdmorph
