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

// A strided view of an n-dimensional array (numpy's data pointer, shape and byte strides).
template <typename T, int N>
struct View {
    char* data = nullptr;
    std::int64_t shape[N] = {};
    std::int64_t stride[N] = {};  // bytes

    template <typename... I>
    inline T& operator()(I... idx) const {
        static_assert(sizeof...(I) == N, "one index per dimension");
        const std::int64_t ix[N] = {static_cast<std::int64_t>(idx)...};
        std::int64_t off = 0;
        for (int d = 0; d < N; ++d) off += ix[d] * stride[d];
        return *reinterpret_cast<T*>(data + off);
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

// Runs body(i) for i in [0, n) on up to `threads` threads (the calling one among them), items
// handed out one at a time in increasing order; `interrupted()` is asked on the calling thread
// between items, at most every few milliseconds, and stops the loop when it says so (the
// caller then raises what it found). Each item's work must not depend on another's.
struct Parallel {
    int threads = 1;
    std::function<bool()> interrupted;  // may be empty

    template <typename Body>
    bool for_each(std::int64_t n, Body&& body) const {  // false: interrupted
        std::atomic<std::int64_t> next{0};
        std::atomic<bool> stop{false};
        auto work = [&](bool caller) {
            auto last = std::chrono::steady_clock::now();
            for (;;) {
                if (stop.load(std::memory_order_relaxed)) return;
                const std::int64_t i = next.fetch_add(1, std::memory_order_relaxed);
                if (i >= n) return;
                body(i);
                if (caller && interrupted) {
                    auto now = std::chrono::steady_clock::now();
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
        const int helpers = static_cast<int>(std::min<std::int64_t>(std::max(threads, 1), std::max<std::int64_t>(n, 1))) - 1;
        std::vector<std::thread> pool;
        pool.reserve(helpers);
        for (int t = 0; t < helpers; ++t) pool.emplace_back(work, false);
        work(true);
        for (auto& t : pool) t.join();
        return !stop.load();
    }
};

}  // namespace usdmorph
