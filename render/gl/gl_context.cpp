// Headless GL contexts: OSMesa (llvmpipe) and, when built with EGL, an EGL device context.
#include "render/gl/gl_context.hpp"
#include "core/settings.hpp"

// glad first: it stands in for <GL/gl.h>, which osmesa.h would otherwise include (and glad refuses).
#include <glad/gl.h>
#ifndef GLAPIENTRY
#define GLAPIENTRY APIENTRY
#endif
#include <GL/osmesa.h>

#include <cstdlib>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

#ifdef PLASMAFLOW_HAVE_EGL
#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <dlfcn.h>
#include <link.h>
#endif

namespace pf::render::gl {
namespace {

enum class Choice { Auto, OSMesa, Egl };

Choice requested_backend() {
    const char* env = env_setting("PLASMAFLOW_GL");
    if (env == nullptr || *env == '\0' || std::strcmp(env, "auto") == 0) return Choice::Auto;
    if (std::strcmp(env, "osmesa") == 0) return Choice::OSMesa;
    if (std::strcmp(env, "egl") == 0) return Choice::Egl;
    throw std::runtime_error(std::string("PLASMAFLOW_GL=") + env + " is not one of auto, osmesa, egl");
}

std::string gl_string(const GladGLContext& gl, GLenum name) {
    const auto* s = reinterpret_cast<const char*>(gl.GetString(name));
    return s ? s : "?";
}

// glad's loader callback for OSMesa: OSMesaGetProcAddress returns void(*)(), like GLADapiproc.
GLADapiproc osmesa_proc(const char* name) { return reinterpret_cast<GLADapiproc>(OSMesaGetProcAddress(name)); }

class OSMesaContextImpl final : public Context {
public:
    OSMesaContextImpl() : Context(Backend::OSMesa) {
        // Core profile 3.3 or newer; no depth/stencil in the default framebuffer: we draw into an FBO.
        const int attribs[] = {OSMESA_FORMAT, OSMESA_RGBA, OSMESA_DEPTH_BITS, 0, OSMESA_STENCIL_BITS, 0,
                               OSMESA_ACCUM_BITS, 0, OSMESA_PROFILE, OSMESA_CORE_PROFILE,
                               OSMESA_CONTEXT_MAJOR_VERSION, 3, OSMESA_CONTEXT_MINOR_VERSION, 3, 0};
        context_ = OSMesaCreateContextAttribs(attribs, nullptr);
        if (context_ == nullptr)
            throw std::runtime_error("OSMesa: OSMesaCreateContextAttribs failed for a GL 3.3 core context");
        make_current();
        gl_ = std::make_unique<GladGLContext>();
        if (gladLoadGLContext(gl_.get(), osmesa_proc) == 0) {
            release();
            OSMesaDestroyContext(context_);
            throw std::runtime_error("OSMesa: glad could not load the GL 3.3 core functions");
        }
        description_ = "OSMesa: " + gl_string(*gl_, GL_RENDERER) + ", GL " + gl_string(*gl_, GL_VERSION);
    }
    ~OSMesaContextImpl() override {
        release();
        OSMesaDestroyContext(context_);
    }

    void make_current() override {
        // OSMesa needs a colour buffer for its default framebuffer; ours is 1x1 and never drawn to.
        if (!OSMesaMakeCurrent(context_, pixel_, GL_UNSIGNED_BYTE, 1, 1))
            throw std::runtime_error("OSMesa: OSMesaMakeCurrent failed");
    }
    void release() override { OSMesaMakeCurrent(nullptr, nullptr, 0, 0, 0); }

private:
    OSMesaContext context_ = nullptr;
    unsigned char pixel_[4] = {0, 0, 0, 0};
};

#ifdef PLASMAFLOW_HAVE_EGL
GLADapiproc egl_proc(const char* name) { return reinterpret_cast<GLADapiproc>(eglGetProcAddress(name)); }

// The first EGL device that is hardware (or, when software is allowed, any device), else null.
EGLDeviceEXT find_egl_device(bool allow_software) {
    const char* client = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
    if (client == nullptr || std::strstr(client, "EGL_EXT_device_enumeration") == nullptr ||
        std::strstr(client, "EGL_EXT_platform_device") == nullptr)
        return nullptr;
    auto query_devices = reinterpret_cast<PFNEGLQUERYDEVICESEXTPROC>(eglGetProcAddress("eglQueryDevicesEXT"));
    auto query_string =
        reinterpret_cast<PFNEGLQUERYDEVICESTRINGEXTPROC>(eglGetProcAddress("eglQueryDeviceStringEXT"));
    if (query_devices == nullptr || query_string == nullptr) return nullptr;
    EGLint count = 0;
    if (!query_devices(0, nullptr, &count) || count <= 0) return nullptr;
    std::vector<EGLDeviceEXT> devices(static_cast<std::size_t>(count));
    if (!query_devices(count, devices.data(), &count)) return nullptr;
    for (EGLint i = 0; i < count; ++i) {
        const char* ext = query_string(devices[static_cast<std::size_t>(i)], EGL_EXTENSIONS);
        const bool software = ext != nullptr && std::strstr(ext, "EGL_MESA_device_software") != nullptr;
        if (!software || allow_software) return devices[static_cast<std::size_t>(i)];
    }
    return nullptr;
}

// Keeps Mesa's DRI drivers (e.g. swrast_dri.so, which EGL loads for the software device) loaded
// after eglTerminate. Why: the driver keeps some allocations (LLVM/gallivm state made while
// drawing) referenced only from its own globals; eglTerminate unloads it, orphaning them, and
// LeakSanitizer then reports them as leaks of unknown origin. Pinned, they stay reachable, as
// they were when the display was never terminated. The cost is a library that stays mapped.
void pin_dri_drivers() {
    dl_iterate_phdr(
        [](dl_phdr_info* info, std::size_t, void*) {
            const char* name = info->dlpi_name;
            if (name != nullptr && std::strstr(name, "_dri.so") != nullptr)
                dlopen(name, RTLD_LAZY | RTLD_NOLOAD | RTLD_NODELETE);  // a reference never closed
            return 0;
        },
        nullptr);
}

class EglContextImpl final : public Context {
public:
    explicit EglContextImpl(EGLDeviceEXT device) : Context(Backend::EglDevice) {
        auto platform_display =
            reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(eglGetProcAddress("eglGetPlatformDisplayEXT"));
        if (platform_display == nullptr) throw std::runtime_error("EGL: no eglGetPlatformDisplayEXT");
        display_ = platform_display(EGL_PLATFORM_DEVICE_EXT, device, nullptr);
        EGLint major = 0, minor = 0;
        if (display_ == EGL_NO_DISPLAY || !eglInitialize(display_, &major, &minor))
            throw std::runtime_error("EGL: eglInitialize failed on the device display");
        if (!eglBindAPI(EGL_OPENGL_API)) throw std::runtime_error("EGL: eglBindAPI(EGL_OPENGL_API) failed");
        const EGLint config_attribs[] = {EGL_SURFACE_TYPE, EGL_PBUFFER_BIT, EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT,
                                         EGL_NONE};
        EGLConfig config = nullptr;
        EGLint configs = 0;
        if (!eglChooseConfig(display_, config_attribs, &config, 1, &configs) || configs < 1)
            throw std::runtime_error("EGL: no config with EGL_OPENGL_BIT on the device");
        const EGLint context_attribs[] = {EGL_CONTEXT_MAJOR_VERSION, 3, EGL_CONTEXT_MINOR_VERSION, 3,
                                          EGL_CONTEXT_OPENGL_PROFILE_MASK, EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT,
                                          EGL_NONE};
        context_ = eglCreateContext(display_, config, EGL_NO_CONTEXT, context_attribs);
        if (context_ == EGL_NO_CONTEXT) throw std::runtime_error("EGL: eglCreateContext (GL 3.3 core) failed");
        try {
            make_current();
        } catch (...) {
            eglDestroyContext(display_, context_);
            throw;
        }
        gl_ = std::make_unique<GladGLContext>();
        if (gladLoadGLContext(gl_.get(), egl_proc) == 0) {
            release();
            eglDestroyContext(display_, context_);
            throw std::runtime_error("EGL: glad could not load the GL 3.3 core functions");
        }
        description_ = "EGL device: " + gl_string(*gl_, GL_RENDERER) + ", GL " + gl_string(*gl_, GL_VERSION);
    }
    // The render thread (render_thread.hpp) holds the process's only context, so ending the
    // display with it ends nobody else's; eglReleaseThread frees this thread's EGL state now, on
    // this thread, rather than in a thread-local destructor after Mesa's exit handlers.
    ~EglContextImpl() override {
        eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
        eglDestroyContext(display_, context_);
        pin_dri_drivers();
        eglTerminate(display_);
        eglReleaseThread();
    }

    void make_current() override {
        eglBindAPI(EGL_OPENGL_API);  // per-thread EGL state
        if (!eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, context_))
            throw std::runtime_error("EGL: eglMakeCurrent (surfaceless) failed");
    }
    void release() override {
        eglBindAPI(EGL_OPENGL_API);
        eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    }

private:
    EGLDisplay display_ = EGL_NO_DISPLAY;
    EGLContext context_ = EGL_NO_CONTEXT;
};
#endif

}  // namespace

Context::Context(Backend backend) : backend_(backend) {}
Context::~Context() = default;

std::unique_ptr<Context> Context::create() {
    const Choice choice = requested_backend();
#ifdef PLASMAFLOW_HAVE_EGL
    if (choice != Choice::OSMesa) {
        // auto: a hardware EGL device (a GPU driver) when there is one, else OSMesa. Both software
        // paths are Mesa's llvmpipe and give the same pictures; OSMesa is the safer of the two:
        // it is one library with no display, device enumeration or driver loading through
        // libglvnd, and no process-wide EGL display torn down by Mesa's exit handlers. (The heap
        // corruption once blamed on OSMesa was the per-worker GL state of issue 10, fixed by the
        // render thread for both backends.) PLASMAFLOW_GL=egl takes Mesa's software EGL device too.
        EGLDeviceEXT device = find_egl_device(false);
        if (device == nullptr && choice == Choice::Egl) device = find_egl_device(true);
        if (device != nullptr) {
            if (choice == Choice::Egl) return std::make_unique<EglContextImpl>(device);
            try {
                return std::make_unique<EglContextImpl>(device);
            } catch (const std::runtime_error&) {
                // auto: a GPU driver that cannot give a 3.3 core context -> OSMesa below.
            }
        } else if (choice == Choice::Egl) {
            throw std::runtime_error("EGL: no EGL device found (PLASMAFLOW_GL=egl)");
        }
    }
#else
    if (choice == Choice::Egl) throw std::runtime_error("EGL: this build has no EGL support (PLASMAFLOW_GL=egl)");
#endif
    return std::make_unique<OSMesaContextImpl>();
}

}  // namespace pf::render::gl
