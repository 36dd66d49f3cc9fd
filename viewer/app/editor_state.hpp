// What the editor's panels share for one window: the document, the evaluation, the selection and
// view, and the screen positions of what a test script can point at. Internal to viewer/app.
#pragma once

#include <imgui.h>

#include <filesystem>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "core/graph.hpp"
#include "viewer/model/evaluator.hpp"
#include "viewer/model/graph_document.hpp"
#include "viewer/platform/window.hpp"

namespace pf::viewer {

// The orbit camera of the output view for a node with azimuth/elevation parameters: the view's,
// applied to the evaluated graph only (the document keeps the node's own parameters).
struct OrbitOverride {
    double azimuth = 0.0, elevation = 0.0;
    bool set = false;
};

struct ShownImage {
    unsigned texture = 0;
    std::size_t width = 0, height = 0;
    std::uint64_t generation = 0;
    std::uint64_t checksum = 0;  // of the pixels (event scripts compare pictures with it)
};

struct EditorState {
    EditorState(editor::GraphDocument& d, Window& w, Evaluator& e) : doc(d), window(w), evaluator(e) {}
    editor::GraphDocument& doc;
    Window& window;
    Evaluator& evaluator;

    std::set<std::string> selection;
    std::set<std::string> shown;  // node ids whose outputs the output view shows
    ImVec2 pan{40.0f, 40.0f};
    ImVec2 canvas_size{800.0f, 600.0f};  // the canvas area last drawn, px (frame all fits into it)
    float zoom = 1.0f;
    std::map<std::string, OrbitOverride> orbit;
    bool camera_moving = false;   // the output view is being dragged: draw coarse
    double camera_moved_at = -1e9;  // Window::time_s() of the last camera move
    int view_width = 640, view_height = 480;  // the output view's image area, px

    std::string status;       // the last refusal or message, shown in the status bar
    bool status_is_error = false;
    std::string run_to_here;  // a node the user asked to evaluate

    // Screen positions of things a script can aim at: "pin:node.port", "node:id", "param:key",
    // "canvas", "output", "menu:Label".
    std::map<std::string, ImVec2> targets;
    std::string scroll_to;  // a target the panels scroll into view on their next frame (scripts)

    std::map<std::string, ShownImage> images;

    // Canvas interaction in progress.
    enum class Drag { None, Nodes, Link, Box, Pan } drag = Drag::None;
    Endpoint drag_from;           // Link: the output the link starts from
    ImVec2 drag_start{};          // screen position where the drag began
    std::map<std::string, std::string> drag_refusals;  // "node.key" of each input pin -> why it does not fit
    ImVec2 add_menu_at{};         // canvas position where the add-node menu puts the node
    std::string add_menu_filter;
    std::string renaming;         // the node being renamed ("" = none)
    std::string rename_text;
    std::filesystem::path picker_folder;  // the folder the open file picker lists

    void say(std::string text, bool error = false) {
        status = std::move(text);
        status_is_error = error;
    }
};

// The node type, and the id in the evaluated graph, of the volume render that draws a shown
// node's scalar field in the output view (a valid id, so that the evaluated graph validates; the
// field is not drawn this way if the document itself has a node of that id).
inline constexpr const char* kFieldViewType = "VolumeRender";
inline std::string field_view_id(const std::string& node) { return "__view_" + node; }

// Panels (one file each).
void draw_canvas(EditorState& s);
void draw_parameter_panel(EditorState& s);
void draw_output_view(EditorState& s);
// The colour of a value type's pins and links (by type, so a link shows what flows).
ImU32 type_colour(ValueType t);

}  // namespace pf::viewer
