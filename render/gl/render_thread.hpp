// The one thread of the process that makes GL calls. Every EGL, OSMesa and OpenGL call of
// render/gl runs on it: nodes (on TBB workers) submit jobs and wait for their results.
//
// Why (issue 10's root cause): when contexts were made on whichever TBB worker ran a render,
// EGL/Mesa kept per-thread state (the current API, the dispatch table, the thread's EGL record)
// on that worker. At process exit the atexit handlers of Mesa's libEGL tear the displays down
// first, then libtbb's finaliser lets its workers exit, and each worker's thread-local
// destructors free that state again: the heap is corrupted in a thread that has long finished
// rendering ("double free or corruption" after a successful run). With one owning thread, that
// thread's state is released (eglReleaseThread, eglTerminate) and the thread joined before any
// of Mesa's exit handlers run, and no TBB worker ever holds GL state. A render also no longer
// waits on TBB work while a context is current, so a stolen task can never run inside it.
//
// Life cycle: the thread starts on first use and makes one context (gl_context.hpp chooses the
// backend), kept for the process. shutdown() runs the jobs already queued, destroys the thread's
// resources and the context, terminates EGL and joins the thread; it is registered with atexit()
// right after the context is made, so it runs before Mesa's own exit handlers (atexit runs in
// reverse order of registration) and before static destruction. A later use starts a new thread
// (the tests switch backends that way).
//
// Jobs never call TBB (the render thread belongs to no task arena: classification and other CPU
// work run on the submitting node's thread, in its arena) and never submit jobs themselves
// (a job that does runs the nested job inline).
//
// The node editor (GLFW, main thread) keeps its own window context, separate from this one:
// no objects are shared; rendered images come back as CPU pixels and the editor uploads them
// into its own context as 2D textures. Two contexts on two threads with no sharing need no
// locking between them in any of the drivers we support.
#pragma once

#include <functional>
#include <future>
#include <memory>
#include <type_traits>
#include <utility>

#include "render/gl/gl_context.hpp"

namespace pf::render::gl {

class RenderThread {
public:
    // Objects that hold GL names (the renderer's programs, kept textures): kept for the thread's
    // life in one slot and destroyed on the thread, with the context current, before the context.
    struct Resources {
        virtual ~Resources() = default;
    };

    // The running render thread, started (with its context) if it is not. Throws
    // std::runtime_error naming the backend and the failing call when no context can be made.
    // `started_s`, when given, gets the seconds this call spent starting it (0 when it ran).
    static RenderThread& instance(double* started_s = nullptr);

    // Stops the thread in order (see above); does nothing when it is not running. Not callable
    // from a job.
    static void shutdown();

    // Queues a job and returns at once; the future holds its exception, if any.
    std::future<void> post(std::function<void(Context&, std::unique_ptr<Resources>&)> job);

    // Runs a job and waits for its result, rethrowing its exception on the calling thread.
    template <class F>
    auto call(F&& f) -> std::invoke_result_t<F&, Context&, std::unique_ptr<Resources>&> {
        using R = std::invoke_result_t<F&, Context&, std::unique_ptr<Resources>&>;
        auto task = std::make_shared<std::packaged_task<R(Context&, std::unique_ptr<Resources>&)>>(std::forward<F>(f));
        std::future<R> result = task->get_future();
        post([task](Context& c, std::unique_ptr<Resources>& r) { (*task)(c, r); }).get();
        return result.get();
    }

    const std::string& description() const;  // the context's backend, renderer and GL version
    // The description when the thread runs, "" when it does not; starts nothing (provenance asks
    // which renderer drew, if any did).
    static std::string running_description();

    struct Impl;

private:
    explicit RenderThread(std::unique_ptr<Impl> impl);
    static RenderThread& the_thread();
    std::unique_ptr<Impl> impl_;
};

}  // namespace pf::render::gl
