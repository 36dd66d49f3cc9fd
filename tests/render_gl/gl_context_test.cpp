// Backend choice of the headless GL context (PLASMAFLOW_GL = auto | osmesa | egl).
#include <gtest/gtest.h>

#include <cstdlib>
#include <iostream>
#include <optional>
#include <stdexcept>
#include <string>

#include "render/gl/gl_context.hpp"
#include "tests/render_gl/gl_test_support.hpp"

namespace pf::test {
namespace {

// Sets PLASMAFLOW_GL for a scope and restores the previous value.
class BackendScope {
public:
    explicit BackendScope(const char* value) {
        if (const char* old = std::getenv("PLASMAFLOW_GL")) previous_ = old;
        setenv("PLASMAFLOW_GL", value, 1);
    }
    ~BackendScope() {
        if (previous_) setenv("PLASMAFLOW_GL", previous_->c_str(), 1);
        else unsetenv("PLASMAFLOW_GL");
    }

private:
    std::optional<std::string> previous_;
};

TEST(GlContext, OSMesaOnRequestAndBadChoicesRejected) {
    PF_REQUIRE_GL();
    {
        BackendScope scope("osmesa");
        auto c = render::gl::Context::create();
        c->release();
        EXPECT_EQ(c->backend(), render::gl::Backend::OSMesa);
        EXPECT_EQ(c->description().rfind("OSMesa: ", 0), 0u) << c->description();
        std::cout << "context: " << c->description() << "\n";
    }
    BackendScope scope("vulkan");
    EXPECT_THROW(render::gl::Context::create(), std::runtime_error);
    EXPECT_TRUE(render::gl_unavailable_reason().has_value());
}

// PLASMAFLOW_GL=egl accepts Mesa's software EGL device too, so the EGL path runs without a GPU:
// its picture must be OSMesa's (both are llvmpipe). Where EGL has no device the request fails clearly.
TEST(GlContext, EglDeviceGivesTheSamePicture) {
    PF_REQUIRE_GL();
    auto scene = face_on_scene(constant_field({6, 6, 6}, 0.7), flat_transfer({1.0f, 0.5f, 0.2f, 0.4f}, 2.0), 32, 64);
    Image osmesa;
    {
        BackendScope scope("osmesa");
        osmesa = render::render_slicing(scene);
    }
    BackendScope scope("egl");
    std::unique_ptr<render::gl::Context> c;
    try {
        c = render::gl::Context::create();
    } catch (const std::runtime_error& e) {
        EXPECT_NE(std::string(e.what()).find("EGL"), std::string::npos) << e.what();
        GTEST_SKIP() << "no EGL device here: " << e.what();
    }
    c->release();
    EXPECT_EQ(c->backend(), render::gl::Backend::EglDevice);
    std::cout << "context: " << c->description() << "\n";
    EXPECT_EQ(render::render_slicing(scene).rgba, osmesa.rgba);
}

}  // namespace
}  // namespace pf::test
