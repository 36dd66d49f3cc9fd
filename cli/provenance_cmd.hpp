// `plasmaflow provenance FILE`: what made an output (graph, parameters, inputs, software), and
// `plasmaflow reproduce FILE`: runs the embedded graph again and says whether the new output is
// identical to FILE, within tolerance (with the difference), or different.
#pragma once

#include <atomic>
#include <iosfwd>
#include <string>
#include <vector>

namespace pf {

class NodeRegistry;

// args[0] is the subcommand's name.
int cmd_provenance(const std::vector<std::string>& args, const NodeRegistry& registry, std::ostream& out,
                   std::ostream& err);
int cmd_reproduce(const std::vector<std::string>& args, const NodeRegistry& registry, std::ostream& out,
                  std::ostream& err, const std::atomic<bool>* cancel);

}  // namespace pf
