// AlphaShape: time, peak memory and accuracy of the alpha-shape surface of particles.
//
// Points: the built-in wakefield's electrons (kernels::wakefield_electrons with SyntheticWakefield's
// defaults: half in the injected Gaussian bunch, half in the 0.3 um sheath shell around the
// bubble), 100k and 1M of them; alpha 2.5e-13 m^2 (a 0.5 um probe, graphs/alphashape.json).
// Each case runs in its own process so that "peak MB" is its own maximum resident memory
// (points included). Cases: the node's single-alpha path (Delaunay, exact cell test, indexed mesh
// extraction) with a sequential and a Parallel_tag triangulation; the same through CGAL's
// Fixed_alpha_shape_3; mode optimal (Alpha_shape_3 for the value, then the exact path); and the
// reference in the same run: CGAL's general Alpha_shape_3 used the textbook way (double alphas,
// REGULARIZED, REGULAR facets collected with get_alpha_shape_facets; no indexed mesh built) plus
// its find_optimal_alpha(1). Then max_points 10k / 100k / all (auto triangulation): time and the
// surface's distance to the full one (bench/surface_distance.cpp: every vertex and triangle
// centroid to the nearest point of the other surface, both ways; mean and max = Hausdorff).
// Run: build/bench/bench_alpha_shape [--quick]   (--quick: 100k only)
#include <sys/resource.h>
#include <unistd.h>

#include <oneapi/tbb/task_arena.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "bench/alpha_reference.hpp"
#include "bench/bench_process.hpp"
#include "bench/surface_distance.hpp"
#include "kernels/alpha_shape/alpha_shape.hpp"
#include "kernels/synthetic/synthetic_wakefield.hpp"

namespace {

using pf::bench::json_number;
using pf::bench::peak_mb;
using pf::bench::run_capture;
using pf::bench::self_path;

using namespace pf;

constexpr double kAlpha = 2.5e-13;  // m^2

std::array<std::vector<double>, 3> electrons(std::size_t n) {
    return kernels::wakefield_electrons(kernels::WakefieldParams{}, n).position;
}

std::vector<std::array<double, 3>> rows(const std::array<std::vector<double>, 3>& p) {
    std::vector<std::array<double, 3>> out(p[0].size());
    for (std::size_t i = 0; i < out.size(); ++i) out[i] = {p[0][i], p[1][i], p[2][i]};
    return out;
}

kernels::AlphaShapeOptions options(const std::string& kind, std::size_t max_points) {
    kernels::AlphaShapeOptions o;
    o.alphas = {kAlpha};
    o.max_points = max_points;
    o.triangulation = kind == "direct-seq" || kind == "fixed-seq" ? kernels::TriangulationMode::Sequential
                      : kind == "direct-par"                     ? kernels::TriangulationMode::Parallel
                                                                 : kernels::TriangulationMode::Auto;
    if (kind == "fixed-seq") o.method = kernels::AlphaMethod::Fixed;
    if (kind == "optimal") {
        o.alphas.clear();
        o.optimal = true;
        o.triangulation = kernels::TriangulationMode::Sequential;
    }
    return o;
}

// One case in this process; prints "triangulation alpha extract total peak_mb triangles components alpha".
int run_case(std::size_t n, const std::string& kind, std::size_t max_points) {
    const auto points = electrons(n);
    if (kind == "reference") {
        const auto r = bench::reference_alpha_shape(rows(points), kAlpha, true);
        std::printf("%.4f %.4f %.4f %.4f %.1f %zu %zu %.4f\n", r.delaunay_s, r.alpha_s, r.extract_s,
                    r.delaunay_s + r.alpha_s + r.extract_s, peak_mb(), r.facets, r.components, r.optimal_s);
        return 0;
    }
    const auto t0 = std::chrono::steady_clock::now();
    const kernels::AlphaShapeResult r = kernels::alpha_shape(points, options(kind, max_points), {});
    const double total = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const auto& level = r.levels.at(0);
    std::printf("%.4f %.4f %.4f %.4f %.1f %zu %zu %.4e\n", r.triangulation_s, r.optimal_s + r.classification_s, r.extraction_s, total,
                peak_mb(), level.mesh.triangles.size(), level.components, level.alpha);
    return 0;
}

struct Row {
    double tri = NAN, alpha = NAN, extract = NAN, total = NAN, peak = NAN, extra = NAN;
    std::size_t triangles = 0, components = 0;
    bool ok = false;
};

Row child(std::size_t n, const char* kind, std::size_t max_points) {
    const std::string out = run_capture(self_path("bench_alpha_shape") + " --case " + std::to_string(n) + " " + kind + " " +
                                        std::to_string(max_points) + " 2>&1");
    Row r;
    r.ok = std::sscanf(out.c_str(), "%lf %lf %lf %lf %lf %zu %zu %lf", &r.tri, &r.alpha, &r.extract, &r.total, &r.peak,
                       &r.triangles, &r.components, &r.extra) == 8;
    if (!r.ok) std::fprintf(stderr, "case %zu %s failed: %s\n", n, kind, out.c_str());
    return r;
}

}  // namespace

int main(int argc, char** argv) {
    if (argc == 5 && std::strcmp(argv[1], "--case") == 0)
        return run_case(std::stoul(argv[2]), argv[3], std::stoul(argv[4]));
    const bool quick = argc > 1 && std::strcmp(argv[1], "--quick") == 0;
    std::vector<std::size_t> sizes{100000};
    if (!quick) sizes.push_back(1000000);
    std::printf("threads: %d; points: wakefield electrons (bunch + sheath); alpha %.2e m^2 unless optimal\n\n",
                oneapi::tbb::this_task_arena::max_concurrency(), kAlpha);
    std::printf("| points | case | triangulation (s) | alpha shape (s) | extraction (s) | total (s) | peak MB | triangles | components | vs reference |\n");
    std::printf("|---|---|---|---|---|---|---|---|---|---|\n");
    struct Target {
        std::size_t n;
        double ours, ref;
    };
    std::vector<Target> targets;
    for (const std::size_t n : sizes) {
        const Row ref = child(n, "reference", 0);
        const auto row = [&](const char* label, const Row& r) {
            std::printf("| %zu | %s | %.3f | %.3f | %.3f | %.3f | %.0f | %zu | %zu | %.2fx |\n", n, label, r.tri, r.alpha,
                        r.extract, r.total, r.peak, r.triangles, r.components, ref.total / r.total);
            std::fflush(stdout);
        };
        const Row seq = child(n, "direct-seq", 0), par = child(n, "direct-par", 0), fixed = child(n, "fixed-seq", 0),
                  opt = child(n, "optimal", 0);
        row("AlphaShape value (exact cell test), sequential Delaunay", seq);
        row("AlphaShape value (exact cell test), Parallel_tag Delaunay", par);
        row("same through CGAL Fixed_alpha_shape_3, sequential", fixed);
        char label[160];
        std::snprintf(label, sizeof label, "mode optimal (alpha %.3e m^2), sequential", opt.extra);
        row(label, opt);
        row("reference: CGAL Alpha_shape_3 textbook (facet handles only)", ref);
        std::printf("| %zu | reference + find_optimal_alpha(1) | - | - | - | %.3f | - | - | - | - |\n", n, ref.total + ref.extra);
        targets.push_back({n, std::min(seq.total, par.total), ref.total});
    }

    std::printf("\nmax_points subsample (auto triangulation, seed 1): time and distance to the full surface\n");
    std::printf("| points | max_points | total (s) | peak MB | triangles | mean dist (m) | max dist (m) | max dist / alpha^0.5 |\n");
    std::printf("|---|---|---|---|---|---|---|---|\n");
    for (const std::size_t n : sizes) {
        const auto points = electrons(n);
        const auto full = kernels::alpha_shape(points, options("auto", 0), {});
        for (const std::size_t m : {std::size_t{10000}, std::size_t{100000}, n}) {
            if (m > n || (m == n && m == 100000)) continue;
            const Row r = child(n, "auto", m == n ? 0 : m);
            const auto sub = kernels::alpha_shape(points, options("auto", m == n ? 0 : m), {});
            const bench::SurfaceDistance d = bench::surface_distance(sub.levels.at(0).mesh, full.levels.at(0).mesh);
            std::printf("| %zu | %zu | %.3f | %.0f | %zu | %.3e | %.3e | %.2f |\n", n, m, r.total, r.peak, r.triangles, d.mean,
                        d.max, d.max / std::sqrt(kAlpha));
            std::fflush(stdout);
        }
    }

    std::printf("\nTargets (same run, this machine)\n| figure | plasmaflow | reference | ratio | target |\n|---|---|---|---|---|\n");
    for (const auto& t : targets)
        std::printf("| single-alpha surface of %zu points (best of seq/parallel) | %.3f s | CGAL Alpha_shape_3 %.3f s | %.2fx | >= 3x |\n",
                    t.n, t.ours, t.ref, t.ref / t.ours);
    return 0;
}
