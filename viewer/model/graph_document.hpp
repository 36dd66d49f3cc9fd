// The node editor's editing model: a Graph and every command the editor applies to it, with undo
// and redo. No GUI dependency: the window (viewer/app) only calls these commands, and the tests
// drive them directly.
//
// Undo keeps whole snapshots of the graph (as Blender's "memfile" undo does) rather than inverse
// commands: a graph is a few kilobytes of inert data, so a snapshot per step is cheap, and undo can
// never drift from what a command did. One user gesture is one step: the window opens a gesture when
// a drag starts (a slider, a node move) and closes it when the drag ends; every command in between
// lands in that one step.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "core/graph.hpp"
#include "core/node_type.hpp"
#include "core/problems.hpp"

namespace pf::editor {

// The outcome of a command: ok, or refused with the reason (the graph is then unchanged).
struct EditResult {
    bool ok = true;
    std::string message;  // the refusal, one line, naming the node and the port or parameter
    std::vector<std::string> new_ids;  // ids of nodes the command created (add, duplicate, paste)
    explicit operator bool() const { return ok; }
    static EditResult refused(std::string why) { return {false, std::move(why), {}}; }
};

class GraphDocument {
public:
    explicit GraphDocument(const NodeRegistry& registry, Graph graph = {});

    const Graph& graph() const { return graph_; }
    const NodeRegistry& registry() const { return registry_; }
    // Grows with every change, undo and redo included: the window re-evaluates and autosaves on it.
    std::uint64_t revision() const { return revision_; }

    // --- commands ---------------------------------------------------------------------------
    // A node of `type` with an id made from its type ("volume_render_2"), every parameter at its
    // declared default (the graph stores none of them), at `position`.
    EditResult add_node(const std::string& type, EditorPosition position);
    // Removes the nodes and every link to or from them.
    EditResult remove_nodes(const std::vector<std::string>& ids);
    // Links an output to an input port or a parameter. A link already into `to` is replaced.
    // Refused when the types or the physical dimensions do not fit or the link closes a cycle.
    EditResult connect(const Endpoint& from, const Endpoint& to);
    // Why `from` -> `to` would be refused; "" when it fits (the canvas greys pins with this).
    std::string connect_refusal(const Endpoint& from, const Endpoint& to) const;
    EditResult disconnect(const Endpoint& to);  // the link into `to`
    // Sets a parameter, checked against its declaration (type, range, options).
    EditResult set_param(const std::string& node, const std::string& key, const Value& value);
    // Back to the declared default (the graph no longer stores a value).
    EditResult reset_param(const std::string& node, const std::string& key);
    EditResult move_nodes(const std::vector<std::string>& ids, double dx, double dy);
    EditResult set_position(const std::string& node, EditorPosition position);
    // Renames a node; links and layout follow.
    EditResult rename(const std::string& id, const std::string& new_id);
    // Copies of the nodes (parameters and the links among them), offset by (dx, dy).
    EditResult duplicate(const std::vector<std::string>& ids, double dx = 40.0, double dy = 40.0);
    // The nodes, the links among them and their positions as graph JSON (the CLI's format): what
    // goes on the clipboard, so that another editor window (or a text editor) can paste it.
    std::string copy(const std::vector<std::string>& ids) const;
    // Adds the graph of `json` (from copy(), or any graph file's text), its ids renamed where they
    // collide and its positions offset by (dx, dy). Refused with the loader's problems when the
    // text is not a graph.
    EditResult paste(const std::string& json, double dx = 40.0, double dy = 40.0);
    // Groups the nodes into one Subgraph node `group_id` ("" = made from "group"); links across
    // the boundary become its exposed ports.
    EditResult group(const std::vector<std::string>& ids, const std::string& group_id = {});
    EditResult ungroup(const std::string& group_id);
    // Replaces the whole graph (load, restore from autosave) as one undoable step.
    void replace_graph(Graph graph, std::string step_name);
    // Editor view state (zoom, shown outputs, camera), saved under the graph's "layout": not an
    // undo step and not a change the evaluation cares about.
    void set_view_state(std::string compact_json);

    // --- undo ---------------------------------------------------------------------------------
    // Everything between begin_gesture() and end_gesture() is one undo step (nested calls count).
    void begin_gesture(std::string name);
    void end_gesture();
    bool can_undo() const { return !undo_.empty(); }
    bool can_redo() const { return !redo_.empty(); }
    const std::string& undo_name() const;  // what undo would take back; "" when nothing
    const std::string& redo_name() const;
    bool undo();
    bool redo();

    // --- file ---------------------------------------------------------------------------------
    // Saved since the last save or load? (An undo back to the saved state counts as clean.)
    bool modified() const { return revision_ != saved_revision_ && graph_ != saved_graph_; }
    void mark_saved() {
        saved_revision_ = revision_;
        saved_graph_ = graph_;
    }

    // Problems of the current graph against the declarations (what the canvas marks in red and the
    // evaluation waits on).
    Problems problems() const;
    // An unused node id starting from `stem` (stem, stem_2, stem_3, ...).
    std::string unique_id(const std::string& stem) const;

private:
    struct Step {
        std::string name;
        Graph before;
    };
    // Runs `edit` on a copy of the graph; commits it as one step (or into the open gesture) when it
    // returns ok and the graph changed.
    template <class F>
    EditResult apply(const std::string& name, F&& edit);
    void commit(const std::string& name, Graph before, Graph after);

    const NodeRegistry& registry_;
    Graph graph_;
    Graph saved_graph_;
    std::vector<Step> undo_;
    std::vector<Step> redo_;
    int gesture_depth_ = 0;
    std::optional<Step> gesture_;
    std::uint64_t revision_ = 0;
    std::uint64_t saved_revision_ = 0;
};

// The undo history keeps this many steps; older ones are dropped.
inline constexpr std::size_t kUndoDepth = 1000;

}  // namespace pf::editor
