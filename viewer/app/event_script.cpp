#include "viewer/app/event_script.hpp"

#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>

namespace pf::viewer {

std::vector<ScriptCommand> load_event_script(const std::filesystem::path& file) {
    // verb -> the fewest arguments it takes
    static const std::map<std::string, std::size_t> kVerbs{
        {"frames", 1}, {"wait-idle", 0}, {"move", 1}, {"click", 1}, {"drag", 2}, {"key", 1}, {"type", 1},
        {"screenshot", 1}, {"picture", 1}, {"expect-picture-same", 1}, {"expect-picture-differs", 1},
        {"expect-node", 1}, {"expect-no-node", 1}, {"expect-link", 2}, {"expect-no-link", 2},
        {"expect-param", 2}, {"expect-state", 2}, {"quit", 0}, {"mark", 1}, {"mark-edit", 1}};
    std::ifstream in(file);
    if (!in) throw std::runtime_error("cannot read the event script " + file.string());
    std::vector<ScriptCommand> out;
    std::string text;
    for (int line = 1; std::getline(in, text); ++line) {
        const auto first = text.find_first_not_of(" \t");
        if (first == std::string::npos || text[first] == '#') continue;
        std::istringstream ss(text.substr(first));
        ScriptCommand c;
        c.line = line;
        ss >> c.verb;
        const auto verb_end = text.find(c.verb, first) + c.verb.size();
        c.rest = verb_end < text.size() ? text.substr(text.find_first_not_of(" \t", verb_end) == std::string::npos
                                                           ? text.size()
                                                           : text.find_first_not_of(" \t", verb_end))
                                        : std::string();
        for (std::string a; ss >> a;) c.args.push_back(a);
        auto it = kVerbs.find(c.verb);
        if (it == kVerbs.end())
            throw std::runtime_error(file.string() + ":" + std::to_string(line) + ": unknown command '" + c.verb + "'");
        if (c.args.size() < it->second)
            throw std::runtime_error(file.string() + ":" + std::to_string(line) + ": '" + c.verb + "' needs " +
                                     std::to_string(it->second) + " argument(s)");
        out.push_back(std::move(c));
    }
    return out;
}

}  // namespace pf::viewer
