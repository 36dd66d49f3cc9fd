#include "cli/provenance_cmd.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>
#include <ostream>

#include "cli/progress.hpp"
#include "cli/run_graph.hpp"
#include "core/atomic_file.hpp"
#include "core/errors.hpp"
#include "core/former_keys.hpp"
#include "core/graph_json.hpp"
#include "core/node_type.hpp"
#include "core/sha256.hpp"
#include "core/validate.hpp"
#include "io/provenance/output_compare.hpp"
#include "io/provenance/provenance_io.hpp"

namespace pf {

namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

// The record of `file`, parsed; prints the error and returns nullopt when there is none.
std::optional<json> load_record(const std::string& file, std::ostream& err, const char* cmd) {
    if (file.empty()) {
        err << "error: " << cmd << " needs a FILE (a PNG, HDF5, PLY, OBJ or OFF file plasmaflow wrote)\n";
        return std::nullopt;
    }
    std::string text;
    try {
        text = kernels::read_provenance(file);
    } catch (const UserError& e) {
        err << "error: " << cmd << ": " << e.format() << "\n";
        return std::nullopt;
    }
    if (text.empty()) {
        err << "error: " << cmd << ": " << file
            << ": no plasmaflow provenance record in this file (written by another program, or by plasmaflow "
               "before provenance was added)\n";
        return std::nullopt;
    }
    json r = json::parse(text, nullptr, false);
    if (r.is_discarded() || !r.is_object() || r.value("format", "") != kProvenanceFormat || !r.contains("graph")) {
        err << "error: " << cmd << ": " << file << ": the provenance record is malformed\n";
        return std::nullopt;
    }
    if (r.value("version", 0) != 1) {
        err << "error: " << cmd << ": " << file << ": provenance record version " << r.value("version", 0)
            << " is newer than this plasmaflow reads (1)\n";
        return std::nullopt;
    }
    return r;
}

// The record's graph, loaded (its input paths are absolute: graph_as_run), with the keys renamed
// since the record was made brought up to date (an older output's record uses the old ones).
LoadResult embedded_graph(const json& record, const NodeRegistry& registry) {
    LoadResult r = graph_from_json_text(record["graph"].dump(), fs::current_path());
    rename_former_keys(r.graph, registry);
    return r;
}

std::string str(const json& j, const char* key) {
    auto it = j.find(key);
    return it != j.end() && it->is_string() ? it->get<std::string>() : std::string();
}

// The parameters a graph sets to other values than their declared defaults, as "node.param = v".
std::vector<std::string> non_default_params(const Graph& g, const NodeRegistry& registry) {
    std::vector<std::string> out;
    for (const auto& n : g.nodes) {
        const NodeType* t = registry.find(n.type);
        for (const auto& [key, value] : n.params) {
            const ParamDecl* pd = t ? t->decl.find_param(key) : nullptr;
            if (pd && !is_empty(pd->default_value) && plain_to_string(pd->default_value) == plain_to_string(value))
                continue;
            out.push_back(n.id + "." + key + " = " + plain_to_string(value));
        }
    }
    return out;
}

void print_record(const json& r, const std::string& file, const NodeRegistry& registry, std::ostream& out) {
    const json by = r.value("written_by", json::object());
    const json run = r.value("run", json::object());
    out << file << "\n";
    out << "  written by   node '" << str(by, "node") << "' (" << str(by, "type") << ") as " << str(by, "file") << "\n";
    char wall[32] = "?";
    if (run.contains("wall_seconds") && run["wall_seconds"].is_number())
        std::snprintf(wall, sizeof wall, "%.2f", run["wall_seconds"].get<double>());
    out << "  run          started " << str(run, "start_time") << " on " << str(run, "host") << ", "
        << run.value("threads", 0) << " threads, file written " << wall << " s into the run";
    if (run.contains("iteration") && run["iteration"].is_number_integer())
        out << ", iteration " << run["iteration"].get<long long>();
    out << "\n";
    if (run.contains("command") && run["command"].is_array()) {
        std::string cmd;
        for (const auto& a : run["command"])
            if (a.is_string()) cmd += (cmd.empty() ? "" : " ") + a.get<std::string>();
        out << "  command      " << cmd << "\n";
    }
    if (!str(r, "graph_file").empty()) out << "  graph file   " << str(r, "graph_file") << "\n";
    LoadResult g = embedded_graph(r, registry);
    out << "  graph        " << g.graph.nodes.size() << " nodes, " << g.graph.links.size() << " links";
    const auto params = non_default_params(g.graph, registry);
    out << (params.empty() ? ", every parameter at its default\n" : "; parameters not at their defaults:\n");
    for (const auto& p : params) out << "                 " << p << "\n";
    const json inputs = r.value("inputs", json::array());
    if (inputs.empty()) out << "  inputs       none (the graph generates its data)\n";
    for (std::size_t i = 0; i < inputs.size(); ++i) {
        const json& f = inputs[i];
        out << (i == 0 ? "  inputs       " : "               ") << str(f, "path") << "\n";
        out << "                 " << human_bytes(f.value("size", std::size_t{0})) << ", modified " << str(f, "mtime")
            << ", read by '" << str(f, "node") << "'\n";
        out << "                 sha256 " << (f.contains("sha256") && f["sha256"].is_string() ? str(f, "sha256")
                                                                                              : std::string("not computed (--no-hash)"))
            << "\n";
    }
    const json sw = r.value("software", json::object());
    const json pf = sw.value("plasmaflow", json::object());
    out << "  software     plasmaflow " << str(pf, "version") << " (commit " << str(pf, "commit") << ")";
    if (!str(sw, "compiler").empty()) out << ", " << str(sw, "compiler");
    out << "\n";
    const json libraries = sw.value("libraries", json::object());
    for (const auto& [name, version] : libraries.items())
        out << "                 " << name << " " << (version.is_string() ? version.get<std::string>() : version.dump())
            << "\n";
}

}  // namespace

int cmd_provenance(const std::vector<std::string>& args, const NodeRegistry& registry, std::ostream& out,
                   std::ostream& err) {
    std::string file, graph_out;
    bool as_json = false;
    for (std::size_t i = 1; i < args.size(); ++i) {
        if (args[i] == "--json") {
            as_json = true;
        } else if (args[i] == "--graph" && i + 1 < args.size()) {
            graph_out = args[++i];
        } else if (!args[i].empty() && args[i][0] != '-' && file.empty()) {
            file = args[i];
        } else {
            err << "error: provenance: unexpected argument '" << args[i]
                << "'\nusage: plasmaflow provenance FILE [--json] [--graph OUT.json]\n";
            return kExitBadInput;
        }
    }
    auto r = load_record(file, err, "provenance");
    if (!r) return kExitBadInput;
    if (!graph_out.empty()) {
        // The embedded graph as a graph file: edit it, or run it with `plasmaflow run`.
        LoadResult g = embedded_graph(*r, registry);
        try {
            save_graph_file(g.graph, graph_out);
        } catch (const UserError& e) {
            err << "error: provenance: --graph: " << e.format() << "\n";
            return kExitBadInput;
        }
    }
    if (as_json)
        out << r->dump(2) << "\n";
    else
        print_record(*r, file, registry, out);
    if (!graph_out.empty()) out << "graph written to " << graph_out << "\n";
    return kExitOk;
}

int cmd_reproduce(const std::vector<std::string>& args, const NodeRegistry& registry, std::ostream& out,
                  std::ostream& err, const std::atomic<bool>* cancel) {
    std::string file;
    RunArgs run;
    run.out_dir = "reproduced";
    run.command = args;
    run.command.insert(run.command.begin(), "plasmaflow");
    bool threads_given = false;
    for (std::size_t i = 1; i < args.size(); ++i) {
        if (args[i] == "--out" && i + 1 < args.size()) {
            run.out_dir = args[++i];
        } else if (args[i] == "--threads" && i + 1 < args.size()) {
            const std::string& v = args[++i];
            char* end = nullptr;
            const long n = std::strtol(v.c_str(), &end, 10);
            if (end == v.c_str() || *end || n < 1 || n > 4096) {
                err << "error: reproduce: --threads needs a positive integer, got '" << v << "'\n";
                return kExitBadInput;
            }
            run.threads = static_cast<int>(n);
            threads_given = true;
        } else if (!args[i].empty() && args[i][0] != '-' && file.empty()) {
            file = args[i];
        } else {
            err << "error: reproduce: unexpected argument '" << args[i]
                << "'\nusage: plasmaflow reproduce FILE [--out DIR] [--threads N]\n";
            return kExitBadInput;
        }
    }
    auto r = load_record(file, err, "reproduce");
    if (!r) return kExitBadInput;
    const json by = r->value("written_by", json::object());
    const json rec_run = r->value("run", json::object());
    const std::string writer = str(by, "node");

    // The inputs: present, and the same content (by SHA-256) as when the file was written.
    int changed = 0;
    const json inputs = r->value("inputs", json::array());
    for (const auto& f : inputs) {
        const std::string path = str(f, "path");
        std::error_code ec;
        if (!fs::is_regular_file(path, ec)) {
            err << "error: reproduce: " << file << ": input file " << path << " (read by node '" << str(f, "node")
                << "') is missing\n";
            return kExitBadInput;
        }
        if (!f.contains("sha256") || !f["sha256"].is_string()) {
            err << "warning: " << path << ": not hashed when " << file << " was written (--no-hash); not checked\n";
            continue;
        }
        std::string now;
        try {
            now = sha256_of_file(path, [cancel] { return cancel && cancel->load(); });
        } catch (const std::exception& e) {
            err << "error: reproduce: " << e.what() << "\n";
            return kExitBadInput;
        }
        if (now != f["sha256"].get<std::string>()) {
            ++changed;
            err << "warning: input file " << path << " (read by node '" << str(f, "node") << "') has changed since "
                << file << " was written: sha256 " << now.substr(0, 16) << "... now, "
                << f["sha256"].get<std::string>().substr(0, 16) << "... then\n";
        }
    }

    LoadResult loaded = embedded_graph(*r, registry);
    Problems problems = loaded.problems;
    NodeInstance* w = loaded.graph.find(writer);
    if (!w) problems.push_back(Problem{writer, {}, {}, "the record names writer node '" + writer + "', not in its graph"});
    if (problems.empty()) {
        Problems v = validate_graph(loaded.graph, registry);
        problems.insert(problems.end(), v.begin(), v.end());
    }
    if (!problems.empty()) {
        for (const auto& p : problems) err << "error: reproduce: " << file << ": embedded graph: " << p.format() << "\n";
        return kExitBadInput;
    }
    // The new file lands in --out under the name it had in its own run's output folder.
    fs::path rel = str(by, "file");
    if (rel.empty() || rel.is_absolute()) rel = fs::path(file).filename();
    const fs::path fresh = fs::absolute(run.out_dir) / rel;
    std::error_code ec;
    if (fs::weakly_canonical(fresh, ec) == fs::weakly_canonical(fs::absolute(file), ec)) {
        err << "error: reproduce: the reproduction would replace " << file << " itself; choose another --out\n";
        return kExitBadInput;
    }
    w->params["file"] = rel.string();
    run.targets = {writer};
    if (!threads_given) run.threads = rec_run.value("threads", 0);
    if (rec_run.contains("iteration") && rec_run["iteration"].is_number_integer())
        run.iteration = rec_run["iteration"].get<std::int64_t>();
    run.graph = str(*r, "graph_file");
    out << "reproducing " << file << ": node '" << writer << "' and its " << "ancestors, " << run.threads
        << " threads, into " << fresh.string() << "\n";
    OutputCache cache(std::size_t{2048} << 20);
    const int code = run_once(run, loaded.graph, registry, out, err, cancel, cache);
    if (code != kExitOk) return code;
    kernels::Comparison c;
    try {
        c = kernels::compare_outputs(file, fresh);
    } catch (const UserError& e) {
        err << "error: reproduce: " << e.format() << "\n";
        return kExitBadInput;
    }
    out << "reproduction: " << kernels::agreement_name(c.agreement) << " (" << c.detail << ")";
    if (changed > 0) out << "; " << changed << " input file(s) changed since";
    out << "\n";
    return c.agreement == kernels::Agreement::Different ? kExitNodeFailed : kExitOk;
}

}  // namespace pf
