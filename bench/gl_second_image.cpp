// What the GL render thread's kept texture buys: the first image of the full 241 x 401 x 401
// default wakefield, then a second image of the same field with another camera (+15 deg azimuth),
// with the texture kept and, as the reference measured in the same run, with the kept textures
// dropped first (what every image cost before the render thread kept them: classification and
// upload again). The VolumeRender node's defaults: 512 x 512, 128 slices, f16 texture; u8 too.
//
// Each case runs in a new process (the first image includes starting the render thread and
// creating its context), timed from the field in memory to the image in memory.
//
// Run: build/bench/bench_gl_second_image [--rounds N]   (median of N rounds, default 3)
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "bench/bench_process.hpp"
#include "kernels/synthetic/synthetic_wakefield.hpp"
#include "kernels/volume/volume_defaults.hpp"
#include "render/gl/gl_renderer.hpp"
#include "render/scene.hpp"
#include "render/transfer_function_defaults.hpp"

namespace {

using namespace pf;
using render::TexturePrecision;
using Clock = std::chrono::steady_clock;

double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// One process: the first image, the second with the texture kept, the third with it dropped.
// Prints one JSON line.
int run_case(TexturePrecision precision) {
    const kernels::WakefieldParams params;
    auto field = std::make_shared<const ScalarField3D>(kernels::wakefield_rho(params, Precision::Float32));
    render::TransferSpec spec = render::choose_transfer(kernels::summarize_for_rendering(*field));
    Vec3 lo{}, hi{};
    render::field_box(field->grid(), lo, hi);
    const double diagonal = std::sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) +
                                      (hi[2] - lo[2]) * (hi[2] - lo[2]));
    spec.opacity_reference_length_m = diagonal / 30.0;  // the node's defaults
    spec.opacity_scale = 0.6;
    spec.opacity_exponent = 2.0;
    render::VolumeScene scene;
    scene.field = field;
    scene.transfer = render::build_transfer_function(spec);
    Vec3 fit_lo = lo, fit_hi = hi;
    kernels::visible_region(*field, scene.transfer, 0.02, fit_lo, fit_hi);
    scene.width = scene.height = 512;
    scene.slices = 128;
    scene.precision = precision;
    auto camera = [&](double azimuth) {
        return render::orbit_camera(fit_lo, fit_hi, render::OrbitView{azimuth, 15.0, 0.0}, 1.0);
    };
    scene.camera = camera(-110.0);

    render::SlicingReport first, kept, dropped;
    auto t0 = Clock::now();
    render::render_slicing(scene, &first);
    const double first_s = since(t0);
    scene.camera = camera(-95.0);
    t0 = Clock::now();
    render::render_slicing(scene, &kept);
    const double kept_s = since(t0);
    scene.camera = camera(-80.0);
    render::drop_kept_textures();
    t0 = Clock::now();
    render::render_slicing(scene, &dropped);
    const double dropped_s = since(t0);
    std::printf("{\"first_s\": %.4f, \"first_context_s\": %.4f, \"first_upload_s\": %.4f, \"kept_s\": %.4f, "
                "\"kept_upload_s\": %.4f, \"kept_uploaded\": %d, \"dropped_s\": %.4f, \"dropped_upload_s\": %.4f}\n",
                first_s, first.context_s, first.upload_s, kept_s, kept.upload_s, kept.uploaded ? 1 : 0, dropped_s,
                dropped.upload_s);
    std::printf("GL: %s\n", first.context.c_str());
    return 0;
}

double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v.empty() ? NAN : v[v.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
    int rounds = 3;
    for (int i = 1; i < argc; ++i) {
        if (!std::strcmp(argv[i], "--case") && i + 1 < argc) {
            const std::string p = argv[++i];
            return run_case(p == "u8" ? TexturePrecision::U8 : p == "f32" ? TexturePrecision::F32 : TexturePrecision::F16);
        }
        if (!std::strcmp(argv[i], "--rounds") && i + 1 < argc) rounds = std::max(1, std::atoi(argv[++i]));
        else {
            std::fprintf(stderr, "usage: %s [--rounds N]\n", argv[0]);
            return 2;
        }
    }
    if (auto why = render::gl_unavailable_reason()) {
        std::fprintf(stderr, "%s\n", why->c_str());
        return 1;
    }
    const std::string self = bench::self_path(argv[0]);
    std::printf("full wakefield 241 x 401 x 401 float32, 512 x 512, 128 slices; median of %d processes per row\n\n", rounds);
    std::printf("| texture | first image (s) | of which context (s) | of which classify+upload (s) | second image, texture kept (s) "
                "| second image, texture dropped (s) = reference | kept / dropped |\n|---|---|---|---|---|---|---|\n");
    for (const char* p : {"f16", "u8"}) {
        std::vector<double> first, context, upload, kept, dropped;
        std::string gl;
        for (int r = 0; r < rounds; ++r) {
            const std::string out = bench::run_capture(self + " --case " + p);
            const double f = bench::json_number(out, "first_s");
            if (std::isnan(f)) {
                std::fprintf(stderr, "case %s failed: %s\n", p, out.c_str());
                return 1;
            }
            if (bench::json_number(out, "kept_uploaded") != 0.0) {
                std::fprintf(stderr, "case %s: the second image uploaded the texture again\n", p);
                return 1;
            }
            first.push_back(f);
            context.push_back(bench::json_number(out, "first_context_s"));
            upload.push_back(bench::json_number(out, "first_upload_s"));
            kept.push_back(bench::json_number(out, "kept_s"));
            dropped.push_back(bench::json_number(out, "dropped_s"));
            if (const auto at = out.find("GL: "); at != std::string::npos) gl = out.substr(at, out.find('\n', at) - at);
        }
        std::printf("| %s | %.3f | %.3f | %.3f | %.3f | %.3f | %.2f |\n", p, median(first), median(context), median(upload),
                    median(kept), median(dropped), median(kept) / median(dropped));
        if (!gl.empty() && std::strcmp(p, "u8") == 0) std::printf("\n%s\n", gl.c_str());
    }
    return 0;
}
