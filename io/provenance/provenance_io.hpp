// Where each output format keeps its provenance record (core/provenance.hpp), and reading it back
// from any file plasmaflow writes:
//   PNG:           a compressed iTXt chunk with keyword "plasmaflow-provenance", before the pixels;
//   HDF5, openPMD: the root attribute "plasmaflow_provenance", a variable-length UTF-8 string
//                  (kept in the global heap, so the 64 KiB limit of attributes does not apply;
//                  openPMD's own `software`/`comment` attributes keep their meaning);
//   PLY, OBJ, OFF: a header comment "plasmaflow-provenance <record>" (mesh_io.hpp).
#pragma once

#include <filesystem>
#include <string>

#include <hdf5.h>

namespace pf::kernels {

inline constexpr const char* kPngProvenanceKeyword = "plasmaflow-provenance";
inline constexpr const char* kHdf5ProvenanceAttribute = "plasmaflow_provenance";

enum class OutputFormat { Png, Hdf5, Mesh };

// The format from the file's first bytes (PNG and HDF5 signatures, "ply", "OFF"), else from its
// extension (.obj). Throws UserError FileNotFound / BadFile.
OutputFormat output_format(const std::filesystem::path& file);

// Writes the record as the root attribute of an open HDF5 file; nothing when `record` is empty.
void write_hdf5_provenance(hid_t file, const std::string& record, const std::filesystem::path& shown);

// The record embedded in `file`; "" when the file has none. Throws UserError (FileNotFound,
// BadFile) naming the file when it cannot be read.
std::string read_provenance(const std::filesystem::path& file);

}  // namespace pf::kernels
