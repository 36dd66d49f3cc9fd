// CPU ray caster (render_raycast) on the full built-in wakefield (241 x 401 x 401 float32 rho)
// with VolumeRender's default view angles and transfer function (camera fitted to the whole box,
// i.e. fit = box), at 512^2 and 1024^2 for 64..512 slices
// (f16 texture, VolumeRender's default) and the three texture precisions at 256 slices. Each time is one
// whole call (classification of the field to the texture precision, the min/max block grid, the
// rays), best of 2. Error columns: RMSE and max over all pixels and channels, in 8-bit levels,
// against a 2048-slice f32 render of the same size (the reference, measured in the same run); the
// ratio column is the time against the 64-slice row of the same size.
// Run: build/bench/bench_raycast [--quick]   (--quick: 512^2 only)
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>
#include <memory>
#include <vector>

#include "kernels/synthetic/synthetic_wakefield.hpp"
#include "kernels/volume/volume_defaults.hpp"
#include "render/scene.hpp"

namespace {

using namespace pf;

double seconds_of(const std::function<void()>& f, int repeats) {
    double best = 1e300;
    for (int r = 0; r < repeats; ++r) {
        const auto t0 = std::chrono::steady_clock::now();
        f();
        best = std::min(best, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    }
    return best;
}

void errors(const Image& a, const Image& ref, double& rmse, int& max) {
    double s = 0;
    max = 0;
    std::size_t n = 0;
    for (std::size_t i = 0; i < a.rgba.size(); ++i) {
        if (i % 4 == 3) continue;
        const int d = std::abs(int(a.rgba[i]) - int(ref.rgba[i]));
        s += double(d) * d;
        max = std::max(max, d);
        ++n;
    }
    rmse = std::sqrt(s / double(n));
}

}  // namespace

int main(int argc, char** argv) {
    const bool quick = argc > 1 && std::strcmp(argv[1], "--quick") == 0;
    std::printf("generating the wakefield (241 x 401 x 401 float32)...\n");
    auto field = std::make_shared<const ScalarField3D>(kernels::wakefield_rho(kernels::WakefieldParams{}, Precision::Float32));
    render::DataSummary summary;
    const double t_summary = seconds_of([&] { summary = kernels::summarize_for_rendering(*field); }, 1);
    render::TransferSpec spec = render::choose_transfer(summary);
    Vec3 lo, hi;
    render::field_box(field->grid(), lo, hi);
    const double diag = std::sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) + (hi[2] - lo[2]) * (hi[2] - lo[2]));
    spec.opacity_scale = 0.6, spec.opacity_exponent = 2.0, spec.opacity_reference_length_m = diag / 30.0;  // VolumeRender's defaults
    std::printf("defaults from the data: %.3f s (%s)\n\n", t_summary, spec.reason.c_str());
    std::printf("%-9s %-7s %-9s %9s %7s %10s %8s\n", "size", "slices", "texture", "time [s]", "ratio", "RMSE [8b]", "max [8b]");
    const char* names[] = {"u8", "f16", "f32"};
    for (std::size_t size : {std::size_t{512}, std::size_t{1024}}) {
        if (quick && size > 512) break;
        render::VolumeScene scene;
        scene.field = field;
        scene.transfer = render::build_transfer_function(spec);
        scene.width = scene.height = size;
        scene.camera = render::orbit_camera(lo, hi, {-110.0, 15.0, 0.0, render::UpAxis::Z}, 1.0);
        scene.precision = render::TexturePrecision::F32;
        scene.slices = 2048;
        Image ref;
        const double t_ref = seconds_of([&] { ref = render::render_raycast(scene); }, 1);
        double base = 0;
        auto row = [&](int slices, render::TexturePrecision p) {
            scene.slices = slices;
            scene.precision = p;
            Image img;
            const double t = seconds_of([&] { img = render::render_raycast(scene); }, 2);
            if (slices == 64 && p == render::TexturePrecision::F16) base = t;
            double rmse = 0;
            int mx = 0;
            errors(img, ref, rmse, mx);
            std::printf("%4zux%-4zu %-7d %-9s %9.3f %7.2f %10.2f %8d\n", size, size, slices, names[int(p)], t, t / base, rmse, mx);
        };
        for (int s : {64, 128, 256, 512}) row(s, render::TexturePrecision::F16);
        row(256, render::TexturePrecision::U8);
        row(256, render::TexturePrecision::F32);
        std::printf("%4zux%-4zu %-7d %-9s %9.3f %7.2f %10s %8s   (reference)\n", size, size, 2048, "f32", t_ref, t_ref / base, "0", "0");
    }
    return 0;
}
