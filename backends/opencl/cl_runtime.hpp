// The OpenCL backend's runtime: the devices there are, the choice of one (by parameter or by
// $PLASMAFLOW_OPENCL_DEVICE), one context and in-order queue per device, programs built once per
// source and options, buffers, and fields whose samples stay in device memory between nodes.
// Plain OpenCL 1.2 C API (PoCL on CPUs, any vendor's driver on GPUs); the FFTs are VkFFT's
// (cl_fft.hpp). Nodes that run on a device keep their OpenCL C kernels in their own file.
#pragma once

#ifndef CL_TARGET_OPENCL_VERSION
#define CL_TARGET_OPENCL_VERSION 300
#endif
#include <CL/cl.h>

#include <cstddef>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/data_types.hpp"

namespace pf::opencl {

// Any OpenCL failure: the message names the device and the call.
struct Error : std::runtime_error {
    using std::runtime_error::runtime_error;
};
// A kernel that does not compile: the message has the device and the first lines of the log.
struct BuildError : Error {
    using Error::Error;
};
// No device matches, or none at all.
struct NoDevice : Error {
    using Error::Error;
};
// An allocation over the device's largest single allocation (CL_DEVICE_MAX_MEM_ALLOC_SIZE).
struct TooLarge : Error {
    using Error::Error;
};

struct DeviceInfo {
    std::size_t platform_index = 0;
    std::size_t device_index = 0;  // within its platform
    std::string platform;          // platform name
    std::string name;              // device name
    std::string type;              // "gpu", "cpu", "accelerator" or "other"
    std::string version;           // CL_DEVICE_VERSION
    std::uint64_t global_memory = 0;   // bytes
    std::uint64_t max_allocation = 0;  // bytes, largest single buffer
    std::size_t compute_units = 0;
    bool fp64 = false;  // cl_khr_fp64 (or an OpenCL 1.2+ device reporting double support)
    // "0:1 NVIDIA H100 (NVIDIA CUDA)"
    std::string label() const;
};

// Every device of every platform; empty when there is none (no ICD, no platform). `problem`
// receives why, when asked.
std::vector<DeviceInfo> list_devices(std::string* problem = nullptr);

// Which device a spec names. Spec: "" (then $PLASMAFLOW_OPENCL_DEVICE, then the first GPU, then
// the first device), "P:D" (platform and device indices), "P" (that platform's first device),
// or a case-insensitive substring of "platform device-name". gpu_only: only GPUs qualify (the
// `auto` backend); returns nullptr instead of throwing when nothing qualifies.
std::unique_ptr<DeviceInfo> find_device(const std::string& spec, bool gpu_only);

class Device;
struct ProgramDeleter {
    void operator()(cl_program p) const;
};
using Program = std::unique_ptr<std::remove_pointer_t<cl_program>, ProgramDeleter>;

// A device buffer, released with its owner.
class Buffer {
public:
    Buffer() = default;
    Buffer(Device& device, std::size_t bytes, const char* what);
    ~Buffer();
    Buffer(Buffer&& o) noexcept : mem_(o.mem_), bytes_(o.bytes_) { o.mem_ = nullptr; }
    Buffer& operator=(Buffer&& o) noexcept;
    Buffer(const Buffer&) = delete;
    Buffer& operator=(const Buffer&) = delete;
    cl_mem get() const { return mem_; }
    std::size_t bytes() const { return bytes_; }

private:
    cl_mem mem_ = nullptr;
    std::size_t bytes_ = 0;
};

// One device in use: context, queue and built programs. Shared by every node that runs on it;
// `lock()` serialises their device work (one device, one queue: running two nodes' kernels at
// once would only split the same compute units).
class Device {
public:
    // The device a spec names (see find_device), created once per process and then shared.
    static std::shared_ptr<Device> open(const DeviceInfo& info);
    ~Device();
    Device(const Device&) = delete;
    Device& operator=(const Device&) = delete;

    const DeviceInfo& info() const { return info_; }
    cl_context context() const { return context_; }
    cl_device_id id() const { return id_; }
    cl_command_queue queue() const { return queue_; }
    std::unique_lock<std::mutex> lock() { return std::unique_lock(run_mutex_); }

    // The largest single allocation: the device's, or $PLASMAFLOW_OPENCL_MAX_ALLOC (bytes) when
    // smaller (tests force the "too large" path with it).
    std::uint64_t max_allocation() const;
    // Throws TooLarge, with the numbers and `what`, when `bytes` exceeds max_allocation().
    void check_allocation(std::uint64_t bytes, const std::string& what) const;

    // Builds `source` with `options` (once per pair; later calls return the same program).
    // `name` is used in the error. $PLASMAFLOW_OPENCL_FAIL_BUILD=<name> forces a failure (tests).
    cl_program program(const std::string& name, const std::string& source, const std::string& options);
    // "-DREAL=float" or "-DREAL=double", plus "-DHAVE_FP64=1" when the device has doubles.
    std::string real_options(Precision p) const;
    // Throws when the device cannot do double precision.
    void require(Precision p, const std::string& what) const;

    void write(const Buffer& b, const void* host, std::size_t bytes, std::size_t offset = 0);
    void read(const Buffer& b, void* host, std::size_t bytes, std::size_t offset = 0);
    void fill_zero(const Buffer& b);
    void finish();

    // "OpenCL device 0:0 cpu-haswell (Portable Computing Language)" for messages.
    std::string where() const;

    // A small LRU (kMaxCached entries) of objects that live on this device between nodes: FFT
    // plans, Green's function spectra. make() runs outside the cache's mutex; call it while
    // holding lock() when it uses the queue.
    template <class T, class Make>
    std::shared_ptr<T> cached(const std::string& key, Make&& make) {
        if (auto p = find_cached(key)) return std::static_pointer_cast<T>(p);
        std::shared_ptr<T> made = make();
        store_cached(key, made);
        return made;
    }
    static constexpr std::size_t kMaxCached = 6;

private:
    explicit Device(const DeviceInfo& info);
    std::shared_ptr<void> find_cached(const std::string& key);
    void store_cached(const std::string& key, std::shared_ptr<void> value);
    std::mutex cache_mutex_;
    std::vector<std::pair<std::string, std::shared_ptr<void>>> cache_;  // most recent first
    DeviceInfo info_;
    cl_device_id id_ = nullptr;
    cl_context context_ = nullptr;
    cl_command_queue queue_ = nullptr;
    std::mutex run_mutex_;
    std::mutex programs_mutex_;
    std::map<std::string, Program> programs_;
};

// A kernel and its arguments; enqueue() runs it over a 1D range (rounded up to the group size;
// kernels check their index against the real count).
class Kernel {
public:
    Kernel(Device& device, cl_program program, const char* name);
    ~Kernel();
    Kernel(const Kernel&) = delete;
    Kernel& operator=(const Kernel&) = delete;
    template <class T>
    Kernel& arg(const T& v) {
        set(sizeof(T), &v);
        return *this;
    }
    Kernel& arg(const Buffer& b) {
        cl_mem m = b.get();
        set(sizeof(cl_mem), &m);
        return *this;
    }
    void enqueue(std::size_t global_size);

private:
    void set(std::size_t size, const void* value);
    Device& device_;
    cl_kernel kernel_ = nullptr;
    cl_uint next_ = 0;
    std::string name_;
};

// Throws Error("<where>: <call> failed: <code name>") when status is not CL_SUCCESS.
void check(cl_int status, const char* call, const std::string& where);
const char* error_name(cl_int status);

// Samples in a device buffer: the DeviceSamples of a field computed on a device.
class ClSamples final : public DeviceSamples {
public:
    ClSamples(std::shared_ptr<Device> device, Buffer buffer, std::size_t count, Precision precision);
    Precision precision() const override { return precision_; }
    std::size_t count() const override { return count_; }
    std::string device_name() const override;
    SampleBuffer download() const override;
    const Buffer& buffer() const { return buffer_; }
    Device& device() const { return *device_; }

private:
    std::shared_ptr<Device> device_;
    Buffer buffer_;
    std::size_t count_;
    Precision precision_;
};

// The samples of `f` (one component of a vector field, or a scalar field) on `device`: the
// field's own device buffer when it is already there, otherwise a copy of its host samples
// (`copied` says how many bytes went to the device). Keeps the source alive through `hold`.
struct DeviceArray {
    const Buffer* buffer = nullptr;
    Precision precision = Precision::Float32;
    std::shared_ptr<const void> hold;
    std::size_t copied = 0;
};
DeviceArray on_device(Device& device, const ScalarField3D& f);
DeviceArray on_device(Device& device, const VectorField3D& f, int component);

// Wraps a result buffer as a device-resident field's samples.
std::shared_ptr<const DeviceSamples> keep_on_device(std::shared_ptr<Device> device, Buffer buffer, std::size_t count,
                                                    Precision precision);

// "backend auto: no OpenCL GPU (only CPU devices: ...), so ... run on the CPU ...".
std::string auto_fallback_notice();

}  // namespace pf::opencl
