// `plasmaflow volume [FILE.h5] [-o out.png] ...`: the newcomer's quick path. Builds the
// ReadHDF5 -> VolumeRender -> WritePNG graph (the same as graphs/volume.json), picks the only or
// largest 3D dataset when none is named, renders it with the defaults from the data and prints
// which dataset and value range it chose. No file: the built-in synthetic wakefield.
#pragma once

#include <atomic>
#include <iosfwd>
#include <optional>
#include <string>
#include <vector>

#include "core/graph.hpp"
#include "core/node_type.hpp"

namespace pf {

extern const char* const kVolumeUsage;

// args: everything after "volume". Exit codes as run_cli's.
// The graph `plasmaflow view FILE` opens: the file's reader and a VolumeRender named "render".
std::optional<Graph> propose_view_graph(const std::string& file, std::ostream& out, std::ostream& err);

int cmd_volume(const std::vector<std::string>& args, const NodeRegistry& registry, std::ostream& out,
               std::ostream& err, const std::atomic<bool>* cancel);

}  // namespace pf
