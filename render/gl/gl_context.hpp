// A headless OpenGL 3.3+ core context with its own glad function table (glad --mx), so several
// contexts can live in one process, on different threads, with no global GL state.
//
// Backends, chosen at run time (environment variable PLASMAFLOW_GL = auto | osmesa | egl):
//  - egl: an EGL device context (EGL_EXT_platform_device, surfaceless) on a hardware device, i.e.
//    a GPU driver such as NVIDIA's; `auto` uses it when such a device exists. With PLASMAFLOW_GL=egl
//    a software device (Mesa llvmpipe) is accepted too, which is how the path is tested without a GPU.
//  - osmesa: Mesa's off-screen llvmpipe, always available where libOSMesa is installed; `auto`
//    falls back to it.
// A context is thread-affine while current: make_current() binds it to the calling thread and
// release() unbinds it, so one context may move between threads but is never used by two at once.
#pragma once

#include <memory>
#include <string>

struct GladGLContext;

namespace pf::render::gl {

enum class Backend { OSMesa, EglDevice };

class Context {
public:
    // Creates a context (GL 3.3 core or newer) and loads its function table; throws
    // std::runtime_error naming the backend and the failing call. Leaves it current on this thread.
    static std::unique_ptr<Context> create();
    virtual ~Context();
    Context(const Context&) = delete;
    Context& operator=(const Context&) = delete;

    virtual void make_current() = 0;  // on the calling thread; throws std::runtime_error
    virtual void release() = 0;       // unbinds it from the calling thread
    const GladGLContext& gl() const { return *gl_; }
    Backend backend() const { return backend_; }
    // "OSMesa: llvmpipe (LLVM 15.0.6, 256 bits), GL 4.5 (Core Profile) Mesa 22.3.6"
    const std::string& description() const { return description_; }

protected:
    explicit Context(Backend backend);
    std::unique_ptr<GladGLContext> gl_;  // filled by the backend once current
    Backend backend_;
    std::string description_;
};

// Binds a context to this thread for a scope and unbinds it at exit (also on exceptions).
class CurrentScope {
public:
    explicit CurrentScope(Context& c) : context_(c) { context_.make_current(); }
    ~CurrentScope() { context_.release(); }
    CurrentScope(const CurrentScope&) = delete;
    CurrentScope& operator=(const CurrentScope&) = delete;

private:
    Context& context_;
};

}  // namespace pf::render::gl
