// The GL render thread: a job queue served by one std::thread that owns the process's context.
// See render_thread.hpp for why and for the order of shutdown.
#include "render/gl/render_thread.hpp"

#include <chrono>
#include <condition_variable>
#include <cstdlib>
#include <deque>
#include <exception>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>

namespace pf::render::gl {

using Job = std::function<void(Context&, std::unique_ptr<RenderThread::Resources>&)>;

struct RenderThread::Impl {
    std::mutex mutex;              // guards everything below but `context` and `resources`
    std::condition_variable wake;  // a job was queued or stop was asked
    std::deque<std::packaged_task<void(Context&, std::unique_ptr<Resources>&)>> jobs;
    bool running = false, stopping = false;
    std::thread thread;
    std::thread::id thread_id;
    // Only touched on the render thread (and read by description() while it runs).
    std::unique_ptr<Context> context;
    std::unique_ptr<Resources> resources;
    std::string description;

    void serve();
};

namespace {

std::mutex& lifecycle_mutex() {  // serialises start and shutdown
    static auto* m = new std::mutex;
    return *m;
}

void shutdown_at_exit() { RenderThread::shutdown(); }

}  // namespace

void RenderThread::Impl::serve() {
    for (;;) {
        std::packaged_task<void(Context&, std::unique_ptr<Resources>&)> job;
        {
            std::unique_lock lock(mutex);
            wake.wait(lock, [&] { return !jobs.empty() || stopping; });
            if (jobs.empty()) break;  // stopping, and every queued job has run
            job = std::move(jobs.front());
            jobs.pop_front();
        }
        job(*context, resources);  // exceptions go to the job's future
    }
    // In order: our GL objects (context current), the context, then the backend's per-thread and
    // per-process state (Context's destructor: eglTerminate + eglReleaseThread for EGL).
    try {
        CurrentScope current(*context);
        resources.reset();
    } catch (const std::exception&) {
        resources.reset();  // the context is lost; its objects go with it
    }
    context.reset();
}

RenderThread::RenderThread(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

// The one RenderThread of the process. Never destroyed: a thread that still looks it up during
// static destruction finds a stopped thread, not freed memory.
RenderThread& RenderThread::the_thread() {
    static auto* t = new RenderThread(std::make_unique<Impl>());
    return *t;
}

RenderThread& RenderThread::instance(double* started_s) {
    if (started_s) *started_s = 0.0;
    RenderThread& t = the_thread();
    Impl& impl = *t.impl_;
    {
        std::lock_guard probe(impl.mutex);
        if (impl.running && !impl.stopping) return t;
    }
    std::lock_guard life(lifecycle_mutex());
    {
        std::lock_guard again(impl.mutex);
        if (impl.running && !impl.stopping) return t;
    }
    const auto t0 = std::chrono::steady_clock::now();
    std::promise<void> ready;
    std::future<void> made = ready.get_future();
    impl.stopping = false;
    impl.thread = std::thread([&impl, &ready] {
        try {
            impl.context = Context::create();  // current on this thread from here on
            impl.description = impl.context->description();
        } catch (...) {
            ready.set_exception(std::current_exception());
            return;
        }
        ready.set_value();
        impl.serve();
    });
    try {
        made.get();
    } catch (...) {
        impl.thread.join();
        throw;
    }
    {
        std::lock_guard lock(impl.mutex);
        impl.thread_id = impl.thread.get_id();
        impl.running = true;
    }
    // After the context exists, so after Mesa registered its own exit handlers: ours runs first.
    std::atexit(shutdown_at_exit);
    if (started_s) *started_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return t;
}

void RenderThread::shutdown() {
    Impl& impl = *the_thread().impl_;
    std::lock_guard life(lifecycle_mutex());
    {
        std::lock_guard lock(impl.mutex);
        if (!impl.running) return;
        if (std::this_thread::get_id() == impl.thread_id)
            throw std::logic_error("RenderThread::shutdown() called from a render job");
        impl.stopping = true;
    }
    impl.wake.notify_one();
    impl.thread.join();
    std::lock_guard lock(impl.mutex);
    impl.running = false;
    impl.stopping = false;
    impl.thread_id = {};
}

std::future<void> RenderThread::post(Job job) {
    std::packaged_task<void(Context&, std::unique_ptr<Resources>&)> task(std::move(job));
    std::future<void> done = task.get_future();
    {
        std::unique_lock lock(impl_->mutex);
        if (!impl_->running || impl_->stopping)
            throw std::runtime_error("OpenGL: the render thread has shut down");
        if (std::this_thread::get_id() == impl_->thread_id) {
            // A job that submits a job: run it here, in order, instead of waiting on ourselves.
            lock.unlock();
            task(*impl_->context, impl_->resources);
            return done;
        }
        impl_->jobs.push_back(std::move(task));
    }
    impl_->wake.notify_one();
    return done;
}

const std::string& RenderThread::description() const { return impl_->description; }

std::string RenderThread::running_description() {
    Impl& impl = *the_thread().impl_;
    std::lock_guard lock(impl.mutex);
    return impl.running && !impl.stopping ? impl.description : std::string();
}

}  // namespace pf::render::gl
