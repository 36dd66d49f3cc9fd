// XDMF 3 text describing what WriteHDF5 put into an HDF5 file, so ParaView's and VisIt's XDMF
// readers open the pair (NAME.xdmf beside NAME.h5) in one step. Pure text generation: the caller
// says which datasets it wrote and their shapes; nothing here touches HDF5.
//
// Axis rule (the one thing a reader of the file must know): fields are stored in C order
// (nx, ny, nz) with z fastest, XDMF lists structured dimensions slowest first, and VTK-based
// readers make the fastest (last listed) axis their X. No description of the stored arrays can
// give VTK a fastest axis other than its X, so rather than copy data the grid is described
// exactly as stored and the axes are relabelled: viewer (X, Y, Z) = our (z, y, x), with true
// physical coordinates in metres. Polyline vertices, particle positions and vector components
// are listed in the same z, y, x order, so the whole scene shares that one frame. The file says
// so in an <Information Name="axes"> element.
//
// Readers: ParaView's "XDMF Reader" (XDMFReader, XDMF 2 library) and VisIt read everything.
// ParaView 5.11's Xdmf3ReaderS shows only the scalar fields: its VTK code asks an item's number
// type before evaluating it, so the HyperSlab, Function and X_Y_Z items (the no-copy vector,
// line and particle descriptions) come out empty there. Checked with pvpython in
// tests/io/xdmf_test.cpp.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/data_types.hpp"

namespace pf::xdmf {

// The dataset WriteHDF5 adds to a lines group for XDMF's Mixed topology (see polyline_topology).
inline constexpr const char* kTopologyDataset = "xdmf_topology";

// A scalar field dataset (nx, ny, nz), or a vector field dataset (3, nx, ny, nz) with the
// component slowest.
struct FieldDataset {
    std::string path;        // absolute dataset path in the HDF5 file
    Grid3 grid;              // dims, spacing and origin (m)
    int bytes = 8;           // bytes per stored sample: 4 (float32) or 8 (float64)
    bool is_vector = false;
};

// A lines group: vertices (N, 3) float32, the Mixed connectivity dataset, float32 vertex scalars.
struct LinesGroup {
    std::string path;  // absolute group path
    std::size_t vertices = 0;
    std::size_t cells = 0;  // lines with at least one vertex (polyline_cells)
    std::vector<std::string> vertex_scalars;
};

// A particles group: x, y, z and one dataset per attribute, all float64 of `count` values.
struct ParticlesGroup {
    std::string path;  // absolute group path
    std::size_t count = 0;
    std::vector<std::string> attributes;
};

struct Contents {
    std::string h5_name;  // the HDF5 file's name without folder: the pair stays movable together
    std::vector<FieldDataset> fields;
    std::vector<LinesGroup> lines;
    std::vector<ParticlesGroup> particles;
};

// The whole .xdmf document. Fields on one grid (same dims, spacing, origin) share one Grid;
// empty data (no samples, vertices or particles) gets no Grid, as readers reject zero sizes.
std::string document(const Contents& contents);

// XDMF's Polyline topology has one node count for all lines, so variable-length lines need a
// Mixed topology, whose connectivity lists per line: 2 (the polyline cell type), the line's vertex
// count, its vertex indices. Lines without vertices are left out (a zero-node cell is invalid).
// Size: 2 * polyline_cells(offsets) + vertex count.
std::vector<std::uint32_t> polyline_topology(const std::vector<std::uint32_t>& offsets);
std::size_t polyline_cells(const std::vector<std::uint32_t>& offsets);

}  // namespace pf::xdmf
