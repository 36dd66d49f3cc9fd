// Compares an output file with another of the same format, for `plasmaflow reproduce`: whether
// the reproduction is identical, within tolerance (with the difference), or different. The
// provenance records are not compared (they differ by run: time, host, wall time).
//   PNG:  pixels, RGB in 8-bit units; within tolerance when RMSE <= 1.0 (the golden-image bound).
//   HDF5: every dataset (path, shape, values as float64); within tolerance when each dataset's
//         largest difference is <= 1e-5 of its largest magnitude (float32 round-off over a few
//         hundred operations, e.g. a different FFT plan).
//   Meshes: vertices, normals and triangles; within tolerance when the triangles are the same
//         and no vertex moved by more than 1e-6 of the bounding box diagonal.
#pragma once

#include <filesystem>
#include <string>

namespace pf::kernels {

enum class Agreement { Identical, WithinTolerance, Different };
const char* agreement_name(Agreement a);  // "identical", "within tolerance", "different"

struct Comparison {
    Agreement agreement = Agreement::Identical;
    std::string detail;  // the figures: "max difference 2/255, RMSE 0.013", "/V: relative 3e-7", ...
};

// Throws UserError (FileNotFound, BadFile) naming the file that cannot be read.
Comparison compare_outputs(const std::filesystem::path& original, const std::filesystem::path& reproduced);

}  // namespace pf::kernels
