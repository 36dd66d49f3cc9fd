// Kernel spectra kept on disk (see kept_kernel.hpp).
#include "kernels/fft/kept_kernel.hpp"

#include <unistd.h>

#include <oneapi/tbb/blocked_range.h>
#include <oneapi/tbb/parallel_reduce.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cstdio>
#include <cstring>
#include <memory>
#include <string>

#include "kernels/fft/fft.hpp"

namespace pf::kept_kernel {
namespace {

namespace fs = std::filesystem;

constexpr char kMagic[8] = {'P', 'F', 'K', 'E', 'R', 'N', '0', '1'};

struct Header {
    char magic[8];
    std::uint64_t padded[3];
    std::uint64_t spacing_bits[3];
    std::uint64_t kernel;
    std::uint64_t sample_bytes;
    std::uint64_t count;
    std::uint64_t checksum;
};

Header header_of(const Key& key, std::size_t count) {
    Header h{};
    std::memcpy(h.magic, kMagic, sizeof kMagic);
    for (std::size_t a = 0; a < 3; ++a) {
        h.padded[a] = key.padded[a];
        h.spacing_bits[a] = std::bit_cast<std::uint64_t>(key.spacing[a]);
    }
    h.kernel = static_cast<std::uint64_t>(key.kernel);
    h.sample_bytes = key.sample_bytes;
    h.count = count;
    return h;
}

std::uint64_t mix(std::uint64_t x) {  // splitmix64's finaliser
    x ^= x >> 30;
    x *= 0xBF58476D1CE4E5B9ull;
    x ^= x >> 27;
    x *= 0x94D049BB133111EBull;
    return x ^ (x >> 31);
}

struct FileCloser {
    void operator()(std::FILE* f) const { std::fclose(f); }
};
using File = std::unique_ptr<std::FILE, FileCloser>;

// Removes the oldest kept spectra beyond kMaxKeptKernels (best effort).
void prune(const fs::path& dir) {
    std::error_code ec;
    std::vector<std::pair<fs::file_time_type, fs::path>> kept;
    for (const auto& e : fs::directory_iterator(dir, ec)) {
        const std::string name = e.path().filename().string();
        if (name.rfind("kernel-", 0) == 0 && e.path().extension() == ".bin") kept.emplace_back(e.last_write_time(ec), e.path());
    }
    if (kept.size() <= kMaxKeptKernels) return;
    std::sort(kept.begin(), kept.end());
    for (std::size_t i = 0; i + kMaxKeptKernels < kept.size(); ++i) fs::remove(kept[i].second, ec);
}

}  // namespace

std::uint64_t checksum(const void* data, std::size_t bytes) {
    const auto* p = static_cast<const unsigned char*>(data);
    constexpr std::size_t kBlock = std::size_t{1} << 20;
    const std::size_t blocks = (bytes + kBlock - 1) / kBlock;
    // Each block's words hashed with their position; the blocks added: order-dependent throughout.
    const std::uint64_t sum = tbb::parallel_reduce(
        tbb::blocked_range<std::size_t>(0, blocks), std::uint64_t{0},
        [&](const tbb::blocked_range<std::size_t>& r, std::uint64_t acc) {
            for (std::size_t b = r.begin(); b != r.end(); ++b) {
                const std::size_t begin = b * kBlock, end = std::min(bytes, begin + kBlock);
                std::uint64_t h = mix(b + 1);
                std::size_t i = begin;
                for (; i + 8 <= end; i += 8) {
                    std::uint64_t w;
                    std::memcpy(&w, p + i, 8);
                    h = (h ^ w) * 0x9E3779B97F4A7C15ull;
                    h ^= h >> 29;
                }
                for (; i < end; ++i) h = (h ^ p[i]) * 0x100000001B3ull;
                acc += mix(h);
            }
            return acc;
        },
        [](std::uint64_t a, std::uint64_t b) { return a + b; });
    return mix(sum ^ bytes);
}

fs::path path_of(const Key& key) {
    const fs::path wisdom = fft::wisdom_path(key.sample_bytes == 8 ? Precision::Float64 : Precision::Float32);
    if (wisdom.empty()) return {};
    std::uint64_t h = mix(static_cast<std::uint64_t>(key.kernel) + 1);
    for (double s : key.spacing) h = mix(h ^ std::bit_cast<std::uint64_t>(s));
    char name[128];
    std::snprintf(name, sizeof name, "kernel-%c-%zux%zux%zu-%016llx.bin", key.sample_bytes == 8 ? 'd' : 'f',
                  key.padded[0], key.padded[1], key.padded[2], static_cast<unsigned long long>(h));
    return wisdom.parent_path() / name;
}

bool read(const Key& key, void* out, std::size_t count) {
    const fs::path path = path_of(key);
    if (path.empty()) return false;
    File f(std::fopen(path.c_str(), "rb"));
    if (!f) return false;
    Header got{};
    if (std::fread(&got, sizeof got, 1, f.get()) != 1) return false;
    Header want = header_of(key, count);
    want.checksum = got.checksum;
    if (std::memcmp(&got, &want, sizeof got) != 0) return false;
    const std::size_t bytes = count * key.sample_bytes;
    if (std::fread(out, 1, bytes, f.get()) != bytes) return false;
    if (std::fgetc(f.get()) != EOF) return false;  // longer than the header says
    return checksum(out, bytes) == got.checksum;
}

void write(const Key& key, const void* data, std::size_t count) {
    const fs::path path = path_of(key);
    if (path.empty()) return;
    std::error_code ec;
    fs::create_directories(path.parent_path(), ec);
    if (ec) return;
    fs::path tmp = path;
    tmp += ".tmp-" + std::to_string(::getpid());
    Header h = header_of(key, count);
    const std::size_t bytes = count * key.sample_bytes;
    h.checksum = checksum(data, bytes);
    {
        File f(std::fopen(tmp.c_str(), "wb"));
        if (!f) return;
        const bool ok = std::fwrite(&h, sizeof h, 1, f.get()) == 1 && std::fwrite(data, 1, bytes, f.get()) == bytes &&
                        std::fflush(f.get()) == 0;
        if (!ok) {
            f.reset();
            fs::remove(tmp, ec);
            return;
        }
    }
    fs::rename(tmp, path, ec);
    if (ec) {
        fs::remove(tmp, ec);
        return;
    }
    prune(path.parent_path());
}

}  // namespace pf::kept_kernel
