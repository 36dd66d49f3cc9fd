#include "io/hdf5/hdf5_isolated.hpp"

#include <dlfcn.h>
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <sys/syscall.h>
#include <sys/uio.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <map>
#include <mutex>
#include <new>
#include <optional>
#include <system_error>
#include <tuple>
#include <utility>

#include "io/hdf5/hdf5_file.hpp"
#include "core/settings.hpp"

extern char** environ;

namespace pf::h5 {

namespace fs = std::filesystem;

namespace {

constexpr const char* kHelperName = "plasmaflow-hdf5-reader";
constexpr int kPollMs = 20;                   // how often a wait reports progress and checks cancel
constexpr std::size_t kMaxStderr = 64 << 10;  // the helper prints one line; keep a bounded tail
constexpr int kChildMemfd = 3;                // where the helper finds the shared memory

// An owned file descriptor.
class Fd {
public:
    Fd() = default;
    explicit Fd(int fd) : fd_(fd) {}
    ~Fd() { reset(); }
    Fd(Fd&& o) noexcept : fd_(std::exchange(o.fd_, -1)) {}
    Fd& operator=(Fd&& o) noexcept {
        if (this != &o) {
            reset();
            fd_ = std::exchange(o.fd_, -1);
        }
        return *this;
    }
    int get() const { return fd_; }
    void reset() {
        if (fd_ >= 0) ::close(std::exchange(fd_, -1));
    }

private:
    int fd_ = -1;
};

std::string errno_text(int e) { return std::error_code(e, std::generic_category()).message(); }

UserError internal_error(const std::string& message, const fs::path& file) {
    return file_error(ErrorCode::Internal, message, file);
}

bool is_executable(const fs::path& p) {
    std::error_code ec;
    return fs::is_regular_file(p, ec) && ::access(p.c_str(), X_OK) == 0;
}

// The folder of the shared object or executable this code was linked into (the Python module's
// folder when plasmaflow runs inside Python).
fs::path own_image_folder() {
    Dl_info info{};
    if (dladdr(reinterpret_cast<void*>(&own_image_folder), &info) == 0 || !info.dli_fname) return {};
    std::error_code ec;
    const fs::path p = fs::weakly_canonical(info.dli_fname, ec);
    return ec ? fs::path() : p.parent_path();
}

// The child: started with posix_spawn (never fork: another thread of this process may hold HDF5's
// or malloc's lock, which a forked child would inherit locked). Killed and reaped when the owner
// goes without having reaped it, so no path leaves a zombie or a stray reader behind.
class HelperProcess {
public:
    HelperProcess(const fs::path& exe, const std::vector<std::string>& args, int memfd, const fs::path& file,
          bool copy_mode = false) {
        int pipe_fds[2];
        const auto make_pipe = [&](Fd& read_end, Fd& write_end) {
            if (::pipe2(pipe_fds, O_CLOEXEC) != 0)
                throw internal_error("cannot make a pipe for the HDF5 reader helper: " + errno_text(errno), file);
            read_end = Fd(pipe_fds[0]);
            write_end = Fd(pipe_fds[1]);
        };
        Fd write_end, child_in, child_out;
        make_pipe(err_, write_end);
        if (copy_mode) {  // stdout: "all read"; stdin: held open until the copy is done
            make_pipe(ready_, child_out);
            make_pipe(child_in, hold_);
        }
        // The memfd goes to fd 3 of the child. dup2 onto its own number would keep close-on-exec,
        // so a memfd that already is 3 is moved first.
        Fd moved;
        if (memfd == kChildMemfd) {
            moved = Fd(::fcntl(memfd, F_DUPFD_CLOEXEC, kChildMemfd + 1));
            if (moved.get() < 0) throw internal_error("cannot duplicate the shared memory: " + errno_text(errno), file);
            memfd = moved.get();
        }
        posix_spawn_file_actions_t actions;
        posix_spawn_file_actions_init(&actions);
        posix_spawnattr_t attr;
        posix_spawnattr_init(&attr);
        if (copy_mode) {
            posix_spawn_file_actions_adddup2(&actions, child_in.get(), 0);
            posix_spawn_file_actions_adddup2(&actions, child_out.get(), 1);
        } else {
            posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
            posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", O_WRONLY, 0);
        }
        posix_spawn_file_actions_adddup2(&actions, write_end.get(), 2);
        if (memfd >= 0) posix_spawn_file_actions_adddup2(&actions, memfd, kChildMemfd);
        // Nothing else of this process's descriptors reaches the helper.
        posix_spawn_file_actions_addclosefrom_np(&actions, memfd >= 0 ? kChildMemfd + 1 : 3);
        // Default signal handling and no blocked signals, whatever this process set up.
        sigset_t all, none;
        sigfillset(&all);
        sigemptyset(&none);
        posix_spawnattr_setsigdefault(&attr, &all);
        posix_spawnattr_setsigmask(&attr, &none);
        posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETSIGDEF | POSIX_SPAWN_SETSIGMASK);
        std::vector<char*> argv;
        std::string exe_text = exe.string();
        argv.push_back(exe_text.data());
        std::vector<std::string> copy = args;
        for (auto& a : copy) argv.push_back(a.data());
        argv.push_back(nullptr);
        const int rc = posix_spawn(&pid_, exe.c_str(), &actions, &attr, argv.data(), environ);
        posix_spawn_file_actions_destroy(&actions);
        posix_spawnattr_destroy(&attr);
        if (rc != 0) {
            pid_ = -1;
            throw internal_error("cannot start the HDF5 reader helper " + exe.string() + ": " + errno_text(rc), file);
        }
        // Wakes the wait the moment the child exits (kernel 5.3+); without it the wait polls.
        exited_ = Fd(static_cast<int>(::syscall(SYS_pidfd_open, pid_, 0)));
    }
    ~HelperProcess() {
        if (pid_ > 0 && !reaped_) {
            ::kill(pid_, SIGKILL);
            reap();
        }
    }
    HelperProcess(const HelperProcess&) = delete;
    HelperProcess& operator=(const HelperProcess&) = delete;

    // Waits for the exit, running `between` about every kPollMs ms (it may throw: the destructor
    // then kills and reaps the child). Returns the wait status.
    int wait(const std::function<void()>& between) {
        while (true) {
            pollfd fds[3] = {{err_.get(), POLLIN, 0}, {exited_.get(), POLLIN, 0}, {ready_.get(), POLLIN, 0}};
            const int n = ::poll(fds, 3, kPollMs);
            if (n < 0 && errno != EINTR) throw std::system_error(errno, std::generic_category(), "poll");
            if (n > 0 && (fds[0].revents & (POLLIN | POLLHUP))) drain();
            if (n > 0 && (fds[2].revents & (POLLIN | POLLHUP))) {
                char sink[64];
                if (::read(ready_.get(), sink, sizeof sink) <= 0) ready_.reset();
            }
            int status = 0;
            const pid_t r = ::waitpid(pid_, &status, WNOHANG);
            if (r == pid_) {
                reaped_ = true;
                while (drain()) {
                }
                return status;
            }
            if (r < 0 && errno != EINTR) {
                reaped_ = true;  // not ours to reap any more (someone reaped it): nothing to kill
                throw std::system_error(errno, std::generic_category(), "waitpid");
            }
            if (between) between();
        }
    }
    pid_t pid() const { return pid_; }
    // Copy mode: lets the helper exit (it waits for its stdin to close).
    void release() { hold_.reset(); }
    // The first line the helper printed on stderr.
    std::string line() const {
        std::string s = stderr_.substr(0, stderr_.find('\n'));
        while (!s.empty() && (s.back() == '\r' || s.back() == ' ')) s.pop_back();
        return s;
    }

private:
    // Reads what is in the pipe without blocking; false at EOF or when empty.
    bool drain() {
        if (err_.get() < 0) return false;
        char buf[4096];
        while (true) {
            pollfd p{err_.get(), POLLIN, 0};
            if (::poll(&p, 1, 0) <= 0 || !(p.revents & (POLLIN | POLLHUP))) return false;
            const ssize_t got = ::read(err_.get(), buf, sizeof buf);
            if (got < 0 && errno == EINTR) continue;
            if (got <= 0) {
                err_.reset();
                return false;
            }
            if (stderr_.size() < kMaxStderr) stderr_.append(buf, static_cast<std::size_t>(got));
        }
    }
    void reap() {
        int status = 0;
        while (::waitpid(pid_, &status, 0) < 0 && errno == EINTR) {
        }
        reaped_ = true;
    }

    pid_t pid_ = -1;
    bool reaped_ = false;
    Fd err_, exited_, ready_, hold_;
    std::string stderr_;
};

std::string signal_text(int sig) {
    const char* d = sigdescr_np(sig);
    return "signal " + std::to_string(sig) + (d ? std::string(", ") + d : std::string());
}

// Runs the helper to the end; throws for every outcome but exit 0. `doing` names what it was
// doing, for the messages ("reading /rho of F.h5", "checking the file (...)").
void run_helper(const std::vector<std::string>& args, int memfd, const fs::path& file, const std::string& doing,
                const std::function<void()>& started, const std::function<void(HelperProcess&)>& between,
                bool copy_mode = false) {
    const fs::path exe = reader_executable(file);
    HelperProcess child(exe, args, memfd, file, copy_mode);
    if (started) started();
    const int status = child.wait([&] {
        if (between) between(child);
    });
    if (WIFEXITED(status) && WEXITSTATUS(status) == reader::kExitOk) return;
    const std::string line = child.line();
    if (WIFEXITED(status) && WEXITSTATUS(status) == reader::kExitHdf5Error)
        throw file_error(ErrorCode::BadFile, line.empty() ? "HDF5 failed " + doing : line, file);
    if (WIFSIGNALED(status)) {
        const int sig = WTERMSIG(status);
        // SIGKILL comes from outside (the kernel's out-of-memory killer, or a person), not from a
        // damaged file: no reason to blame the file.
        if (sig == SIGKILL)
            throw internal_error("the HDF5 reader helper was killed (" + signal_text(sig) + ") " + doing +
                                     ": out of memory, or killed from outside",
                                 file);
        throw file_error(ErrorCode::BadFile,
                         "the HDF5 library crashed (" + signal_text(sig) + ") " + doing + ": the file is damaged", file);
    }
    throw internal_error("the HDF5 reader helper " + exe.string() + " failed " + doing + " (exit code " +
                             std::to_string(WEXITSTATUS(status)) + (line.empty() ? ")" : "): " + line),
                         file);
}

// Identity of a vetted file version: its canonical path, size, change times and inode.
using FileIdentity = std::tuple<std::string, std::uintmax_t, std::int64_t, std::int64_t, std::uint64_t, std::uint64_t>;

// Files whose metadata the helper walked without a crash or error. Process-wide on purpose, like
// the FFT wisdom: a pure memo of a pure function of the file's bytes (the identity changes when
// they do), so sharing it between nodes, graphs and threads can only skip repeated work; an
// openPMD series opened once per step and record then costs one check per file.
// A check that failed is remembered with its error too: the same file fails the same way, and a
// damaged file read by several nodes (describe, then compute) costs one check.
std::mutex checked_mutex;
std::map<FileIdentity, std::optional<UserError>> checked;

// How long a check may take before the file is blamed: libhdf5 loops forever on some damaged
// files (62 of the mutations tried). Generous, since a check reads metadata and two chunks per
// chunked dataset; PLASMAFLOW_HDF5_CHECK_SECONDS changes it.
double check_seconds() {
    if (const char* v = env_setting("PLASMAFLOW_HDF5_CHECK_SECONDS")) {
        char* end = nullptr;
        const double s = std::strtod(v, &end);
        if (end != v && *end == '\0' && s > 0 && s <= 86400) return s;
    }
    return 60.0;
}

bool identity_of(const fs::path& file, FileIdentity& out) {
    std::error_code ec;
    const fs::path canonical = fs::canonical(file, ec);
    if (ec) return false;
    struct stat st {};
    if (::stat(canonical.c_str(), &st) != 0) return false;
    const auto ns = [](const timespec& t) { return static_cast<std::int64_t>(t.tv_sec) * 1000000000 + t.tv_nsec; };
    out = FileIdentity{canonical.string(), static_cast<std::uintmax_t>(st.st_size), ns(st.st_mtim), ns(st.st_ctim),
                       static_cast<std::uint64_t>(st.st_ino), static_cast<std::uint64_t>(st.st_dev)};
    return true;
}

void append_numbers(const std::vector<hsize_t>& v, std::vector<std::string>& args) {
    for (hsize_t x : v) args.push_back(std::to_string(x));
}

}  // namespace

Isolation isolation_mode() {
    const char* v = env_setting("PLASMAFLOW_HDF5_ISOLATION");
    if (!v || !*v || std::strcmp(v, "check") == 0) return Isolation::Check;
    if (std::strcmp(v, "process") == 0) return Isolation::Process;
    if (std::strcmp(v, "off") == 0) return Isolation::Off;
    throw UserError(ErrorCode::BadParameter,
                    "PLASMAFLOW_HDF5_ISOLATION is '" + std::string(v) +
                        "'; use check (the default: each file's metadata and a trial read checked in a helper "
                        "process, samples read here), process (every read in the helper) or off (all in-process)");
}

bool isolation_on() { return isolation_mode() == Isolation::Process; }

fs::path reader_executable(const fs::path& file) {
    if (const char* env = env_setting("PLASMAFLOW_HDF5_READER"); env && *env) {
        if (is_executable(env)) return env;
        throw internal_error(std::string("PLASMAFLOW_HDF5_READER is ") + env +
                                 ", which is not an executable file (PLASMAFLOW_HDF5_ISOLATION=off reads HDF5 "
                                 "in-process, without a crash guard)",
                             file);
    }
    std::vector<fs::path> looked;
    std::error_code ec;
    const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
    if (!ec) {
        looked.push_back(exe.parent_path() / kHelperName);
        looked.push_back(exe.parent_path().parent_path() / "io" / kHelperName);
    }
    if (const fs::path lib = own_image_folder(); !lib.empty()) looked.push_back(lib / kHelperName);
#ifdef PLASMAFLOW_HDF5_READER_PATH
    looked.emplace_back(PLASMAFLOW_HDF5_READER_PATH);
#endif
    std::string where;
    for (const auto& p : looked) {
        if (is_executable(p)) return p;
        where += (where.empty() ? "" : ", ") + p.lexically_normal().string();
    }
    throw internal_error(std::string("the HDF5 reader helper ") + kHelperName + " is not installed (looked in " + where +
                             "; PLASMAFLOW_HDF5_READER=PATH names it, PLASMAFLOW_HDF5_ISOLATION=off reads HDF5 "
                             "in-process, without a crash guard)",
                         file);
}

SharedSamples::SharedSamples(std::size_t data_bytes) : bytes_(data_bytes) {
    fd_ = ::memfd_create("plasmaflow-hdf5-samples", MFD_CLOEXEC);
    if (fd_ < 0) throw std::bad_alloc();
    mapped_ = reader::kDataOffset + std::max<std::size_t>(data_bytes, 1);
    if (::ftruncate(fd_, static_cast<off_t>(mapped_)) != 0) {
        ::close(fd_);
        throw std::bad_alloc();
    }
    base_ = ::mmap(nullptr, mapped_, PROT_READ | PROT_WRITE, MAP_SHARED, fd_, 0);
    if (base_ == MAP_FAILED) {
        ::close(fd_);
        throw std::bad_alloc();
    }
    new (base_) reader::SharedHeader();
}

SharedSamples::~SharedSamples() {
    ::munmap(base_, mapped_);
    if (fd_ >= 0) ::close(fd_);
}

bool SharedSamples::reserve() {
    if (bytes_ == 0) return true;
    int rc;
    while ((rc = ::fallocate(fd_, 0, static_cast<off_t>(reader::kDataOffset), static_cast<off_t>(bytes_))) != 0 &&
           errno == EINTR) {
    }
    return rc == 0 || (errno != ENOSPC && errno != ENOMEM);  // a file system without fallocate: faults then
}

void SharedSamples::populate() const {
#if defined(MADV_POPULATE_WRITE)
    if (bytes_ > 0) (void)::madvise(static_cast<char*>(base_) + reader::kDataOffset, bytes_, MADV_POPULATE_WRITE);
#endif
}

void SharedSamples::close_fd() {
    if (fd_ >= 0) ::close(std::exchange(fd_, -1));
}

void check_file(const fs::path& file) {
    if (isolation_mode() == Isolation::Off) return;
    FileIdentity id;
    const bool known = identity_of(file, id);
    if (known) {
        std::lock_guard lock(checked_mutex);
        if (auto it = checked.find(id); it != checked.end()) {
            if (it->second) throw *it->second;
            return;
        }
    }
    const double limit = check_seconds();
    const auto t0 = std::chrono::steady_clock::now();
    const std::string doing = "checking the file (its metadata and a trial read of each chunked dataset)";
    std::optional<UserError> failed;
    try {
        run_helper({"check", file.string()}, -1, file, doing, {}, [&](HelperProcess&) {
            if (std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() > limit)
                throw file_error(ErrorCode::BadFile,
                                 "the HDF5 library did not finish " + doing + " in " + std::to_string(int(limit)) +
                                     " s (it loops forever on some damaged files): the file is damaged "
                                     "(PLASMAFLOW_HDF5_CHECK_SECONDS changes the limit)",
                                 file);
        });
    } catch (const UserError& e) {
        if (e.code() != ErrorCode::BadFile) throw;  // no helper, cannot spawn: not the file's fault
        failed = e;
    }
    if (known) {
        std::lock_guard lock(checked_mutex);
        checked.emplace(std::move(id), failed);
    }
    if (failed) throw *failed;
}

void forget_checked_files() {
    std::lock_guard lock(checked_mutex);
    checked.clear();
}

std::shared_ptr<SharedSamples> read_shared(const fs::path& file, const std::string& dataset, bool f64,
                                           const std::vector<hsize_t>& start, const std::vector<hsize_t>& stride,
                                           const std::vector<hsize_t>& count, const Watch& watch) {
    const std::size_t elem = f64 ? 8 : 4;
    std::size_t points = 1;
    for (hsize_t c : count) points *= c;
    auto shared = std::make_shared<SharedSamples>(points * elem);
    std::vector<std::string> args{"read", file.string(), dataset, f64 ? "f64" : "f32", std::to_string(count.size())};
    append_numbers(start, args);
    append_numbers(stride, args);
    append_numbers(count, args);
    args.push_back(std::to_string(kChildMemfd));
    args.push_back(std::to_string(reader::kDataOffset));
    const std::string doing = "reading " + dataset + " of " + file.string();
    const auto started = [&] {
        // The helper is starting (exec, loading HDF5, opening the file): meanwhile this thread
        // allocates the shared pages and maps them here, on the other core, so neither process
        // takes a page fault per 4 KiB page (memfd pages are never huge here).
        if (!shared->reserve()) throw file_error(ErrorCode::TooLarge, "not enough memory to read " + dataset, file);
        shared->populate();
    };
    run_helper(args, shared->fd(), file, doing, started, [&](HelperProcess&) {
        if (watch.check_cancelled) watch.check_cancelled();
        const auto& h = shared->header();
        const std::uint64_t total = h.total.load(std::memory_order_relaxed);
        if (watch.progress && total > 0)
            watch.progress(static_cast<double>(h.done.load(std::memory_order_acquire)) / static_cast<double>(total));
    });
    shared->close_fd();
    if (watch.progress) watch.progress(1.0);
    return shared;
}

namespace {
// Cleared the first time this process may not read a helper's memory (a hardened ptrace policy):
// reads then go through shared memory.
std::atomic<bool> copy_allowed{true};
struct CopyRefused {};  // unwinds the wait (killing the helper) when the copy is not allowed

// The copy-mode read: false (nothing thrown) when this process may not read the helper's memory.
bool read_copied(const fs::path& file, const std::string& dataset, bool f64, const std::vector<hsize_t>& start,
                 const std::vector<hsize_t>& stride, const std::vector<hsize_t>& count, void* dest, const Watch& watch) {
    if (!copy_allowed.load(std::memory_order_relaxed)) return false;
    const std::size_t elem = f64 ? 8 : 4;
    std::size_t points = 1;
    for (hsize_t c : count) points *= c;
    if (points == 0) return true;
    SharedSamples header(0);
    std::vector<std::string> args{"read", file.string(), dataset, f64 ? "f64" : "f32", std::to_string(count.size())};
    append_numbers(start, args);
    append_numbers(stride, args);
    append_numbers(count, args);
    args.push_back(std::to_string(kChildMemfd));
    args.push_back("0");  // copy mode
    const std::size_t bytes = points * elem;
    std::size_t copied = 0;
    const auto copy = [&](HelperProcess& child) {
        const auto& h = header.header();
        const std::uint64_t address = h.address.load(std::memory_order_acquire);
        const std::size_t done = std::min<std::size_t>(h.done.load(std::memory_order_acquire) * elem, bytes);
        // Each slab the helper finished is copied while it reads the next (the other core).
        while (address && copied < done) {
            iovec local{static_cast<char*>(dest) + copied, done - copied};
            iovec remote{reinterpret_cast<void*>(address + copied), done - copied};
            const ssize_t got = ::process_vm_readv(child.pid(), &local, 1, &remote, 1, 0);
            if (got < 0 && errno == EINTR) continue;
            if (got <= 0) {
                if (got < 0 && (errno == EPERM || errno == ENOSYS || errno == EACCES)) {
                    throw CopyRefused{};
                }
                throw internal_error("cannot copy the samples from the HDF5 reader helper: " +
                                         errno_text(got < 0 ? errno : EIO),
                                     file);
            }
            copied += static_cast<std::size_t>(got);
        }
        if (copied == bytes) child.release();
        if (watch.check_cancelled) watch.check_cancelled();
        if (watch.progress) watch.progress(static_cast<double>(copied) / static_cast<double>(bytes));
    };
    try {
        run_helper(args, header.fd(), file, "reading " + dataset + " of " + file.string(), {}, copy, true);
    } catch (const CopyRefused&) {
        copy_allowed = false;
        return false;
    }
    if (copied != bytes)
        throw internal_error("the HDF5 reader helper exited before all of " + dataset + " was copied", file);
    if (watch.progress) watch.progress(1.0);
    return true;
}
}  // namespace

bool copy_mode_allowed() { return copy_allowed.load(std::memory_order_relaxed); }

void read_into(const fs::path& file, const std::string& dataset, bool f64, const std::vector<hsize_t>& start,
               const std::vector<hsize_t>& stride, const std::vector<hsize_t>& count, void* dest, const Watch& watch) {
    if (read_copied(file, dataset, f64, start, stride, count, dest, watch)) return;
    auto shared = read_shared(file, dataset, f64, start, stride, count, watch);
    std::memcpy(dest, shared->data(), shared->bytes());
}

bool isolatable(hid_t dataset, hid_t mem_type, std::size_t rank, fs::path& file, std::string& path) {
    if (rank == 0 || !isolation_on()) return false;
    if (H5Tequal(mem_type, H5T_NATIVE_FLOAT) <= 0 && H5Tequal(mem_type, H5T_NATIVE_DOUBLE) <= 0) return false;
    Handle<H5Fclose> f(H5Iget_file_id(dataset));
    unsigned intent = 0;
    // A file this process writes may hold data not yet on disk: only read-only files go out.
    if (!f.valid() || H5Fget_intent(f, &intent) < 0 || (intent & H5F_ACC_RDWR)) return false;
    PropList fapl(H5Fget_access_plist(f));
    if (!fapl.valid() || H5Pget_driver(fapl) != H5FD_SEC2) return false;  // in-memory and other drivers stay here
    const ssize_t name_len = H5Fget_name(f, nullptr, 0);
    const ssize_t path_len = H5Iget_name(dataset, nullptr, 0);
    if (name_len <= 0 || path_len <= 0) return false;
    std::string name(static_cast<std::size_t>(name_len) + 1, '\0');
    path.assign(static_cast<std::size_t>(path_len) + 1, '\0');
    H5Fget_name(f, name.data(), name.size());
    H5Iget_name(dataset, path.data(), path.size());
    name.resize(static_cast<std::size_t>(name_len));
    path.resize(static_cast<std::size_t>(path_len));
    file = name;
    return true;
}

}  // namespace pf::h5
