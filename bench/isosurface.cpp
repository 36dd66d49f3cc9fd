// Isosurface: time, triangles, peak memory, topology and surface error of the sheath isosurface.
//
// The built-in wakefield (SyntheticWakefield's defaults: 241 x 401 x 401 float32 cells of 0.1 um)
// at the electron sheath's iso-value -1e6 C/m^3. Each case runs in its own process so "peak MB"
// is its own maximum resident memory (the 155 MB field included): our Isosurface kernel, both
// methods (marching cubes, the node's default, and marching tetrahedra), normals on (the node's
// default) and off, at stride 1, 2 and 4, best of 3 calls in the default TBB arena. The error of
// stride 2 and 4 is their distance to the same method's stride-1 surface
// (bench/surface_distance.cpp: every vertex and triangle centroid to the nearest point of the
// other surface, both ways; mean and max = Hausdorff), in m and in cells (0.1 um). Boundary and
// non-manifold edges (used once, used more than twice) of each stride-1 surface.
// In the same run: VTK's vtkFlyingEdges3D and scikit-image's marching_cubes on the same array
// (bench/iso_reference.py with /usr/bin/python3, Debian's python3-vtk9 and python3-skimage; the
// array goes through a temporary .npy file). The machine may be shared: the stride-1 cases and
// the flying-edges reference each run in 3 processes interleaved over the run, best kept.
// Run: build/bench/bench_isosurface
#include <sys/resource.h>
#include <unistd.h>

#include <oneapi/tbb/task_arena.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <utility>
#include <vector>

#include "bench/bench_process.hpp"
#include "bench/surface_distance.hpp"
#include "kernels/isosurface/marching_cubes.hpp"
#include "kernels/synthetic/synthetic_wakefield.hpp"

namespace {

using pf::bench::json_number;
using pf::bench::peak_mb;
using pf::bench::run_capture;
using pf::bench::self_path;

using namespace pf;

constexpr double kIso = -1e6;     // C/m^3
constexpr double kCell = 1e-7;    // m
constexpr int kRounds = 3;

ScalarField3D wake() { return kernels::wakefield_rho(kernels::WakefieldParams{}, Precision::Float32); }

const char* method_name(kernels::IsosurfaceMethod m) {
    return m == kernels::IsosurfaceMethod::Cubes ? "cubes" : "tetrahedra";
}

TriangleMesh surface(const ScalarField3D& f, kernels::IsosurfaceMethod method, std::size_t stride, bool normals,
                     double* seconds = nullptr) {
    kernels::IsosurfaceOptions opt;
    opt.method = method;
    opt.iso = kIso;
    opt.stride = stride;
    opt.normals = normals;
    kernels::IsosurfaceStats stats;
    double best = INFINITY;
    TriangleMesh m;
    for (int rep = 0; rep < (seconds ? 3 : 1); ++rep) {
        m = TriangleMesh{};
        const auto t0 = std::chrono::steady_clock::now();
        m = kernels::isosurface(f, opt, {}, stats);
        best = std::min(best, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    }
    if (seconds) *seconds = best;
    return m;
}

// Edges used once and edges used more than twice.
std::pair<std::size_t, std::size_t> open_and_nonmanifold_edges(const TriangleMesh& m) {
    std::vector<std::uint64_t> e;
    e.reserve(3 * m.triangles.size());
    for (const auto& t : m.triangles)
        for (std::size_t s = 0; s < 3; ++s) {
            const std::uint64_t a = t[s], b = t[(s + 1) % 3];
            e.push_back(std::min(a, b) << 32 | std::max(a, b));
        }
    std::sort(e.begin(), e.end());
    std::size_t once = 0, more = 0;
    for (std::size_t i = 0; i < e.size();) {
        std::size_t j = i;
        while (j < e.size() && e[j] == e[i]) ++j;
        once += j - i == 1, more += j - i > 2;
        i = j;
    }
    return {once, more};
}

// One case in this process: prints "seconds triangles vertices peak_mb".
int run_case(kernels::IsosurfaceMethod method, std::size_t stride, bool normals) {
    const ScalarField3D f = wake();
    double s = 0;
    const TriangleMesh m = surface(f, method, stride, normals, &s);
    std::printf("%.5f %zu %zu %.1f\n", s, m.triangles.size(), m.vertices.size(), peak_mb());
    return 0;
}

std::string json_string(const std::string& text, const std::string& key) {
    const auto at = text.find("\"" + key + "\": \"");
    if (at == std::string::npos) return "?";
    const auto from = at + key.size() + 5;
    return text.substr(from, text.find('"', from) - from);
}

// A C-order float32 .npy of the field (numpy's format 1.0 header).
void write_npy(const std::filesystem::path& path, const ScalarField3D& f) {
    const Dims3 d = f.grid().dims;
    std::string header = "{'descr': '<f4', 'fortran_order': False, 'shape': (" + std::to_string(d[0]) + ", " +
                         std::to_string(d[1]) + ", " + std::to_string(d[2]) + "), }";
    while ((10 + header.size() + 1) % 64 != 0) header += ' ';
    header += '\n';
    std::ofstream out(path, std::ios::binary);
    out.write("\x93NUMPY\x01\x00", 8);
    const auto len = static_cast<std::uint16_t>(header.size());
    const char le[2] = {static_cast<char>(len & 0xff), static_cast<char>(len >> 8)};
    out.write(le, 2);
    out.write(header.data(), static_cast<std::streamsize>(header.size()));
    const auto& v = std::get<SampleArray<float>>(f.samples());
    out.write(reinterpret_cast<const char*>(v.data()), static_cast<std::streamsize>(v.size() * sizeof(float)));
}

}  // namespace

int main(int argc, char** argv) {
    if (argc == 5 && std::strcmp(argv[1], "--case") == 0)
        return run_case(std::strcmp(argv[4], "cubes") == 0 ? kernels::IsosurfaceMethod::Cubes
                                                           : kernels::IsosurfaceMethod::Tetrahedra,
                        std::stoul(argv[2]), std::strcmp(argv[3], "normals") == 0);
    std::printf("threads: %d; field: built-in wakefield 241 x 401 x 401 float32, iso %.0e C/m^3\n\n",
                oneapi::tbb::this_task_arena::max_concurrency(), kIso);

    const ScalarField3D f = wake();
    const std::filesystem::path npy = std::filesystem::temp_directory_path() / ("pf_bench_iso_" + std::to_string(getpid()) + ".npy");
    write_npy(npy, f);
    const std::string script = std::string(PLASMAFLOW_BENCH_DIR) + "/iso_reference.py";
    char args[256];
    std::snprintf(args, sizeof args, " %.17g %.17g 2>&1", kIso, kCell);
    // The machine is shared: the flying-edges reference and our stride-1 cases are each run in
    // kRounds processes spread over the run, and the best is kept.
    std::string fe;
    for (int round = 0; round < kRounds; ++round) {
        const std::string r = run_capture("/usr/bin/python3 " + script + " vtk " + npy.string() + args);
        if (fe.empty() || json_number(r, "seconds") < json_number(fe, "seconds")) fe = r;
    }
    const std::string sk = run_capture("/usr/bin/python3 " + script + " skimage " + npy.string() + args);
    const double fe_s = json_number(fe, "seconds");
    if (!std::isfinite(fe_s)) std::fprintf(stderr, "VTK reference failed: %s\n", fe.c_str());
    if (!std::isfinite(json_number(sk, "seconds"))) std::fprintf(stderr, "skimage reference failed: %s\n", sk.c_str());

    using kernels::IsosurfaceMethod;
    const std::array<IsosurfaceMethod, 2> methods{IsosurfaceMethod::Cubes, IsosurfaceMethod::Tetrahedra};
    std::array<TriangleMesh, 2> full{surface(f, methods[0], 1, false), surface(f, methods[1], 1, false)};
    std::array<std::pair<std::size_t, std::size_t>, 2> topo{open_and_nonmanifold_edges(full[0]),
                                                             open_and_nonmanifold_edges(full[1])};
    struct Row {
        std::size_t method;
        std::size_t stride;
        bool normals;
        double s;
        std::size_t tris, verts;
        double peak;
        std::string dist;
    };
    std::vector<Row> rows;
    std::array<double, 2> best_full{NAN, NAN};
    for (std::size_t mi = 0; mi < 2; ++mi)
        for (const std::size_t stride : {1, 2, 4})
            for (const bool normals : {true, false}) {
                double s = INFINITY, peak = NAN;
                std::size_t tris = 0, verts = 0;
                bool ok = true;
                for (int round = 0; round < (stride == 1 ? kRounds : 1) && ok; ++round) {
                    const std::string out =
                        run_capture(self_path("bench_isosurface") + " --case " + std::to_string(stride) +
                                    (normals ? " normals " : " plain ") + method_name(methods[mi]) + " 2>&1");
                    double t = NAN;
                    ok = std::sscanf(out.c_str(), "%lf %zu %zu %lf", &t, &tris, &verts, &peak) == 4;
                    if (!ok)
                        std::printf("| Isosurface (%s) | %zu | %s | failed: %s |\n", method_name(methods[mi]), stride,
                                    normals ? "yes" : "no", out.c_str());
                    s = std::min(s, t);
                    if (stride == 1 && normals && round + 1 < kRounds)  // interleave with the reference
                        if (const std::string r = run_capture("/usr/bin/python3 " + script + " vtk " + npy.string() + args);
                            json_number(r, "seconds") < json_number(fe, "seconds"))
                            fe = r;
                }
                if (!ok) continue;
                if (stride == 1 && normals) best_full[mi] = s;
                std::string dist = "| 0 | 0 | 0 | 0 |";
                if (stride > 1) {
                    const bench::SurfaceDistance d =
                        bench::surface_distance(surface(f, methods[mi], stride, false), full[mi]);
                    char buf[160];
                    std::snprintf(buf, sizeof buf, "| %.3e | %.3e | %.3f | %.3f |", d.mean, d.max, d.mean / kCell,
                                  d.max / kCell);
                    dist = buf;
                }
                rows.push_back({mi, stride, normals, s, tris, verts, peak, dist});
                std::fflush(stdout);
            }
    std::filesystem::remove(npy);
    const double fe_best = json_number(fe, "seconds");
    std::printf("| method | stride | normals | time (s) | triangles | vertices | peak MB | vs flying edges | mean dist (m) | max dist (m) | mean dist (cells) | max dist (cells) |\n");
    std::printf("|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    for (const Row& r : rows)
        std::printf("| Isosurface (marching %s) | %zu | %s | %.4f | %zu | %zu | %.0f | %.2fx %s\n",
                    r.method == 0 ? "cubes" : "tetrahedra", r.stride, r.normals ? "yes" : "no", r.s, r.tris, r.verts,
                    r.peak, fe_best / r.s, r.dist.c_str());
    const auto ref_row = [&](const char* name, const std::string& j) {
        if (!std::isfinite(json_number(j, "seconds"))) {
            std::printf("| %s | 1 | yes | not available (see stderr) | - | - | - | - | - | - | - | - |\n", name);
            return;
        }
        std::printf("| %s (%s) | 1 | yes | %.4f | %.0f | %.0f | %.0f | %.2fx | - | - | - | - |\n", name,
                    json_string(j, "backend").c_str(), json_number(j, "seconds"), json_number(j, "triangles"),
                    json_number(j, "vertices"), json_number(j, "peak_mb"), fe_best / json_number(j, "seconds"));
    };
    ref_row("VTK vtkFlyingEdges3D", fe);
    ref_row("scikit-image marching_cubes", sk);

    const double fe_tris = json_number(fe, "triangles");
    auto met = [](bool ok) { return ok ? "met" : "NOT met"; };
    std::printf("\nTargets (same run, this machine; marching cubes, stride 1)\n| figure | plasmaflow | reference | ratio | target | |\n|---|---|---|---|---|---|\n");
    const double tri_ratio = double(full[0].triangles.size()) / fe_tris;
    std::printf("| triangles | %zu | vtkFlyingEdges3D %.0f | %.4f | within 5%% | %s |\n", full[0].triangles.size(), fe_tris,
                tri_ratio, met(std::abs(tri_ratio - 1) <= 0.05));
    std::printf("| boundary edges (used once) | %zu | - | - | 0 | %s |\n", topo[0].first, met(topo[0].first == 0));
    std::printf("| non-manifold edges (used > 2 times) | %zu | - | - | 0 | %s |\n", topo[0].second, met(topo[0].second == 0));
    std::printf("| time, normals, %d threads | %.3f s | vtkFlyingEdges3D %.3f s | %.2fx | >= 1.5x | %s |\n",
                oneapi::tbb::this_task_arena::max_concurrency(), best_full[0], fe_best, fe_best / best_full[0],
                met(fe_best / best_full[0] >= 1.5));
    std::printf("\nMarching tetrahedra, stride 1: %zu triangles (%.2fx flying edges'), %zu boundary and %zu non-manifold edges, %.2fx flying edges' time with normals\n",
                full[1].triangles.size(), double(full[1].triangles.size()) / fe_tris, topo[1].first, topo[1].second,
                fe_best / best_full[1]);
    return 0;
}
