// Kernel spectra kept on disk beside FFTW's wisdom. A free-space potential's kernel spectrum is a
// function of the padded grid, the spacing, the kernel type and the precision only, and at the
// main job's grid it is a 3D DCT-I of 40 M samples: about 0.5 s on 2 cores, against about 0.05 s
// to read it back. So a run with fft_effort = measure (what `plasmaflow wisdom` runs) writes it,
// and every later run with the same key reads it instead of computing it.
//
// The file (kernel-{f,d}-M0xM1xM2-HASH.bin in the wisdom folder, fft::wisdom_path): a header that
// names the whole key (dims, the spacing's exact bits, the kernel, the sample size), the
// samples, and a checksum of them. Any mismatch (another key, a short or corrupt file, an
// unreadable folder) reads as "not kept" and the spectrum is computed: never a wrong spectrum.
// Written to a temporary file of this process and renamed, so a reader never sees half a file;
// at most kMaxKeptKernels files are kept (the oldest are removed).
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <vector>

#include "core/data_types.hpp"

namespace pf::kept_kernel {

inline constexpr std::size_t kMaxKeptKernels = 4;

struct Key {
    Dims3 padded{0, 0, 0};   // the padded grid M the spectrum is for
    Vec3 spacing{0, 0, 0};   // m
    int kernel = 0;          // poisson::Kernel as a number
    std::size_t sample_bytes = 4;  // 4: float32, 8: float64
};

// Where the spectrum of `key` is kept (empty when there is no wisdom folder).
std::filesystem::path path_of(const Key& key);

// Reads the kept spectrum into out[0 .. count) (count samples of key.sample_bytes each); false
// (out unspecified) when none is kept for this key or the file does not check.
bool read(const Key& key, void* out, std::size_t count);

// Keeps it, best effort (a folder that cannot be written keeps nothing).
void write(const Key& key, const void* data, std::size_t count);

// The checksum the file carries (order-dependent, over 64-bit words; parallel).
std::uint64_t checksum(const void* data, std::size_t bytes);

}  // namespace pf::kept_kernel
