// usdmorph's compiled kernels: what every subject shares (array views, the parallel loop).
//
// The loops are plain C++17 with no Python in them: module.cpp binds them, checks every array
// a face hands in (dtype, rank, writability) and releases the GIL around them. Arithmetic is
// written to give the same bits as the numba kernels it replaced (issue 24): the same
// operations in the same order and types (a float32 - float32 stays float32, as numpy's scalar
// rules had it), no contraction into FMAs (-ffp-contract=off), Python's floor division and
// modulo where the index can be negative.
#pragma once

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <limits>
#include <stdexcept>
#include <thread>
#include <vector>

namespace usdmorph {

// A view of a C-contiguous n-dimensional array (numpy's data pointer and shape): the faces hand
// the kernels contiguous arrays, so an index is plain arithmetic the compiler can hoist.
template <typename T, int N>
struct View {
    T* data = nullptr;
    std::int64_t shape[N] = {};

    template <typename... I>
    inline T& operator()(I... idx) const {
        static_assert(sizeof...(I) == N, "one index per dimension");
        const std::int64_t ix[N] = {static_cast<std::int64_t>(idx)...};
        std::int64_t off = ix[0];
        for (int d = 1; d < N; ++d) off = off * shape[d] + ix[d];
        return data[off];
    }
    inline std::int64_t size(int d) const { return shape[d]; }
};

// Python's floor division and modulo for a positive divisor (numba kept Python's semantics).
inline std::int64_t py_mod(std::int64_t a, std::int64_t n) {
    std::int64_t r = a % n;
    return r < 0 ? r + n : r;
}

// Python's max/min of two numbers: the first argument unless the second is strictly greater
// (smaller), as the builtins numba compiled.
template <typename A, typename B>
inline auto py_max(A a, B b) -> decltype(a + b) { return (b > a) ? b : a; }
template <typename A, typename B>
inline auto py_min(A a, B b) -> decltype(a + b) { return (b < a) ? b : a; }

// int(x) of a float: truncation toward zero, as numba's fptosi.
inline std::int64_t to_int(double x) { return static_cast<std::int64_t>(x); }

// Runs body(i) for i in [0, n) on up to `threads` threads (the calling one among them), the
// items handed out in increasing order in chunks (a few per thread and round, so that a loop of
// many small items does not contend on the counter); `interrupted()` is asked on the calling
// thread between chunks, at most every 20 ms, and stops the loop when it says so (the caller
// then raises what it found). Each item's work must not depend on another's.
struct Parallel {
    int threads = 1;
    std::function<bool()> interrupted;  // may be empty

    template <typename Body>
    bool for_each(std::int64_t n, Body&& body) const {  // false: interrupted
        if (n <= 0) return true;
        const int workers = static_cast<int>(std::min<std::int64_t>(std::max(threads, 1), n));
        // chunks of about 1/16 of a worker's share, at most 64 items: work stays balanced
        const std::int64_t chunk = std::max<std::int64_t>(1, std::min<std::int64_t>(64, n / (16 * workers)));
        std::atomic<std::int64_t> next{0};
        std::atomic<bool> stop{false};
        auto work = [&](bool caller) {
            auto last = std::chrono::steady_clock::now();
            for (;;) {
                if (stop.load(std::memory_order_relaxed)) return;
                const std::int64_t first = next.fetch_add(chunk, std::memory_order_relaxed);
                if (first >= n) return;
                const std::int64_t end = std::min(first + chunk, n);
                for (std::int64_t i = first; i < end; ++i) body(i);
                if (caller && interrupted) {
                    const auto now = std::chrono::steady_clock::now();
                    if (now - last > std::chrono::milliseconds(20)) {
                        last = now;
                        if (interrupted()) {
                            stop.store(true);
                            return;
                        }
                    }
                }
            }
        };
        std::vector<std::thread> pool;
        pool.reserve(workers - 1);
        for (int t = 1; t < workers; ++t) pool.emplace_back(work, false);
        work(true);
        for (auto& t : pool) t.join();
        return !stop.load();
    }
};

}  // namespace usdmorph
