// Backend choice of the render thread's context (PLASMAFLOW_GL = auto | osmesa | egl).
#include <gtest/gtest.h>

#include <iostream>
#include <stdexcept>
#include <string>

#include "render/gl/gl_context.hpp"
#include "render/gl/render_thread.hpp"
#include "tests/render_gl/gl_test_support.hpp"

namespace pf::test {
namespace {
namespace gl_context_test {

using render::gl::RenderThread;

render::gl::Backend backend_in_use() {
    return RenderThread::instance().call([](render::gl::Context& c, auto&) { return c.backend(); });
}

TEST(GlContext, OSMesaOnRequestAndBadChoicesRejected) {
    PF_REQUIRE_GL();
    {
        BackendScope scope("osmesa");
        EXPECT_EQ(backend_in_use(), render::gl::Backend::OSMesa);
        const std::string& d = RenderThread::instance().description();
        EXPECT_EQ(d.rfind("OSMesa: ", 0), 0u) << d;
        std::cout << "context: " << d << "\n";
    }
    BackendScope scope("vulkan");
    try {
        RenderThread::instance();
        ADD_FAILURE() << "PLASMAFLOW_GL=vulkan was accepted";
    } catch (const std::runtime_error& e) {
        EXPECT_NE(std::string(e.what()).find("vulkan"), std::string::npos) << e.what();
    }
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
    try {
        RenderThread::instance();
    } catch (const std::runtime_error& e) {
        EXPECT_NE(std::string(e.what()).find("EGL"), std::string::npos) << e.what();
        GTEST_SKIP() << "no EGL device here: " << e.what();
    }
    EXPECT_EQ(backend_in_use(), render::gl::Backend::EglDevice);
    std::cout << "context: " << RenderThread::instance().description() << "\n";
    EXPECT_EQ(render::render_slicing(scene).rgba, osmesa.rgba);
}

// auto never takes Mesa's software EGL device: without a GPU it is OSMesa (gl_context.cpp says why).
TEST(GlContext, AutoPrefersAHardwareDeviceElseOSMesa) {
    PF_REQUIRE_GL();
    BackendScope scope("auto");
    const std::string& d = RenderThread::instance().description();
    std::cout << "auto: " << d << "\n";
    if (d.find("llvmpipe") != std::string::npos || d.find("softpipe") != std::string::npos) {
        EXPECT_EQ(backend_in_use(), render::gl::Backend::OSMesa) << d;
    }
}

}  // namespace gl_context_test
}  // namespace
}  // namespace pf::test
