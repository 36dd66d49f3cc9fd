#include "cli/cli.hpp"

#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <algorithm>
#include <chrono>
#include <optional>

#include "cli/edit.hpp"
#include "cli/node_docs.hpp"
#include "cli/progress.hpp"
#include "cli/provenance_cmd.hpp"
#include "cli/run_graph.hpp"
#include "cli/volume.hpp"
#include "core/atomic_file.hpp"
#include "core/executor.hpp"
#include "core/former_keys.hpp"
#include "core/graph_json.hpp"
#include "core/subgraph.hpp"
#include "core/validate.hpp"
#include "nodes/register_all_nodes.hpp"
#include "kernels/fft/fft.hpp"
#include "nodes/common/opencl_node.hpp"

#include <nlohmann/json.hpp>
#include "io/openpmd/openpmd.hpp"
#include "nodes/common/process_caches.hpp"
#include "nodes/common/software_versions.hpp"
#include "core/settings.hpp"



namespace pf {

namespace {

namespace fs = std::filesystem;

constexpr int kOk = kExitOk;
constexpr int kNodeFailed = kExitNodeFailed;
constexpr int kBadInput = kExitBadInput;

const char* kUsage =
    "usage:\n"
    "  plasmaflow run GRAPH.json [--set NODE.PARAM=VALUE ...] [--out DIR] [--report FILE]\n"
    "                 [--threads N] [--output NODE ...] [--cache-mb MB] [--iterations A:B:S] [--no-hash]\n"
    "                 [--allow-writes-anywhere] [--no-requests] [--preview NODE=F ...] [--memory-limit SIZE]\n"
    "  plasmaflow validate GRAPH.json [--set NODE.PARAM=VALUE ...] [--memory-limit SIZE]\n"
    "  plasmaflow nodes [--markdown]\n"
    "  plasmaflow wisdom GRAPH.json [--set NODE.PARAM=VALUE ...]   (measure the FFT plans of GRAPH's grids once,\n"
    "                 kept in ~/.cache/plasmaflow or $PLASMAFLOW_FFTW_WISDOM with the free-space potentials'\n"
    "                 kernel spectra: later runs' transforms are faster and their kernels are read, not computed)\n"
    "  plasmaflow devices [--json]   (the OpenCL devices the backend=opencl/auto nodes can use)\n"
    "  plasmaflow settings [--json]  (the environment variables plasmaflow reads, their values now and defaults)\n"
    "  plasmaflow inspect FILE|FOLDER|PATTERN   (an openPMD series: iterations, times, meshes, species)\n"
    "  plasmaflow provenance FILE [--json] [--graph OUT.json]   (what made an output: graph, inputs, software)\n"
    "  plasmaflow reproduce FILE [--out DIR] [--threads N]      (rerun it and compare with FILE)\n"
    "--iterations A:B:S runs the graph once per iteration A, A+S, ... <= B, setting select_by=iteration and\n"
    "  iteration=N on every openPMD reader (nodes with those parameters); outputs of iteration N go to\n"
    "  DIR/iteration_N/ (DIR from --out), a report to FILE with _iteration_N before its extension; the\n"
    "  cache is shared, so nodes that do not depend on the iteration run once\n"
    "  plasmaflow edit [GRAPH.json] | view [FILE.h5|SERIES]   (the node editor; see edit --help)\n"
    "  plasmaflow volume [FILE.h5] [-o OUT.png] [--dataset D] [--size WxH] ...   (see volume --help)\n"
    "writers write only inside --out (absolute paths, .. and symlinks leaving it are refused, exit 2);\n"
    "  --allow-writes-anywhere lifts that\n"
    "--no-hash: list the input files in the outputs' provenance without their SHA-256 (which is computed\n"
    "  while the file is read, on a thread of its own)\n"
    "--preview NODE=F asks NODE's field outputs for samples about F times their full spacing apart (F >= 1;\n"
    "  a reader before it reads only those); --no-requests runs every node on the whole of its inputs\n"
    "  (no data requests upstream: the reference the benchmarks compare with)\n"
    "--memory-limit SIZE: a run whose planned peak memory (every node's outputs and working memory, from\n"
    "  the grids before anything runs) exceeds SIZE is refused (exit 2); SIZE is 16G, 512M, 50% (of\n"
    "  physical memory) or none; the default is 80% of physical memory (or of the cgroup's limit)\n"
    "exit codes: 0 ok, 1 a node failed (reproduce: the output differs), 2 bad graph or bad command line,\n"
    "  130 cancelled (Ctrl-C, SIGTERM)\n";


// Parses the arguments after the subcommand; returns an error text on failure.
std::optional<std::string> parse_run_args(const std::vector<std::string>& a, std::size_t start, RunArgs& r,
                                          bool allow_run_options) {
    for (std::size_t i = start; i < a.size(); ++i) {
        const std::string& s = a[i];
        auto value = [&](const char* name) -> std::optional<std::string> {
            if (i + 1 >= a.size()) return std::nullopt;
            (void)name;
            return a[++i];
        };
        auto need = [&](const char* name) -> std::string { return std::string(name) + " needs a value"; };
        if (s == "--set") {
            auto v = value("--set");
            if (!v) return need("--set");
            r.sets.push_back(*v);
        } else if (allow_run_options && s == "--out") {
            auto v = value("--out");
            if (!v) return need("--out");
            if (v->empty()) return std::string("--out needs a folder (an empty one was given)");
            r.out_dir = *v;
        } else if (allow_run_options && s == "--report") {
            auto v = value("--report");
            if (!v) return need("--report");
            r.report = *v;
        } else if (allow_run_options && s == "--output") {
            auto v = value("--output");
            if (!v) return need("--output");
            r.targets.push_back(*v);
        } else if (allow_run_options && s == "--no-hash") {
            r.hash_inputs = false;
        } else if (allow_run_options && s == "--allow-writes-anywhere") {
            r.writes_anywhere = true;
        } else if (s == "--memory-limit") {
            auto v = value("--memory-limit");
            if (!v) return need("--memory-limit");
            auto limit = parse_memory_limit(*v);
            if (!limit)
                return "--memory-limit needs a size (16G, 512M, 2T, bytes), a share of physical memory (50%) or none, "
                       "got '" + *v + "'";
            r.memory_limit = *limit;
        } else if (allow_run_options && s == "--no-requests") {
            r.requests = false;
        } else if (allow_run_options && s == "--preview") {
            auto v = value("--preview");
            if (!v) return need("--preview");
            const auto eq = v->find('=');
            double f = 0;
            std::size_t used = 0;
            try {
                if (eq != std::string::npos && eq > 0) f = std::stod(v->substr(eq + 1), &used);
            } catch (const std::exception&) {
                used = 0;
            }
            if (eq == std::string::npos || eq == 0 || used == 0 || used != v->size() - eq - 1 || !(f >= 1.0) || f > 1e6)
                return "--preview needs NODE=F with a factor F >= 1 (e.g. read=4), got '" + *v + "'";
            r.previews[v->substr(0, eq)] = f;
        } else if (allow_run_options && s == "--iterations") {
            auto v = value("--iterations");
            if (!v) return need("--iterations");
            auto its = parse_iterations(*v);
            if (!its) return "--iterations needs A:B:S with 0 <= A <= B and S > 0 (e.g. 100:500:100), got '" + *v + "'";
            r.iterations = *its;
        } else if (allow_run_options && (s == "--threads" || s == "--cache-mb")) {
            auto v = value(s.c_str());
            if (!v) return need(s.c_str());
            try {
                std::size_t used = 0;
                long long n = std::stoll(*v, &used);
                if (used != v->size() || n < (s == "--threads" ? 1 : 0) || n > (1ll << 40)) throw std::out_of_range("");
                if (s == "--threads")
                    r.threads = static_cast<int>(std::min<long long>(n, 4096));
                else
                    r.cache_mb = static_cast<std::size_t>(n);
            } catch (const std::exception&) {
                return s + " needs a positive integer, got '" + *v + "'";
            }
        } else if (!s.empty() && s[0] == '-') {
            return "unknown option '" + s + "'";
        } else if (r.graph.empty()) {
            r.graph = s;
        } else {
            return "unexpected argument '" + s + "'";
        }
    }
    if (r.graph.empty()) return std::string("missing GRAPH.json");
    return std::nullopt;
}

// Whether `text` is a number too large (or too small, as 1e-999 is not) for a double.
bool out_of_double_range(const std::string& text) {
    errno = 0;
    char* end = nullptr;
    const double d = std::strtod(text.c_str(), &end);
    return end != text.c_str() && *end == '\0' && errno == ERANGE && std::isinf(d);
}

// Applies `--set node.param=value`. A value for a path parameter typed on the command line is
// relative to the current folder, so it is made absolute here (graph-file paths stay relative).
Problems apply_sets(Graph& g, const NodeRegistry& registry, const std::vector<std::string>& sets,
                    std::vector<std::string>& warnings) {
    Problems problems;
    for (const auto& s : sets) {
        auto eq = s.find('=');
        auto target = eq == std::string::npos ? std::nullopt : parse_endpoint(s.substr(0, eq));
        if (!target) {
            problems.push_back(Problem{{}, {}, {}, "--set '" + s + "': expected NODE.PARAM=VALUE"});
            continue;
        }
        NodeInstance* n = g.find(target->node);
        if (!n) {
            problems.push_back(Problem{target->node, {}, {}, "--set '" + s + "': no node '" + target->node + "' in the graph"});
            continue;
        }
        const NodeType* type = registry.find(n->type);
        const ParamDecl* pd = type ? type->decl.find_param_by_any_key(target->key) : nullptr;
        if (!pd) {
            std::string list;
            if (type)
                for (const auto& p : type->decl.params) list += (list.empty() ? "" : ", ") + p.key;
            problems.push_back(Problem{n->id, target->key, {},
                                       "--set '" + s + "': " + n->type + " has no parameter '" + target->key + "'" +
                                           (list.empty() ? "" : " (parameters: " + list + ")")});
            continue;
        }
        if (pd->key != target->key)
            warnings.push_back("--set '" + s + "': " + n->type + "'s '" + target->key + "' is now '" + pd->key +
                               "'; the old key still works");
        std::string text = s.substr(eq + 1);
        Value v;
        if (pd->type == ValueType::String || pd->type == ValueType::Enum || pd->type == ValueType::FilePath) {
            Value parsed = parse_param_literal(text);
            v = std::holds_alternative<std::string>(parsed) ? parsed : Value{text};
            if (pd->type == ValueType::FilePath && pd->file_role == FileRole::Input) {
                const std::string& p = std::get<std::string>(v);
                if (!p.empty() && fs::path(p).is_relative()) v = fs::absolute(p).lexically_normal().string();
            }
        } else {
            v = parse_param_literal(text);
            if (std::holds_alternative<std::string>(v) && out_of_double_range(text)) {
                problems.push_back(Problem{n->id, pd->key, {},
                                           "--set '" + s + "': " + text +
                                               " is out of the range of a double (about 1.8e308)"});
                continue;
            }
        }
        n->params[pd->key] = v;
    }
    return problems;
}

void print_problems(std::ostream& err, const std::string& file, const Problems& problems) {
    for (const auto& p : problems) err << "error: " << file << ": " << p.format() << "\n";
}

// Loads the graph file, dissolves its groups (what runs, what validation checks and what the
// provenance records is the flattened graph), applies --set to it, so that "group__inner.param"
// works, and validates. `node_pointers`: where each flattened node is in the file, for messages.
std::optional<Graph> load_for_cli(const RunArgs& r, const NodeRegistry& registry, std::ostream& err,
                                  std::vector<std::string>* node_pointers = nullptr) {
    LoadResult loaded = load_graph_file(r.graph);
    for (const std::string& w : rename_former_keys(loaded.graph, registry)) err << "warning: " << r.graph << ": " << w << "\n";
    Problems problems = loaded.problems;
    Problems flatten_problems;
    std::vector<std::string> pointers;  // empty: the flattened graph is the file's, node for node
    Graph graph;
    if (has_subgraphs(loaded.graph)) {
        graph = flatten_subgraphs(loaded.graph, flatten_problems);
        pointers = flattened_node_pointers(loaded.graph);
    } else {
        graph = std::move(loaded.graph);  // no copy of a graph of 10^6 nodes for nothing
    }
    // A graph that did not load holds only part of its groups: their faults would be noise.
    if (loaded.ok()) problems.insert(problems.end(), flatten_problems.begin(), flatten_problems.end());
    std::vector<std::string> set_warnings;
    Problems set_problems = apply_sets(graph, registry, r.sets, set_warnings);
    for (const std::string& w : set_warnings) err << "warning: " << w << "\n";
    problems.insert(problems.end(), set_problems.begin(), set_problems.end());
    if (loaded.ok() && flatten_problems.empty()) {
        Problems v = validate_graph(graph, registry);
        point_into_file(v, pointers);
        problems.insert(problems.end(), v.begin(), v.end());
    }
    if (!problems.empty()) {
        print_problems(err, r.graph, problems);
        return std::nullopt;
    }
    if (node_pointers) *node_pointers = std::move(pointers);
    return graph;
}

int cmd_validate(const RunArgs& r, const NodeRegistry& registry, std::ostream& out, std::ostream& err) {
    auto g = load_for_cli(r, registry, err);
    if (!g) return kBadInput;
    // What only the files' metadata tells (a dimension through a Crop), as a run would find it.
    if (Problems p = describe_graph(*g, registry); !p.empty()) {
        print_problems(err, r.graph, p);
        return kBadInput;
    }
    RunOptions options;
    options.memory_limit = r.memory_limit;
    options.communicator = r.communicator;  // under mpirun: the plan of each rank's pieces
    MemoryPlan plan;
    try {
        plan = plan_memory(*g, registry, options);
    } catch (const UserError& e) {
        err << "error: " << r.graph << ": " << e.format() << "\n";
        return kBadInput;
    }
    if (plan.over()) {
        const NodeMemory& n = plan.nodes[plan.largest];
        err << "error: " << r.graph << ": node '" << n.id << "' (" << n.type << "): " << plan.refusal() << "\n";
        return kBadInput;
    }
    out << "ok: " << r.graph << ": " << g->nodes.size() << " nodes, " << g->links.size() << " links; planned peak memory "
        << bytes_text(plan.peak()) << (plan.limit ? " of the " + bytes_text(plan.limit) + " limit" : std::string(" (no limit)"))
        << "\n";
    return kOk;
}

void print_summary(const RunResult& result, std::ostream& out) {
    for (const auto& n : result.nodes) {
        for (const auto& [port, v] : n.outputs) {
            if (!natural_type(v)) continue;  // data objects are summarised by size in the log
            out << "  " << n.id << "." << port << " = " << plain_to_string(v) << "\n";
        }
    }
}

// Whether a node is an iteration-selecting reader: it has an integer `iteration` parameter and
// a `select_by` enum offering "iteration" (the openPMD readers' convention; core knows no node).
bool selects_iterations(const NodeDecl& d) {
    const ParamDecl* it = d.find_param("iteration");
    const ParamDecl* by = d.find_param("select_by");
    return it && by && it->type == ValueType::Integer && by->type == ValueType::Enum &&
           std::find(by->options.begin(), by->options.end(), "iteration") != by->options.end();
}

// backend=auto on a machine without an OpenCL GPU ran on the CPU: one line says so (the nodes
// themselves stay silent, so a run of many such nodes gets one notice, not one per node).
void note_auto_backend(const Graph& g, const RunResult& result, const NodeRegistry& registry, std::ostream& err) {
    for (const auto& n : result.nodes) {
        if (n.status != NodeStatus::Computed) continue;
        const NodeType* t = registry.find(n.type);
        if (!t || !t->decl.find_param(opencl::kBackendParam)) continue;
        std::string backend = "auto";
        if (const NodeInstance* inst = g.find(n.id))
            if (auto it = inst->params.find(opencl::kBackendParam); it != inst->params.end())
                if (const auto* s = std::get_if<std::string>(&it->second)) backend = *s;
        if (backend != "auto") continue;
        if (!opencl::find_device("", true)) err << "note: " << opencl::auto_fallback_notice() << "\n";
        return;
    }
}

int cmd_run(const RunArgs& r, const NodeRegistry& registry, std::ostream& out, std::ostream& err,
            const std::atomic<bool>* cancel) {
    std::vector<std::string> node_pointers;
    auto g = load_for_cli(r, registry, err, &node_pointers);
    if (!g) return kBadInput;
    for (const auto& t : r.targets)
        if (!g->find(t)) {
            err << "error: --output '" << t << "': no node '" << t << "' in " << r.graph << "\n";
            return kBadInput;
        }
    // Writers stay inside --out: every offending parameter is named before anything runs.
    if (!r.writes_anywhere) {
        Problems outside =
            check_output_paths(*g, registry, r.out_dir, g->ancestors_of(r.targets.empty() ? g->sinks() : r.targets));
        point_into_file(outside, node_pointers);
        if (!outside.empty()) {
            print_problems(err, r.graph, outside);
            return kBadInput;
        }
    }
    // A report that cannot be written is found now, not after the whole run.
    if (!r.report.empty() && fs::is_directory(r.report)) {
        err << "error: --report " << r.report << ": is a folder; name a file (e.g. " << (fs::path(r.report) / "report.json").string()
            << ")\n";
        return kBadInput;
    }
    // Temporaries a killed earlier run left behind (SIGKILL mid-write) would stay forever.
    for (const auto& stale : remove_stale_temporaries(r.out_dir))
        err << "removed " << stale.string() << ": a temporary file of a process that no longer runs\n";
    OutputCache cache(r.cache_mb << 20);
    if (r.iterations.empty()) return run_once(r, *g, registry, out, err, cancel, cache);
    std::vector<NodeInstance*> readers;
    for (auto& n : g->nodes)
        if (const NodeType* t = registry.find(n.type); t && selects_iterations(t->decl)) readers.push_back(&n);
    if (readers.empty()) {
        err << "error: --iterations: " << r.graph
            << " has no openPMD reader (a node with parameters select_by and iteration)\n";
        return kBadInput;
    }
    int worst = kOk;
    for (std::int64_t n : r.iterations) {
        if (cancel && cancel->load()) break;
        for (NodeInstance* node : readers) {
            node->params["select_by"] = std::string("iteration");
            node->params["iteration"] = n;
        }
        RunArgs one = r;
        one.iteration = n;
        one.out_dir = (fs::path(r.out_dir) / ("iteration_" + std::to_string(n))).string();
        if (!r.report.empty()) {
            const fs::path rp(r.report);
            one.report = (rp.parent_path() / (rp.stem().string() + "_iteration_" + std::to_string(n) +
                                              rp.extension().string()))
                             .string();
        }
        out << "iteration " << n << ":\n";
        worst = std::max(worst, run_once(one, *g, registry, out, err, cancel, cache));
    }
    return worst;
}

// plasmaflow wisdom GRAPH.json [--set ...]: runs the graph's FFT nodes (every node with an
// fft_effort parameter) and what they need, with fft_effort=measure, so that FFTW measures the
// plans of their transforms and keeps them as wisdom (fft.hpp: wisdom_path). Later runs of the same
// grids use that wisdom even with the default fft_effort=estimate (FFTW serves an estimate request
// from measured wisdom), and planning costs them nothing. A free-space potential run with measure
// also keeps its kernel spectrum there (kernels/fft/kept_kernel.hpp), which later runs read
// instead of computing. Once per machine and grid size.
int cmd_wisdom(const std::vector<std::string>& args, const NodeRegistry& registry, std::ostream& out,
               std::ostream& err, const std::atomic<bool>* cancel) {
    RunArgs r;
    if (auto e = parse_run_args(args, 1, r, false)) {
        err << "error: wisdom: " << *e << "\n" << kUsage;
        return kBadInput;
    }
    auto g = load_for_cli(r, registry, err);
    if (!g) return kBadInput;
    constexpr const char* kEffort = "fft_effort";
    std::vector<std::string> fft_nodes;
    for (auto& n : g->nodes)
        if (const NodeType* t = registry.find(n.type); t && t->decl.find_param(kEffort)) {
            n.params[kEffort] = std::string("measure");
            fft_nodes.push_back(n.id);
        }
    if (fft_nodes.empty()) {
        err << "error: wisdom: " << r.graph << " has no node with an " << kEffort << " parameter (no FFT to plan)\n";
        return kBadInput;
    }
    RunOptions opt;
    opt.targets = fft_nodes;
    opt.cancel = cancel;
    opt.memory_limit = r.memory_limit;
    opt.output_dir = fs::temp_directory_path();  // the FFT nodes' ancestors write nothing
    const auto t0 = std::chrono::steady_clock::now();
    RunResult result;
    try {
        result = Executor(registry).run(*g, opt);
    } catch (const UserError& e) {
        err << "error: " << r.graph << ": " << e.format() << "\n";
        return kBadInput;
    }
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (!result.ok()) {
        for (const auto& n : result.nodes)
            if (!n.error.empty()) err << "error: " << n.error << "\n";
        return kNodeFailed;
    }
    out << "measured the FFT plans of";
    for (const auto& id : fft_nodes) out << " " << id;
    char line[64];
    std::snprintf(line, sizeof line, " in %.1f s\n", seconds);
    out << line;
    for (const Precision p : {Precision::Float32, Precision::Float64}) {
        std::error_code ec;
        if (const auto path = fft::wisdom_path(p); !path.empty() && fs::exists(path, ec)) out << "wisdom: " << path.string() << "\n";
    }
    std::size_t kernels = 0;
    std::error_code ec;
    if (const auto path = fft::wisdom_path(Precision::Float32); !path.empty())
        for (const auto& e : fs::directory_iterator(path.parent_path(), ec))
            kernels += e.path().filename().string().rfind("kernel-", 0) == 0 && e.path().extension() == ".bin";
    if (kernels) out << "kernel spectra kept there: " << kernels << " (free-space potentials read them instead of computing them)\n";
    out << "later runs of these grids use it, with fft_effort estimate too\n";
    return kOk;
}

int cmd_inspect(const std::vector<std::string>& args, std::ostream& out, std::ostream& err) {
    if (args.size() != 2) {
        err << "error: inspect needs one FILE, FOLDER or PATTERN\n" << kUsage;
        return kBadInput;
    }
    try {
        out << opmd::inspect_text(args[1]);
        return kOk;
    } catch (const UserError& e) {
        err << "error: inspect: " << e.format() << "\n";
        return kNodeFailed;
    }
}

}  // namespace

std::optional<std::vector<std::int64_t>> parse_iterations(const std::string& text) {
    std::vector<long long> parts;
    std::size_t start = 0;
    while (true) {
        const auto colon = text.find(':', start);
        const std::string piece = text.substr(start, colon == std::string::npos ? std::string::npos : colon - start);
        try {
            std::size_t used = 0;
            parts.push_back(std::stoll(piece, &used));
            if (used != piece.size()) return std::nullopt;
        } catch (const std::exception&) {
            return std::nullopt;
        }
        if (colon == std::string::npos) break;
        start = colon + 1;
    }
    if (parts.size() > 3) return std::nullopt;
    const long long a = parts[0], b = parts.size() > 1 ? parts[1] : a, step = parts.size() > 2 ? parts[2] : 1;
    if (a < 0 || b < a || step <= 0 || (b - a) / step > 100000) return std::nullopt;
    std::vector<std::int64_t> out;
    for (long long n = a; n <= b; n += step) out.push_back(n);
    return out;
}

RunProvenance make_run_provenance(const Graph& graph, const NodeRegistry& registry, const RunArgs& r) {
    RunProvenance p = describe_run(graph, registry,
                                   r.graph.empty() ? std::string() : fs::absolute(r.graph).lexically_normal().string(),
                                   r.command, r.threads);
    p.iteration = r.iteration;
    p.hash_inputs = r.hash_inputs;
    p.software_json = software_versions_json;
    return p;
}

// Rank 0's report with each rank's nodes (status, seconds, whether they ran on slabs) under "ranks".
std::string with_rank_reports(const std::string& report, const std::vector<std::string>& ranks) {
    auto j = nlohmann::ordered_json::parse(report);
    auto all = nlohmann::ordered_json::array();
    for (std::size_t k = 0; k < ranks.size(); ++k) {
        const auto one = nlohmann::ordered_json::parse(ranks[k]);
        auto nodes = nlohmann::ordered_json::array();
        for (const auto& n : one["nodes"])
            nodes.push_back({{"id", n["id"]}, {"status", n["status"]}, {"wall_seconds", n["wall_seconds"]},
                             {"distributed", n.value("distributed", false)}});
        all.push_back({{"rank", k}, {"wall_seconds", one["wall_seconds"]}, {"nodes", nodes}});
    }
    j["ranks"] = all;
    return j.dump(2);
}

int run_once(const RunArgs& r, const Graph& graph, const NodeRegistry& registry, std::ostream& out,
             std::ostream& err, const std::atomic<bool>* cancel, OutputCache& cache) {
    const Graph* g = &graph;
    const RunProvenance provenance = make_run_provenance(graph, registry, r);
    const bool live = ::isatty(STDERR_FILENO) && &err == &std::cerr;
    RunResult result;
    {
        TerminalProgress progress(err, live);
        RunOptions opt;
        opt.targets = r.targets;
        opt.threads = r.threads;
        opt.output_dir = fs::absolute(r.out_dir);
        opt.cancel = cancel;
        opt.observer = &progress;
        opt.cache = &cache;
        opt.provenance = &provenance;
        opt.writes_anywhere = r.writes_anywhere;
        opt.use_requests = r.requests;
        opt.output_coarsening = r.previews;
        opt.memory_limit = r.memory_limit;
        opt.communicator = r.communicator;
        for (const auto& [id, f] : r.previews)
            if (!g->find(id)) {
                err << "error: " << r.graph << ": --preview: no node '" << id << "' in the graph\n";
                return kExitBadInput;
            }
        try {
            result = Executor(registry).run(*g, opt);
        } catch (const UserError& e) {
            err << "error: " << r.graph << ": " << e.format() << "\n";
            return kExitBadInput;
        }
    }
    note_auto_backend(*g, result, registry, err);
    for (auto& k : node::process_caches()) result.kept.push_back(std::move(k));
    for (const auto& n : result.nodes)
        if (!n.error.empty() && n.status != NodeStatus::Failed) err << "error: " << n.error << "\n";
    const bool ranks = r.communicator && r.communicator->distributed();
    // MPI runs: every rank's timings in rank 0's report (every rank takes part in the gather).
    const std::vector<std::string> rank_reports =
        ranks && !r.report.empty() ? r.communicator->allgather(run_report_json(result)) : std::vector<std::string>{};
    if (!r.report.empty() && (!ranks || r.communicator->rank() == 0)) {
        try {
            const std::string text = ranks ? with_rank_reports(run_report_json(result), rank_reports) : run_report_json(result);
            write_file_atomically(r.report, [&](const fs::path& tmp) {
                std::ofstream f(tmp, std::ios::binary);
                f << text;
                if (!f) throw UserError(ErrorCode::WriteFailed, "cannot write the run report", {{}, {}, {}, tmp.string(), {}});
            });
        } catch (const UserError& e) {
            err << "error: --report: " << e.format() << "\n";
            return kExitBadInput;
        }
    }
    print_summary(result, out);
    char t[64];
    std::snprintf(t, sizeof t, "%.2f s", result.wall_seconds);
    if (result.ok()) {
        out << "done in " << t << ": " << result.count(NodeStatus::Computed) << " computed, "
            << result.count(NodeStatus::Cached) << " from cache; outputs in " << fs::absolute(r.out_dir).string() << "\n";
        return kExitOk;
    }
    if (result.count(NodeStatus::Failed) == 0 && result.count(NodeStatus::Cancelled) > 0) {
        // Not a failure: the user stopped it (Ctrl-C, SIGTERM). 130 as shells report SIGINT.
        err << "cancelled after " << t << ": " << result.count(NodeStatus::Cancelled) << " node(s) cancelled, "
            << result.count(NodeStatus::Computed) + result.count(NodeStatus::Cached) << " finished\n";
        return kExitCancelled;
    }
    err << "failed after " << t << ": " << result.count(NodeStatus::Failed) << " failed, "
        << result.count(NodeStatus::Skipped) << " skipped, " << result.count(NodeStatus::Cancelled) << " cancelled\n";
    return kExitNodeFailed;
}

// The OpenCL devices: what `device` and $PLASMAFLOW_OPENCL_DEVICE can name, and which one `auto`
// would take. No device is not an error (exit 0): the CPU backend needs none.
int cmd_devices(const std::vector<std::string>& args, std::ostream& out, std::ostream& err) {
    bool as_json = false;
    for (std::size_t i = 1; i < args.size(); ++i) {
        if (args[i] == "--json") {
            as_json = true;
        } else {
            err << "error: devices: unknown option '" << args[i] << "'\n" << kUsage;
            return kBadInput;
        }
    }
    std::string problem;
    const auto devices = opencl::list_devices(&problem);
    std::unique_ptr<opencl::DeviceInfo> chosen;
    try {
        chosen = opencl::find_device("", true);
    } catch (const opencl::Error& e) {
        err << "error: $PLASMAFLOW_OPENCL_DEVICE: " << e.what() << "\n";
        return kBadInput;
    }
    const auto mib = [](std::uint64_t b) { return std::to_string(b / (1024 * 1024)) + " MiB"; };
    if (as_json) {
        nlohmann::json j = nlohmann::json::array();
        for (const auto& d : devices)
            j.push_back({{"id", std::to_string(d.platform_index) + ":" + std::to_string(d.device_index)},
                         {"platform", d.platform},
                         {"device", d.name},
                         {"type", d.type},
                         {"version", d.version},
                         {"compute_units", d.compute_units},
                         {"global_memory_bytes", d.global_memory},
                         {"max_allocation_bytes", d.max_allocation},
                         {"fp64", d.fp64},
                         {"auto", chosen && chosen->platform_index == d.platform_index &&
                                      chosen->device_index == d.device_index}});
        out << nlohmann::json{{"devices", j}, {"problem", problem}}.dump(2) << "\n";
        return kOk;
    }
    if (devices.empty()) {
        out << "no OpenCL device: " << problem << "\n";
        return kOk;
    }
    out << "id   type  platform / device                                                      memory      max alloc   "
           "fp64  units\n";
    for (const auto& d : devices) {
        std::string name = d.platform + " / " + d.name;
        if (name.size() > 70) name = name.substr(0, 67) + "...";
        char line[256];
        std::snprintf(line, sizeof line, "%zu:%-2zu %-5s %-70s %-11s %-11s %-5s %zu\n", d.platform_index,
                      d.device_index, d.type.c_str(), name.c_str(), mib(d.global_memory).c_str(),
                      mib(d.max_allocation).c_str(), d.fp64 ? "yes" : "no", d.compute_units);
        out << line;
    }
    out << "backend=auto uses: "
        << (chosen ? chosen->label() : std::string("the CPU (no OpenCL GPU; backend=opencl takes the first device)"))
        << "\nchoose with a node's `device` parameter or PLASMAFLOW_OPENCL_DEVICE ('P:D' or part of the name)\n";
    return kOk;
}

// `plasmaflow settings`: every environment variable the program reads (core/settings.hpp), with its
// value in this environment.
int cmd_settings(const std::vector<std::string>& args, std::ostream& out, std::ostream& err) {
    bool as_json = false;
    for (std::size_t i = 1; i < args.size(); ++i) {
        if (args[i] == "--json") {
            as_json = true;
        } else {
            err << "error: settings: unknown option '" << args[i] << "'\n" << kUsage;
            return kBadInput;
        }
    }
    if (as_json) {
        nlohmann::json j = nlohmann::json::array();
        for (const pf::EnvSetting& s : pf::env_settings()) {
            const char* v = pf::env_setting(s.name);
            j.push_back({{"name", s.name},
                         {"value", v ? nlohmann::json(v) : nlohmann::json(nullptr)},
                         {"when_unset", s.when_unset},
                         {"meaning", s.meaning},
                         {"read_by", s.read_by},
                         {"for_tests", s.for_tests}});
        }
        out << nlohmann::json{{"settings", j}}.dump(2) << "\n";
        return kOk;
    }
    out << "environment variables plasmaflow reads (core/settings.cpp; docs/settings.md):\n";
    for (const pf::EnvSetting& s : pf::env_settings()) {
        const char* v = pf::env_setting(s.name);
        out << "\n" << s.name << (s.for_tests ? "   (for tests and diagnosis)" : "") << "\n"
            << "  now:      " << (v ? "'" + std::string(v) + "'" : std::string("unset")) << "\n"
            << "  unset:    " << s.when_unset << "\n"
            << "  meaning:  " << s.meaning << "\n";
    }
    return kOk;
}

int run_cli(const std::vector<std::string>& args, std::ostream& out, std::ostream& err,
            const std::atomic<bool>* cancel, const Communicator* comm) {
    NodeRegistry registry;
    register_all_nodes(registry);
    if (args.empty() || args[0] == "-h" || args[0] == "--help" || args[0] == "help") {
        (args.empty() ? err : out) << kUsage;
        return args.empty() ? kBadInput : kOk;
    }
    const std::string& cmd = args[0];
    if (cmd == "nodes") {
        bool markdown = false;
        for (std::size_t i = 1; i < args.size(); ++i) {
            if (args[i] == "--markdown") {
                markdown = true;
            } else {
                err << "error: nodes: unknown option '" << args[i] << "'\n" << kUsage;
                return kBadInput;
            }
        }
        out << (markdown ? node_docs_markdown(registry) : node_docs_text(registry));
        return kOk;
    }
    if (cmd == "devices") return cmd_devices(args, out, err);
    if (cmd == "settings") return cmd_settings(args, out, err);
    if (cmd == "wisdom") return cmd_wisdom(args, registry, out, err, cancel);
    if (cmd == "inspect") return cmd_inspect(args, out, err);
    if (cmd == "edit") return cmd_edit(std::vector<std::string>(args.begin() + 1, args.end()), registry, out, err);
    if (cmd == "view") return cmd_view(std::vector<std::string>(args.begin() + 1, args.end()), registry, out, err);
    if (cmd == "provenance") return cmd_provenance(args, registry, out, err);
    if (cmd == "reproduce") return cmd_reproduce(args, registry, out, err, cancel);
    if (cmd == "volume") {
        const std::vector<std::string> rest(args.begin() + 1, args.end());
        if (!rest.empty() && (rest[0] == "-h" || rest[0] == "--help")) {
            out << "usage:\n" << kVolumeUsage;
            return kOk;
        }
        return cmd_volume(rest, registry, out, err, cancel);
    }
    if (cmd == "run" || cmd == "validate") {
        RunArgs r;
        r.command = args;
        r.command.insert(r.command.begin(), "plasmaflow");
        r.communicator = comm;
        if (auto e = parse_run_args(args, 1, r, cmd == "run")) {
            err << "error: " << cmd << ": " << *e << "\n" << kUsage;
            return kBadInput;
        }
        return cmd == "run" ? cmd_run(r, registry, out, err, cancel) : cmd_validate(r, registry, out, err);
    }
    err << "error: unknown command '" << cmd << "'\n" << kUsage;
    return kBadInput;
}

}  // namespace pf
