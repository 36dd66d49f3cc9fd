// Volume rendering of the full 241 x 401 x 401 default wakefield: the speed/accuracy trade of the
// GL slicing renderer (slices x texture precision x image size) and the CPU ray caster, against a
// 2048-slice float32 slicing reference rendered in the same run; then, side by side at 800 x 800,
// ParaView's volume rendering (pvbatch under xvfb-run, bench/paraview_volume.py) and VTK's
// vtkFixedPointVolumeRayCastMapper (bench/vtk_volume.py) of the same array, camera and transfer
// function.
//
// "cold" = from the field in memory to the first image in memory: classification, texture upload,
// draw, readback (the render thread and its context are started once per process, before the
// table; bench_gl_second_image times that start) (the ray caster: classification + min/max grid + rays).
// "orbit" = the next frame after a 15 deg azimuth rotation, texture kept (by the render thread;
// "cold" rows drop the kept textures first).
// Errors: RMS and max over RGB in 8-bit units against the reference of the same size and view.
// Transfer function and camera: the VolumeRender node's defaults (the transfer function from the
// data, render/transfer_function_defaults.hpp, with the node's opacity curve and reference length;
// the camera fits the visible region, kernels::visible_region).
//
// Run: build/bench/bench_volume_render [--quick] [--no-external] [--side-by-side] [--compositing] [--png DIR]
//   --quick: 512 x 512 only, f32 and u8, and no external tools; --side-by-side: only the 800 x 800
//   comparison with ParaView and VTK; --compositing: only the slices x compositing table (point,
//   jittered, pre-integrated; raw and 3 x 3-smoothed error), the one the slices default comes
//   from; --png: write the images (needs PIL).
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "kernels/synthetic/synthetic_wakefield.hpp"
#include "kernels/volume/volume_defaults.hpp"
#include "kernels/image/image_difference.hpp"
#include "render/gl/gl_renderer.hpp"
#include "render/scene.hpp"
#include "render/transfer_function_defaults.hpp"

namespace {

using namespace pf;
using render::TexturePrecision;
using Clock = std::chrono::steady_clock;

// The VolumeRender node's defaults (nodes/VolumeRender.cpp): opacity = 0.6 m^2 of a slab 1/30 of
// the diagonal thick, camera azimuth -110 deg, elevation 15 deg.
constexpr double kReferenceFraction = 1.0 / 30.0;  // opacity reference length / box diagonal
constexpr double kOpacityScale = 0.6, kOpacityExponent = 2.0;
constexpr int kReferenceSlices = 2048;
constexpr double kAzimuth = -110.0, kElevation = 15.0, kOrbitStep = 15.0;  // deg

double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

const char* name(TexturePrecision p) {
    return p == TexturePrecision::U8 ? "u8" : p == TexturePrecision::F16 ? "f16" : "f32";
}

using Diff = render::ImageDifference;
// A reference image of another size (a script that failed to honour the size) is no comparison: -1.
Diff diff(const Image& a, const Image& b) {
    return a.width == b.width && a.height == b.height ? render::image_difference(a, b) : Diff{-1, -1, 0};
}

std::string python() {
    if (const char* p = std::getenv("PLASMAFLOW_PYTHON")) return p;
    return std::filesystem::exists("/usr/bin/python3") ? "/usr/bin/python3" : "python3";
}

void write_raw(const std::filesystem::path& path, const Image& img) {
    std::ofstream f(path, std::ios::binary);
    f.write(reinterpret_cast<const char*>(img.rgba.data()), static_cast<std::streamsize>(img.rgba.size()));
}

Image read_raw(const std::filesystem::path& path, std::size_t w, std::size_t h) {
    Image img;
    std::ifstream f(path, std::ios::binary);
    if (!f) return img;
    img.width = w;
    img.height = h;
    img.rgba.resize(w * h * 4);
    f.read(reinterpret_cast<char*>(img.rgba.data()), static_cast<std::streamsize>(img.rgba.size()));
    if (!f) img.rgba.clear();
    return img;
}

void save_png(const std::string& dir, const std::string& stem, const Image& img) {
    if (dir.empty()) return;
    const auto raw = std::filesystem::path(dir) / (stem + ".rgba");
    write_raw(raw, img);
    const std::string cmd = python() + " -c \"import sys; from PIL import Image; Image.frombytes('RGBA', (" +
                            std::to_string(img.width) + "," + std::to_string(img.height) + "), open('" + raw.string() +
                            "','rb').read()).save('" + (std::filesystem::path(dir) / (stem + ".png")).string() +
                            "')\" && rm -f '" + raw.string() + "'";
    if (std::system(cmd.c_str()) != 0) std::fprintf(stderr, "could not write %s.png (PIL missing?)\n", stem.c_str());
}

// fit_lo/fit_hi: the box the camera fits (the node's default fit = visible: where the table's alpha
// exceeds 2% of its maximum).
render::VolumeScene make_scene(const Vec3& fit_lo, const Vec3& fit_hi, const std::shared_ptr<const ScalarField3D>& field,
                               const render::TransferFunction& tf, std::size_t size, int slices, TexturePrecision p, double azimuth) {
    render::VolumeScene s;
    s.field = field;
    s.transfer = tf;
    s.width = size;
    s.height = size;
    s.slices = slices;
    s.precision = p;
    s.camera = render::orbit_camera(fit_lo, fit_hi, render::OrbitView{azimuth, kElevation, 0.0}, 1.0);
    s.background = {0.0f, 0.0f, 0.0f, 1.0f};
    s.compositing = render::Compositing::Point;  // the reference's; rows that measure another set it
    return s;
}

const char* name(render::Compositing c) {
    return c == render::Compositing::Point ? "point" : c == render::Compositing::Jittered ? "jittered" : "preintegrated";
}

// Slices x compositing at 512 x 512, f16 (the node's default texture), GL slicing and the ray caster
// at the node's default slice count; error raw and after a 3 x 3 box filter (the dither of
// jittered sampling is pixel-scale noise; rings and bias survive the filter).
void compositing_table(const Vec3& fit_lo, const Vec3& fit_hi, const std::shared_ptr<const ScalarField3D>& field,
                       const render::TransferFunction& tf) {
    const std::size_t size = 512;
    const Image reference =
        render::render_slicing(make_scene(fit_lo, fit_hi, field, tf, size, kReferenceSlices, TexturePrecision::F32, kAzimuth));
    std::printf("\n| method | compositing | slices | first image, cold (s) | RMSE | max | RMSE, 3x3 smoothed | max, smoothed |\n");
    std::printf("|---|---|---|---|---|---|---|---|\n");
    for (int slices : {32, 48, 64, 96, 128, 256})
        for (auto c : {render::Compositing::Point, render::Compositing::Jittered, render::Compositing::Preintegrated})
            for (bool gl : {true, false}) {
                if (!gl && slices != 64) continue;
                auto scene = make_scene(fit_lo, fit_hi, field, tf, size, slices, TexturePrecision::F16, kAzimuth);
                scene.compositing = c;
                render::drop_kept_textures();
                const auto t0 = Clock::now();
                const Image img = gl ? render::render_slicing(scene) : render::render_raycast(scene);
                const double cold = since(t0);
                const Diff raw = diff(img, reference);
                const Diff smooth = render::smoothed_image_difference(img, reference);
                std::printf("| %s | %s | %d | %.3f | %.2f | %d | %.2f | %d |\n", gl ? "slicing" : "raycast", name(c), slices,
                            cold, raw.rms, raw.max, smooth.rms, smooth.max);
                std::fflush(stdout);
            }
}

// Parses "key": number pairs from the one-line JSON the Python scripts print.
std::map<std::string, double> parse_numbers(const std::string& line) {
    std::map<std::string, double> out;
    std::size_t pos = 0;
    while ((pos = line.find('"', pos)) != std::string::npos) {
        const std::size_t end = line.find('"', pos + 1);
        if (end == std::string::npos) break;
        const std::string key = line.substr(pos + 1, end - pos - 1);
        std::size_t colon = line.find(':', end);
        pos = end + 1;
        if (colon == std::string::npos) break;
        char* stop = nullptr;
        const double v = std::strtod(line.c_str() + colon + 1, &stop);
        if (stop != line.c_str() + colon + 1) out[key] = v;
    }
    return out;
}

std::string run_capture(const std::string& cmd, double& wall_s) {
    const auto t0 = Clock::now();
    std::string out;
    if (FILE* p = popen(cmd.c_str(), "r")) {
        char buf[4096];
        while (std::fgets(buf, sizeof buf, p)) out += buf;
        pclose(p);
    }
    wall_s = since(t0);
    // the last line that starts with '{'
    std::string last;
    std::istringstream lines(out);
    for (std::string l; std::getline(lines, l);)
        if (!l.empty() && l[0] == '{') last = l;
    return last;
}

// The array (VTK order: x fastest, float32) and the scene, in micrometres, for the Python scripts.
void write_exchange(const std::filesystem::path& dir, const ScalarField3D& field, const render::VolumeScene& scene,
                    double sample_distance_m) {
    const Grid3& g = field.grid();
    {
        std::vector<float> vtk_order(g.size());
        const auto& v = std::get<SampleArray<float>>(field.samples());
        for (std::size_t i = 0; i < g.dims[0]; ++i)
            for (std::size_t j = 0; j < g.dims[1]; ++j)
                for (std::size_t k = 0; k < g.dims[2]; ++k)
                    vtk_order[(k * g.dims[1] + j) * g.dims[0] + i] = v[g.index(i, j, k)];
        std::ofstream f(dir / "field.raw", std::ios::binary);
        f.write(reinterpret_cast<const char*>(vtk_order.data()), static_cast<std::streamsize>(vtk_order.size() * 4));
    }
    const double um = 1e6;
    std::ofstream j(dir / "scene.json");
    char buf[256];
    auto vec = [&](const Vec3& v, double s) {
        std::snprintf(buf, sizeof buf, "[%.9g, %.9g, %.9g]", v[0] * s, v[1] * s, v[2] * s);
        return std::string(buf);
    };
    j << "{\n  \"dims\": [" << g.dims[0] << ", " << g.dims[1] << ", " << g.dims[2] << "],\n";
    j << "  \"spacing_um\": " << vec(g.spacing, um) << ",\n  \"origin_um\": " << vec(g.origin, um) << ",\n";
    j << "  \"eye_um\": " << vec(scene.camera.eye, um) << ",\n  \"target_um\": " << vec(scene.camera.target, um) << ",\n";
    j << "  \"up\": " << vec(render::camera_frame(scene.camera).up, 1.0) << ",\n";
    j << "  \"fov_deg\": " << scene.camera.fov_y_deg << ", \"near_um\": " << scene.camera.near_m * um
      << ", \"far_um\": " << scene.camera.far_m * um << ",\n";
    j << "  \"width\": " << scene.width << ", \"height\": " << scene.height << ",\n";
    j << "  \"reference_length_um\": " << scene.transfer.opacity_reference_length_m * um
      << ", \"sample_distance_um\": " << sample_distance_m * um << ", \"orbit_deg\": " << kOrbitStep << ",\n";
    // The table as (value, r, g, b, a) control points, dense enough in value for log/symlog scales.
    j << "  \"points\": [";
    const int n = 1024;
    for (int i = 0; i < n; ++i) {
        const double t = (i + 0.5) / n;
        const double value = scene.transfer.denormalized(t);
        const auto c = scene.transfer.lookup_normalized(static_cast<float>(t));
        std::snprintf(buf, sizeof buf, "%s[%.9g, %.6g, %.6g, %.6g, %.6g]", i ? ", " : "", value, c[0], c[1], c[2], c[3]);
        j << buf;
    }
    j << "]\n}\n";
}

struct Row {
    std::string method;
    std::size_t size = 0;
    int slices = 0;
    std::string precision;
    double cold_s = 0.0, orbit_s = 0.0;
    Diff error;
    std::string note;
};

void print_rows(const std::vector<Row>& rows) {
    std::printf("\n| method | image | slices | texture | first image, cold (s) | orbit frame (s) | RMSE (8-bit) | max (8-bit) |\n");
    std::printf("|---|---|---|---|---|---|---|---|\n");
    for (const Row& r : rows) {
        std::printf("| %s | %zu | %d | %s | %.3f | %s | %.2f | %d |%s\n", r.method.c_str(), r.size, r.slices,
                    r.precision.c_str(), r.cold_s, r.orbit_s > 0 ? std::to_string(r.orbit_s).substr(0, 5).c_str() : "-",
                    r.error.rms, r.error.max, r.note.c_str());
    }
    std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
    bool quick = false, external = true, table = true, compositing_only = false;
    std::string png_dir;
    for (int i = 1; i < argc; ++i) {
        if (!std::strcmp(argv[i], "--quick")) quick = true, external = false;
        else if (!std::strcmp(argv[i], "--no-external")) external = false;
        else if (!std::strcmp(argv[i], "--side-by-side")) table = false;
        else if (!std::strcmp(argv[i], "--compositing")) compositing_only = true;
        else if (!std::strcmp(argv[i], "--png") && i + 1 < argc) png_dir = argv[++i];
        else {
            std::fprintf(stderr, "usage: %s [--quick] [--no-external] [--side-by-side] [--compositing] [--png DIR]\n", argv[0]);
            return 2;
        }
    }
    if (auto why = render::gl_unavailable_reason()) {
        std::fprintf(stderr, "%s\n", why->c_str());
        return 1;
    }
    if (!png_dir.empty()) std::filesystem::create_directories(png_dir);

    auto t0 = Clock::now();
    const kernels::WakefieldParams params;  // the SyntheticWakefield defaults: 241 x 401 x 401, 0.1 um cells
    auto field = std::make_shared<const ScalarField3D>(kernels::wakefield_rho(params, Precision::Float32));
    const double generate_s = since(t0);
    t0 = Clock::now();
    render::TransferSpec spec = render::choose_transfer(kernels::summarize_for_rendering(*field));
    Vec3 lo{}, hi{};
    render::field_box(field->grid(), lo, hi);
    const double diagonal = std::sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) +
                                      (hi[2] - lo[2]) * (hi[2] - lo[2]));
    spec.opacity_reference_length_m = kReferenceFraction * diagonal;
    spec.opacity_scale = kOpacityScale;
    spec.opacity_exponent = kOpacityExponent;
    const render::TransferFunction tf = render::build_transfer_function(spec);
    Vec3 fit_lo = lo;
    Vec3 fit_hi = hi;
    const bool fit_visible = kernels::visible_region(*field, tf, 0.02, fit_lo, fit_hi);
    const double defaults_s = since(t0);
    {
        render::SlicingReport probe;
        render::render_slicing(make_scene(fit_lo, fit_hi, field, tf, 8, 1, TexturePrecision::U8, kAzimuth), &probe);
        std::printf("GL: %s\n", probe.context.c_str());
    }
    std::printf("field %zu x %zu x %zu float32 (%.0f MB), generated in %.2f s; transfer defaults in %.2f s: %s\n",
                field->grid().dims[0], field->grid().dims[1], field->grid().dims[2], field->byte_size() / 1e6, generate_s,
                defaults_s, spec.reason.c_str());
    std::printf("camera: orbit azimuth %.0f deg, elevation %.0f deg, fit to the %s [%.1f, %.1f] x [%.1f, %.1f] x [%.1f, %.1f] um; "
                "orbit frames at +%.0f deg; opacity reference length %.2f um\n",
                kAzimuth, kElevation, fit_visible ? "visible region" : "box", fit_lo[0] * 1e6, fit_hi[0] * 1e6,
                fit_lo[1] * 1e6, fit_hi[1] * 1e6, fit_lo[2] * 1e6, fit_hi[2] * 1e6, kOrbitStep,
                tf.opacity_reference_length_m * 1e6);

    if (compositing_only) {
        compositing_table(fit_lo, fit_hi, field, tf);
        return 0;
    }
    const std::vector<std::size_t> sizes = quick ? std::vector<std::size_t>{512} : std::vector<std::size_t>{512, 1024};
    const std::vector<int> slice_counts{64, 128, 256, 512};
    const std::vector<TexturePrecision> precisions =
        quick ? std::vector<TexturePrecision>{TexturePrecision::U8, TexturePrecision::F32}
              : std::vector<TexturePrecision>{TexturePrecision::U8, TexturePrecision::F16, TexturePrecision::F32};
    std::vector<Row> rows;
    for (std::size_t size : table ? sizes : std::vector<std::size_t>{}) {
        t0 = Clock::now();
        const Image reference = render::render_slicing(make_scene(fit_lo, fit_hi, field, tf, size, kReferenceSlices, TexturePrecision::F32, kAzimuth));
        const double ref_s = since(t0);
        save_png(png_dir, "reference_" + std::to_string(size), reference);
        {
            t0 = Clock::now();
            const Image ray = render::render_raycast(make_scene(fit_lo, fit_hi, field, tf, size, kReferenceSlices, TexturePrecision::F32, kAzimuth));
            rows.push_back({"raycast (vs slicing reference)", size, kReferenceSlices, "f32", since(t0), 0.0, diff(ray, reference), ""});
        }
        rows.push_back({"slicing (reference)", size, kReferenceSlices, "f32", ref_s, 0.0, {}, ""});
        for (int slices : slice_counts) {
            for (TexturePrecision p : precisions) {
                auto scene = make_scene(fit_lo, fit_hi, field, tf, size, slices, p, kAzimuth);
                render::drop_kept_textures();
                t0 = Clock::now();
                render::SlicingReport report;
                const Image img = render::render_slicing(scene, &report);
                const double cold = since(t0);
                scene.camera = make_scene(fit_lo, fit_hi, field, tf, size, slices, p, kAzimuth + kOrbitStep).camera;
                t0 = Clock::now();
                render::render_slicing(scene);
                const double orbit = since(t0);
                char note[128];
                std::snprintf(note, sizeof note, " upload %.2f, draw %.2f, readback %.3f", report.upload_s, report.draw_s,
                              report.readback_s);
                rows.push_back({"slicing", size, slices, name(p), cold, orbit, diff(img, reference), note});
                if (size == 512 && p == TexturePrecision::U8) save_png(png_dir, "slicing_512_" + std::to_string(slices) + "_u8", img);
            }
            for (TexturePrecision p : {TexturePrecision::U8, TexturePrecision::F32}) {
                auto scene = make_scene(fit_lo, fit_hi, field, tf, size, slices, p, kAzimuth);
                t0 = Clock::now();
                const Image img = render::render_raycast(scene);
                const double cold = since(t0);
                scene.camera = make_scene(fit_lo, fit_hi, field, tf, size, slices, p, kAzimuth + kOrbitStep).camera;
                t0 = Clock::now();
                render::render_raycast(scene);
                const double orbit = since(t0);
                rows.push_back({"raycast", size, slices, name(p), cold, orbit, diff(img, reference), ""});
                if (size == 512 && p == TexturePrecision::U8) save_png(png_dir, "raycast_512_" + std::to_string(slices) + "_u8", img);
            }
            std::fprintf(stderr, "  %zu px, %d slices done\n", size, slices);
        }
    }
    if (table) print_rows(rows);

    if (!external) return 0;
    // Side by side at 800 x 800 with ParaView and VTK.
    const std::size_t side = 800;
    const int default_slices = 128;
    const auto tmp = std::filesystem::temp_directory_path() / ("plasmaflow_bench_volume_" + std::to_string(getpid()));
    std::filesystem::create_directories(tmp);
    auto ref_scene = make_scene(fit_lo, fit_hi, field, tf, side, kReferenceSlices, TexturePrecision::F32, kAzimuth);
    const Image reference = render::render_slicing(ref_scene);
    save_png(png_dir, "reference_800", reference);
    write_exchange(tmp, *field, ref_scene, diagonal / default_slices);
    std::vector<Row> ext;
    for (TexturePrecision p : {TexturePrecision::U8, TexturePrecision::F32}) {
        auto scene = make_scene(fit_lo, fit_hi, field, tf, side, default_slices, p, kAzimuth);
        render::drop_kept_textures();
        t0 = Clock::now();
        const Image img = render::render_slicing(scene);
        const double cold = since(t0);
        scene.camera = make_scene(fit_lo, fit_hi, field, tf, side, default_slices, p, kAzimuth + kOrbitStep).camera;
        t0 = Clock::now();
        render::render_slicing(scene);
        ext.push_back({"plasmaflow slicing", side, default_slices, name(p), cold, since(t0), diff(img, reference), ""});
        if (p == TexturePrecision::U8) save_png(png_dir, "slicing_800", img);
        scene.camera = make_scene(fit_lo, fit_hi, field, tf, side, default_slices, p, kAzimuth).camera;
        t0 = Clock::now();
        const Image ray = render::render_raycast(scene);
        const double ray_cold = since(t0);
        scene.camera = make_scene(fit_lo, fit_hi, field, tf, side, default_slices, p, kAzimuth + kOrbitStep).camera;
        t0 = Clock::now();
        render::render_raycast(scene);
        ext.push_back({"plasmaflow raycast", side, default_slices, name(p), ray_cold, since(t0), diff(ray, reference), ""});
    }
    struct Tool {
        std::string label, cmd, image;
    };
    const std::string bench_dir = PLASMAFLOW_BENCH_DIR;
    const std::vector<Tool> tools{
        {"ParaView 5.11 pvbatch (xvfb, llvmpipe)",
         "xvfb-run -a -s '-screen 0 1024x1024x24' pvbatch " + bench_dir + "/paraview_volume.py " + tmp.string() + " 2>&1",
         "paraview.rgba"},
        {"VTK 9.1 vtkFixedPointVolumeRayCastMapper",
         "xvfb-run -a -s '-screen 0 1024x1024x24' " + python() + " " + bench_dir + "/vtk_volume.py " + tmp.string() +
             " 2>&1",
         "vtk.rgba"}};
    for (const Tool& tool : tools) {
        double wall = 0.0;
        const std::string line = run_capture(tool.cmd, wall);
        const auto v = parse_numbers(line);
        if (!v.count("first_s")) {
            std::printf("%s: no result (is it installed? `scripts/setup.sh bench`): %s\n", tool.label.c_str(), line.c_str());
            continue;
        }
        const Image img = read_raw(tmp / tool.image, side, side);
        Row r{tool.label, side, v.count("samples") ? int(v.at("samples")) : 0, "f32", v.at("first_s"),
              v.count("frame_s") ? v.at("frame_s") : 0.0, img.rgba.empty() ? Diff{-1, -1, 0} : diff(img, reference), ""};
        char note[96];
        std::snprintf(note, sizeof note, " process wall %.1f s", wall);
        r.note = note;
        ext.push_back(r);
        if (!img.rgba.empty()) save_png(png_dir, tool.image.substr(0, tool.image.find('.')), img);
    }
    std::printf("\nSide by side at %zu x %zu (same array, camera and transfer function; error vs the 2048-slice reference):\n",
                side, side);
    print_rows(ext);
    double pv = 0, vtk_frame = 0, ours_first = 1e9, ours_frame = 1e9;
    for (const Row& r : ext) {
        if (r.method.rfind("ParaView", 0) == 0) pv = r.cold_s;
        if (r.method.rfind("VTK", 0) == 0) vtk_frame = r.orbit_s;
        if (r.method.rfind("plasmaflow", 0) == 0) {
            ours_first = std::min(ours_first, r.cold_s);
            ours_frame = std::min(ours_frame, r.orbit_s);
        }
    }
    if (pv > 0) std::printf("first picture: ParaView / ours (fastest) = %.1fx (target >= 4x)\n", pv / ours_first);
    if (vtk_frame > 0) std::printf("orbit frame: VTK fixed-point / ours (fastest) = %.2fx (target >= 1x)\n", vtk_frame / ours_frame);
    std::filesystem::remove_all(tmp);
    return 0;
}
