// Small scenes and checks shared by the GL renderer tests.
#pragma once

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <memory>
#include <numbers>
#include <optional>
#include <string>

#include "core/data_types.hpp"
#include "kernels/image/image_difference.hpp"
#include "render/gl/gl_renderer.hpp"
#include "render/gl/render_thread.hpp"
#include "render/scene.hpp"

namespace pf::test {

// Skips the test (with the reason) where no GL 3.3 core context can be created.
#define PF_REQUIRE_GL()                                                                       \
    do {                                                                                      \
        if (auto reason = ::pf::render::gl_unavailable_reason())                              \
            GTEST_SKIP() << "OpenGL not available (install libosmesa6): " << *reason;          \
    } while (0)

// Sets PLASMAFLOW_GL for a scope and restores the previous value; the render thread is stopped
// on the way in and out, so the next render makes a context of the backend asked for.
class BackendScope {
public:
    explicit BackendScope(const char* value) {
        if (const char* old = std::getenv("PLASMAFLOW_GL")) previous_ = old;
        render::gl::RenderThread::shutdown();
        setenv("PLASMAFLOW_GL", value, 1);
    }
    ~BackendScope() {
        render::gl::RenderThread::shutdown();
        if (previous_) setenv("PLASMAFLOW_GL", previous_->c_str(), 1);
        else unsetenv("PLASMAFLOW_GL");
    }
    BackendScope(const BackendScope&) = delete;
    BackendScope& operator=(const BackendScope&) = delete;

private:
    std::optional<std::string> previous_;
};

inline std::shared_ptr<const ScalarField3D> constant_field(Dims3 dims, double value, Vec3 spacing = {1, 1, 1},
                                                           Vec3 origin = {0, 0, 0}) {
    Grid3 g{dims, spacing, origin};
    return std::make_shared<const ScalarField3D>(g, std::vector<float>(g.size(), static_cast<float>(value)), "c", "");
}

inline render::TransferFunction flat_transfer(render::Rgba colour, double reference_length, double lo = 0.0,
                                              double hi = 1.0) {
    render::TransferFunction tf;
    tf.lo = lo;
    tf.hi = hi;
    tf.lut.assign(256, colour);
    tf.opacity_reference_length_m = reference_length;
    return tf;
}

// A scene looking face-on at the field's box along -x (orbit azimuth 0, elevation 0, up z).
inline render::VolumeScene face_on_scene(std::shared_ptr<const ScalarField3D> field, render::TransferFunction tf,
                                         std::size_t size, int slices) {
    render::VolumeScene s;
    s.field = field;
    s.transfer = std::move(tf);
    s.width = size;
    s.height = size;
    s.slices = slices;
    Vec3 lo{}, hi{};
    render::field_box(field->grid(), lo, hi);
    s.camera = render::orbit_camera(lo, hi, render::OrbitView{}, 1.0);
    s.background = {0.0f, 0.0f, 0.0f, 1.0f};
    return s;
}

inline const std::uint8_t* pixel(const Image& img, std::size_t x, std::size_t y) {
    return &img.rgba[(y * img.width + x) * 4];
}

inline std::uint8_t to_u8(double v) { return static_cast<std::uint8_t>(std::nearbyint(std::clamp(v, 0.0, 1.0) * 255.0)); }

// RMS and max difference over the RGB channels, in 8-bit units.
inline render::ImageDifference image_diff(const Image& a, const Image& b) { return render::image_difference(a, b); }

}  // namespace pf::test
