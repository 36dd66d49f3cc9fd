// `plasmaflow volume [FILE.h5] [-o out.png] ...`: the newcomer's quick path. Builds the
// ReadHDF5 -> VolumeRender -> WritePNG graph (the same as graphs/volume.json), picks the only or
// largest 3D dataset when none is named, renders it with the defaults from the data and prints
// which dataset and value range it chose. No file: the built-in synthetic wakefield.
#pragma once

#include <atomic>
#include <iosfwd>
#include <string>
#include <vector>

#include "core/node_type.hpp"

namespace pf {

extern const char* const kVolumeUsage;

// args: everything after "volume". Exit codes as run_cli's.
int cmd_volume(const std::vector<std::string>& args, const NodeRegistry& registry, std::ostream& out,
               std::ostream& err, const std::atomic<bool>* cancel);

}  // namespace pf
