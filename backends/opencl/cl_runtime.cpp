#include "backends/opencl/cl_runtime.hpp"

#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <sstream>

#include "core/sample_memory.hpp"
#include "core/settings.hpp"

namespace pf::opencl {

// cl_khr_icd: what the ICD loader returns when no platform is installed.
constexpr cl_int kPlatformNotFound = -1001;

const char* error_name(cl_int s) {
    switch (s) {
        case CL_DEVICE_NOT_FOUND: return "CL_DEVICE_NOT_FOUND";
        case CL_DEVICE_NOT_AVAILABLE: return "CL_DEVICE_NOT_AVAILABLE";
        case CL_COMPILER_NOT_AVAILABLE: return "CL_COMPILER_NOT_AVAILABLE";
        case CL_MEM_OBJECT_ALLOCATION_FAILURE: return "CL_MEM_OBJECT_ALLOCATION_FAILURE";
        case CL_OUT_OF_RESOURCES: return "CL_OUT_OF_RESOURCES";
        case CL_OUT_OF_HOST_MEMORY: return "CL_OUT_OF_HOST_MEMORY";
        case CL_BUILD_PROGRAM_FAILURE: return "CL_BUILD_PROGRAM_FAILURE";
        case CL_INVALID_VALUE: return "CL_INVALID_VALUE";
        case CL_INVALID_PLATFORM: return "CL_INVALID_PLATFORM";
        case CL_INVALID_DEVICE: return "CL_INVALID_DEVICE";
        case CL_INVALID_CONTEXT: return "CL_INVALID_CONTEXT";
        case CL_INVALID_COMMAND_QUEUE: return "CL_INVALID_COMMAND_QUEUE";
        case CL_INVALID_MEM_OBJECT: return "CL_INVALID_MEM_OBJECT";
        case CL_INVALID_BUFFER_SIZE: return "CL_INVALID_BUFFER_SIZE";
        case CL_INVALID_PROGRAM: return "CL_INVALID_PROGRAM";
        case CL_INVALID_PROGRAM_EXECUTABLE: return "CL_INVALID_PROGRAM_EXECUTABLE";
        case CL_INVALID_KERNEL_NAME: return "CL_INVALID_KERNEL_NAME";
        case CL_INVALID_KERNEL: return "CL_INVALID_KERNEL";
        case CL_INVALID_ARG_INDEX: return "CL_INVALID_ARG_INDEX";
        case CL_INVALID_ARG_VALUE: return "CL_INVALID_ARG_VALUE";
        case CL_INVALID_ARG_SIZE: return "CL_INVALID_ARG_SIZE";
        case CL_INVALID_KERNEL_ARGS: return "CL_INVALID_KERNEL_ARGS";
        case CL_INVALID_WORK_GROUP_SIZE: return "CL_INVALID_WORK_GROUP_SIZE";
        case CL_INVALID_GLOBAL_WORK_SIZE: return "CL_INVALID_GLOBAL_WORK_SIZE";
        case kPlatformNotFound: return "CL_PLATFORM_NOT_FOUND_KHR (no OpenCL platform installed)";
        default: return "OpenCL error";
    }
}

void check(cl_int status, const char* call, const std::string& where) {
    if (status == CL_SUCCESS) return;
    throw Error(where + ": " + call + " failed: " + error_name(status) + " (" + std::to_string(status) + ")");
}

namespace {

std::string platform_string(cl_platform_id p, cl_platform_info what) {
    std::size_t n = 0;
    if (clGetPlatformInfo(p, what, 0, nullptr, &n) != CL_SUCCESS || n == 0) return {};
    std::string s(n, '\0');
    clGetPlatformInfo(p, what, n, s.data(), nullptr);
    while (!s.empty() && s.back() == '\0') s.pop_back();
    return s;
}

std::string device_string(cl_device_id d, cl_device_info what) {
    std::size_t n = 0;
    if (clGetDeviceInfo(d, what, 0, nullptr, &n) != CL_SUCCESS || n == 0) return {};
    std::string s(n, '\0');
    clGetDeviceInfo(d, what, n, s.data(), nullptr);
    while (!s.empty() && s.back() == '\0') s.pop_back();
    return s;
}

template <class T>
T device_value(cl_device_id d, cl_device_info what) {
    T v{};
    clGetDeviceInfo(d, what, sizeof(T), &v, nullptr);
    return v;
}

std::vector<cl_platform_id> platforms(std::string* problem) {
    cl_uint n = 0;
    const cl_int s = clGetPlatformIDs(0, nullptr, &n);
    if (s != CL_SUCCESS || n == 0) {
        if (problem)
            *problem = s == CL_SUCCESS || s == kPlatformNotFound
                           ? "no OpenCL platform is installed (on Debian: apt-get install pocl-opencl-icd for CPUs, "
                             "or the GPU vendor's OpenCL driver)"
                           : std::string("clGetPlatformIDs failed: ") + error_name(s);
        return {};
    }
    std::vector<cl_platform_id> ids(n);
    clGetPlatformIDs(n, ids.data(), nullptr);
    return ids;
}

std::vector<cl_device_id> devices_of(cl_platform_id p) {
    cl_uint n = 0;
    if (clGetDeviceIDs(p, CL_DEVICE_TYPE_ALL, 0, nullptr, &n) != CL_SUCCESS || n == 0) return {};
    std::vector<cl_device_id> ids(n);
    clGetDeviceIDs(p, CL_DEVICE_TYPE_ALL, n, ids.data(), nullptr);
    return ids;
}

cl_device_id device_id(const DeviceInfo& info) {
    auto ps = platforms(nullptr);
    if (info.platform_index >= ps.size()) throw NoDevice("OpenCL platform " + std::to_string(info.platform_index) + " is gone");
    auto ds = devices_of(ps[info.platform_index]);
    if (info.device_index >= ds.size()) throw NoDevice("OpenCL device " + info.label() + " is gone");
    return ds[info.device_index];
}

std::string lower(std::string s) {
    std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    return s;
}

std::string available(const std::vector<DeviceInfo>& all) {
    std::string s;
    for (const auto& d : all) s += (s.empty() ? "" : "; ") + d.label() + " [" + d.type + "]";
    return s.empty() ? "none" : s;
}

std::string gib(std::uint64_t bytes) {
    std::ostringstream o;
    o.precision(3);
    o << static_cast<double>(bytes) / (1024.0 * 1024.0 * 1024.0) << " GiB";
    return o.str();
}

}  // namespace

std::string DeviceInfo::label() const {
    return std::to_string(platform_index) + ":" + std::to_string(device_index) + " " + name + " (" + platform + ")";
}

namespace {
std::vector<DeviceInfo> enumerate_devices(std::string* problem) {
    std::vector<DeviceInfo> out;
    const auto ps = platforms(problem);
    for (std::size_t p = 0; p < ps.size(); ++p) {
        const auto ds = devices_of(ps[p]);
        for (std::size_t d = 0; d < ds.size(); ++d) {
            DeviceInfo i;
            i.platform_index = p;
            i.device_index = d;
            i.platform = platform_string(ps[p], CL_PLATFORM_NAME);
            i.name = device_string(ds[d], CL_DEVICE_NAME);
            i.version = device_string(ds[d], CL_DEVICE_VERSION);
            const auto type = device_value<cl_device_type>(ds[d], CL_DEVICE_TYPE);
            i.type = type & CL_DEVICE_TYPE_GPU           ? "gpu"
                     : type & CL_DEVICE_TYPE_CPU         ? "cpu"
                     : type & CL_DEVICE_TYPE_ACCELERATOR ? "accelerator"
                                                         : "other";
            i.global_memory = device_value<cl_ulong>(ds[d], CL_DEVICE_GLOBAL_MEM_SIZE);
            i.max_allocation = device_value<cl_ulong>(ds[d], CL_DEVICE_MAX_MEM_ALLOC_SIZE);
            i.compute_units = device_value<cl_uint>(ds[d], CL_DEVICE_MAX_COMPUTE_UNITS);
            i.fp64 = device_value<cl_device_fp_config>(ds[d], CL_DEVICE_DOUBLE_FP_CONFIG) != 0 ||
                     device_string(ds[d], CL_DEVICE_EXTENSIONS).find("cl_khr_fp64") != std::string::npos;
            out.push_back(std::move(i));
        }
    }
    if (problem && out.empty() && problem->empty()) *problem = "the OpenCL platforms have no device";
    return out;
}
}  // namespace

// Enumerated once per process: loading the ICDs (PoCL loads LLVM) takes tens of milliseconds, and
// `auto` asks on every run of every device-capable node.
std::vector<DeviceInfo> list_devices(std::string* problem) {
    static const auto found = [] {
        std::pair<std::vector<DeviceInfo>, std::string> r;
        r.first = enumerate_devices(&r.second);
        return r;
    }();
    if (problem) *problem = found.second;
    return found.first;
}

std::unique_ptr<DeviceInfo> find_device(const std::string& spec_in, bool gpu_only) {
    std::string problem;
    const auto all = list_devices(&problem);
    std::string spec = spec_in;
    if (spec.empty())
        if (const char* env = env_setting("PLASMAFLOW_OPENCL_DEVICE")) spec = env;
    auto qualifies = [&](const DeviceInfo& d) { return !gpu_only || d.type == "gpu"; };
    std::vector<const DeviceInfo*> match;
    if (spec.empty()) {
        for (const auto& d : all)
            if (d.type == "gpu") match.push_back(&d);
        if (match.empty() && !gpu_only)
            for (const auto& d : all) match.push_back(&d);
    } else {
        const auto colon = spec.find(':');
        const bool numeric = !spec.empty() && std::all_of(spec.begin(), spec.end(), [](char c) {
            return std::isdigit(static_cast<unsigned char>(c)) || c == ':';
        });
        if (numeric && std::count(spec.begin(), spec.end(), ':') <= 1 && spec.front() != ':') {
            const std::size_t p = std::stoul(spec.substr(0, colon));
            const bool has_d = colon != std::string::npos && colon + 1 < spec.size();
            const std::size_t d = has_d ? std::stoul(spec.substr(colon + 1)) : 0;
            for (const auto& i : all)
                if (i.platform_index == p && i.device_index == d && qualifies(i)) match.push_back(&i);
        } else {
            const std::string needle = lower(spec);
            for (const auto& i : all)
                if (lower(i.platform + " " + i.name).find(needle) != std::string::npos && qualifies(i))
                    match.push_back(&i);
        }
    }
    if (match.empty()) {
        if (gpu_only) return nullptr;
        if (all.empty()) throw NoDevice("no OpenCL device: " + problem);
        throw NoDevice("no OpenCL device matches '" + spec + "'" +
                       (spec_in.empty() ? " (from $PLASMAFLOW_OPENCL_DEVICE)" : "") + "; available: " + available(all) +
                       " (give 'P:D' indices or part of the name; `plasmaflow devices` lists them)");
    }
    return std::make_unique<DeviceInfo>(*match.front());
}

// ---- Device ------------------------------------------------------------------------------

void ProgramDeleter::operator()(cl_program p) const {
    if (p) clReleaseProgram(p);
}

std::shared_ptr<Device> Device::open(const DeviceInfo& info) {
    // One Device per physical device for the process: OpenCL contexts are expensive and programs
    // are cached in them. The registry only grows (a handful of devices); guarded by a mutex.
    static std::mutex mutex;
    // Kept for the process (programs stay built), so plain shared pointers.
    static std::map<std::pair<std::size_t, std::size_t>, std::shared_ptr<Device>> open_devices;
    std::lock_guard lock(mutex);
    auto& d = open_devices[{info.platform_index, info.device_index}];
    if (!d) d.reset(new Device(info));
    return d;
}

Device::Device(const DeviceInfo& info) : info_(info), id_(device_id(info)) {
    cl_int s = CL_SUCCESS;
    context_ = clCreateContext(nullptr, 1, &id_, nullptr, nullptr, &s);
    check(s, "clCreateContext", where());
    queue_ = clCreateCommandQueueWithProperties(context_, id_, nullptr, &s);
    if (s != CL_SUCCESS) {
        clReleaseContext(context_);
        check(s, "clCreateCommandQueueWithProperties", where());
    }
}

Device::~Device() {
    cache_.clear();
    programs_.clear();
    if (queue_) clReleaseCommandQueue(queue_);
    if (context_) clReleaseContext(context_);
}

std::string Device::where() const { return "OpenCL device " + info_.label(); }

std::uint64_t Device::max_allocation() const {
    std::uint64_t limit = info_.max_allocation;
    if (const char* env = env_setting("PLASMAFLOW_OPENCL_MAX_ALLOC")) {
        char* end = nullptr;
        const unsigned long long v = std::strtoull(env, &end, 10);
        if (end != env && v > 0) limit = std::min<std::uint64_t>(limit, v);
    }
    return limit;
}

void Device::check_allocation(std::uint64_t bytes, const std::string& what) const {
    const std::uint64_t limit = max_allocation();
    if (bytes <= limit) return;
    throw TooLarge(what + " needs one buffer of " + std::to_string(bytes) + " bytes (" + gib(bytes) + "), over " +
                   where() + "'s largest single allocation of " + std::to_string(limit) + " bytes (" + gib(limit) +
                   "); use backend=cpu, a coarser grid or a Crop");
}

void Device::require(Precision p, const std::string& what) const {
    if (p == Precision::Float64 && !info_.fp64)
        throw Error(where() + " has no double precision (cl_khr_fp64): " + what +
                    " needs precision float32 here, or backend=cpu");
}

std::string Device::real_options(Precision p) const {
    // HAVE_FP64 whenever the device has doubles, whatever REAL is: kernels then accumulate in double.
    std::string o = p == Precision::Float64 ? "-DREAL=double -DREAL4=double4" : "-DREAL=float -DREAL4=float4";
    return info_.fp64 ? o + " -DHAVE_FP64=1" : o;
}

cl_program Device::program(const std::string& name, const std::string& source, const std::string& options) {
    std::string text = source;
    // Before the cache: a forced failure must fail even when the program was built already.
    if (const char* fail = env_setting("PLASMAFLOW_OPENCL_FAIL_BUILD"); fail && name == fail)
        text = "#error forced build failure ($PLASMAFLOW_OPENCL_FAIL_BUILD=" + name + ")\n" + text;
    const std::string key = name + '\n' + options + '\n' + text;
    std::lock_guard lock(programs_mutex_);
    if (auto it = programs_.find(key); it != programs_.end()) return it->second.get();
    const std::string full = (info_.fp64 ? "#pragma OPENCL EXTENSION cl_khr_fp64 : enable\n" : "") + text;
    const char* src = full.c_str();
    cl_int s = CL_SUCCESS;
    Program prog(clCreateProgramWithSource(context_, 1, &src, nullptr, &s));
    check(s, "clCreateProgramWithSource", where());
    const std::string opts = options + " -cl-std=CL1.2";
    s = clBuildProgram(prog.get(), 1, &id_, opts.c_str(), nullptr, nullptr);
    if (s != CL_SUCCESS) {
        std::size_t n = 0;
        clGetProgramBuildInfo(prog.get(), id_, CL_PROGRAM_BUILD_LOG, 0, nullptr, &n);
        std::string log(n, '\0');
        if (n) clGetProgramBuildInfo(prog.get(), id_, CL_PROGRAM_BUILD_LOG, n, log.data(), nullptr);
        std::istringstream lines(log);
        std::string line, first;
        for (int i = 0; i < 8 && std::getline(lines, line);)
            if (!line.empty() && line.find_first_not_of(" \t\r\0", 0, 4) != std::string::npos) {
                first += "\n  " + line;
                ++i;
            }
        throw BuildError(where() + ": OpenCL kernel '" + name + "' failed to build (" + error_name(s) + "):" +
                         (first.empty() ? std::string(" no build log") : first));
    }
    return programs_.emplace(key, std::move(prog)).first->second.get();
}

void Device::write(const Buffer& b, const void* host, std::size_t bytes, std::size_t offset) {
    check(clEnqueueWriteBuffer(queue_, b.get(), CL_TRUE, offset, bytes, host, 0, nullptr, nullptr),
          "clEnqueueWriteBuffer", where());
}

void Device::read(const Buffer& b, void* host, std::size_t bytes, std::size_t offset) {
    check(clEnqueueReadBuffer(queue_, b.get(), CL_TRUE, offset, bytes, host, 0, nullptr, nullptr),
          "clEnqueueReadBuffer", where());
}

void Device::fill_zero(const Buffer& b) {
    const cl_uchar zero = 0;
    check(clEnqueueFillBuffer(queue_, b.get(), &zero, 1, 0, b.bytes(), 0, nullptr, nullptr), "clEnqueueFillBuffer",
          where());
}

std::shared_ptr<void> Device::find_cached(const std::string& key) {
    std::lock_guard lock(cache_mutex_);
    for (auto it = cache_.begin(); it != cache_.end(); ++it)
        if (it->first == key) {
            std::rotate(cache_.begin(), it, it + 1);
            return cache_.front().second;
        }
    return nullptr;
}

void Device::store_cached(const std::string& key, std::shared_ptr<void> value) {
    std::lock_guard lock(cache_mutex_);
    cache_.insert(cache_.begin(), {key, std::move(value)});
    if (cache_.size() > kMaxCached) cache_.pop_back();
}

void Device::finish() { check(clFinish(queue_), "clFinish", where()); }

// ---- Buffer, Kernel ----------------------------------------------------------------------

Buffer::Buffer(Device& device, std::size_t bytes, const char* what) : bytes_(bytes) {
    device.check_allocation(bytes, what);
    cl_int s = CL_SUCCESS;
    mem_ = clCreateBuffer(device.context(), CL_MEM_READ_WRITE, std::max<std::size_t>(bytes, 1), nullptr, &s);
    check(s, (std::string("clCreateBuffer (") + what + ", " + std::to_string(bytes) + " bytes)").c_str(),
          device.where());
}

Buffer::~Buffer() {
    if (mem_) clReleaseMemObject(mem_);
}

Buffer& Buffer::operator=(Buffer&& o) noexcept {
    if (this != &o) {
        if (mem_) clReleaseMemObject(mem_);
        mem_ = o.mem_;
        bytes_ = o.bytes_;
        o.mem_ = nullptr;
    }
    return *this;
}

Kernel::Kernel(Device& device, cl_program program, const char* name) : device_(device), name_(name) {
    cl_int s = CL_SUCCESS;
    kernel_ = clCreateKernel(program, name, &s);
    check(s, (std::string("clCreateKernel ") + name).c_str(), device.where());
}

Kernel::~Kernel() {
    if (kernel_) clReleaseKernel(kernel_);
}

void Kernel::set(std::size_t size, const void* value) {
    check(clSetKernelArg(kernel_, next_, size, value), ("clSetKernelArg " + name_ + " #" + std::to_string(next_)).c_str(),
          device_.where());
    ++next_;
}

void Kernel::enqueue(std::size_t global_size) {
    if (global_size == 0) return;
    const std::size_t group = 64;
    const std::size_t global = (global_size + group - 1) / group * group;
    check(clEnqueueNDRangeKernel(device_.queue(), kernel_, 1, nullptr, &global, &group, 0, nullptr, nullptr),
          ("clEnqueueNDRangeKernel " + name_).c_str(), device_.where());
}

// ---- fields on a device ------------------------------------------------------------------

ClSamples::ClSamples(std::shared_ptr<Device> device, Buffer buffer, std::size_t count, Precision precision)
    : device_(std::move(device)), buffer_(std::move(buffer)), count_(count), precision_(precision) {}

std::string ClSamples::device_name() const { return device_->where(); }

SampleBuffer ClSamples::download() const {
    if (precision_ == Precision::Float32) {
        auto a = uninitialised_samples<float>(count_);
        device_->read(buffer_, a.data(), count_ * sizeof(float));
        return a;
    }
    auto a = uninitialised_samples<double>(count_);
    device_->read(buffer_, a.data(), count_ * sizeof(double));
    return a;
}

namespace {

// A copy of host samples in a new device buffer.
DeviceArray upload(Device& device, const SampleBuffer& host, Precision p) {
    return std::visit(
        [&](const auto& v) {
            const std::size_t bytes = v.size() * sizeof(v[0]);
            auto holder = std::make_shared<Buffer>(device, bytes, "an input field");
            device.write(*holder, v.data(), bytes);
            return DeviceArray{holder.get(), p, holder, bytes};
        },
        host);
}

}  // namespace

// A field held by another device is read through the host (samples() copies it there).
DeviceArray on_device(Device& device, const ScalarField3D& f) {
    if (auto cl = std::dynamic_pointer_cast<const ClSamples>(f.device_samples()); cl && &cl->device() == &device)
        return {&cl->buffer(), cl->precision(), cl};
    return upload(device, f.samples(), f.precision());
}

DeviceArray on_device(Device& device, const VectorField3D& f, int component) {
    if (auto cl = std::dynamic_pointer_cast<const ClSamples>(f.device_component(component));
        cl && &cl->device() == &device)
        return {&cl->buffer(), cl->precision(), cl};
    return upload(device, f.component(component), f.precision());
}

std::shared_ptr<const DeviceSamples> keep_on_device(std::shared_ptr<Device> device, Buffer buffer, std::size_t count,
                                                    Precision precision) {
    return std::make_shared<const ClSamples>(std::move(device), std::move(buffer), count, precision);
}

std::string auto_fallback_notice() {
    std::string problem;
    const auto all = list_devices(&problem);
    return "backend auto: no OpenCL GPU" +
           (all.empty() ? " (" + problem + ")" : std::string(" (only CPU devices: ") + available(all) + ")") +
           ": nodes with backend auto run on the CPU";
}

}  // namespace pf::opencl
