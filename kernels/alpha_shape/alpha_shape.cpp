// The CGAL-free part of kernels::alpha_shape: the subsample and the choice of triangulation.
#include "kernels/alpha_shape/alpha_shape.hpp"

#include <oneapi/tbb/task_arena.h>

#include <chrono>
#include <cmath>

namespace pf::kernels {
namespace {

// splitmix64 (Steele, Lea & Flood 2014): a fixed, portable generator, unlike std's distributions.
struct SplitMix64 {
    std::uint64_t state;
    std::uint64_t next() {
        std::uint64_t z = (state += 0x9e3779b97f4a7c15ull);
        z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
        z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
        return z ^ (z >> 31);
    }
    double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }  // [0, 1)
};

}  // namespace

std::vector<std::size_t> subsample_indices(std::size_t n, std::size_t count, std::uint64_t seed) {
    std::vector<std::size_t> out;
    if (count >= n) {
        out.resize(n);
        for (std::size_t i = 0; i < n; ++i) out[i] = i;
        return out;
    }
    out.reserve(count);
    SplitMix64 rng{seed};
    // Algorithm S: item i is taken with probability (still needed) / (still left).
    for (std::size_t i = 0; i < n && out.size() < count; ++i)
        if (static_cast<double>(n - i) * rng.uniform() < static_cast<double>(count - out.size())) out.push_back(i);
    return out;
}

AlphaShapeResult alpha_shape(const std::array<std::vector<double>, 3>& points, const AlphaShapeOptions& opt,
                             const Progress& phases) {
    const auto t0 = std::chrono::steady_clock::now();
    const std::size_t n = points[0].size();
    std::vector<std::size_t> finite;
    finite.reserve(n);
    for (std::size_t i = 0; i < n; ++i)
        if (std::isfinite(points[0][i]) && std::isfinite(points[1][i]) && std::isfinite(points[2][i])) finite.push_back(i);
    const std::size_t want = opt.max_points == 0 ? finite.size() : opt.max_points;
    const std::vector<std::size_t> pick = subsample_indices(finite.size(), want, opt.seed);
    std::vector<std::array<double, 3>> used(pick.size());
    for (std::size_t k = 0; k < pick.size(); ++k) {
        const std::size_t i = finite[pick[k]];
        used[k] = {points[0][i], points[1][i], points[2][i]};
    }
    const double subsample_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    phases.report(0.05);
    const bool parallel =
        opt.triangulation == TriangulationMode::Parallel ||
        (opt.triangulation == TriangulationMode::Auto && used.size() >= opt.parallel_min_points &&
         oneapi::tbb::this_task_arena::max_concurrency() >= opt.parallel_min_threads);
    AlphaShapeResult r = parallel ? alpha_shape_parallel(used, opt, phases) : alpha_shape_sequential(used, opt, phases);
    r.points_in = finite.size();
    r.nonfinite = n - finite.size();
    r.points_used = used.size();
    r.subsample_s = subsample_s;
    return r;
}

}  // namespace pf::kernels
