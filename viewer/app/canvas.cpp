// The node canvas: boxes, typed pins and curved links drawn from the node declarations alone (no
// code per node type), with ImDrawList since Debian ships no node-editor widget for Dear ImGui.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <optional>

#include <imgui.h>
#include <imgui_stdlib.h>

#include "viewer/app/editor_state.hpp"

namespace pf::viewer {

namespace {

struct Pin {
    std::string key;
    ValueType type = ValueType::Number;
    bool optional = false;
    std::string tip;  // type, unit, doc
    ImVec2 at{};      // screen centre
};

struct NodeBox {
    const NodeInstance* node = nullptr;
    std::string caption;  // type, or "group" for a subgraph
    std::string category;
    std::vector<Pin> ins, outs;
    ImVec2 min{}, max{};
    float header = 0.0f;
};

constexpr float kNodeWidth = 200.0f;
constexpr float kHeader = 24.0f;
constexpr float kRow = 20.0f;
constexpr float kFooter = 20.0f;
constexpr float kPinRadius = 5.5f;

std::string pin_tip(ValueType t, const std::string& unit, const std::string& doc) {
    std::string s(value_type_name(t));
    if (!unit.empty()) s += " [" + unit + "]";
    if (!doc.empty()) s += ": " + doc;
    return s;
}

// The type behind a subgraph's exposed endpoint: the inner node's declared port or parameter.
std::optional<ValueType> inner_type(const Graph& body, const Endpoint& e, const NodeRegistry& reg, bool output) {
    const NodeInstance* n = body.find(e.node);
    if (!n) return std::nullopt;
    if (n->subgraph) {
        const auto& m = output ? n->subgraph->outputs : n->subgraph->inputs;
        auto it = m.find(e.key);
        return it == m.end() ? std::nullopt : inner_type(n->subgraph->body, it->second, reg, output);
    }
    const NodeType* t = reg.find(n->type);
    if (!t) return std::nullopt;
    if (output) {
        if (const PortDecl* p = t->decl.find_output(e.key)) return p->type;
        return std::nullopt;
    }
    if (const PortDecl* p = t->decl.find_input(e.key)) return p->type;
    if (const ParamDecl* p = t->decl.find_param(e.key)) return p->type;
    return std::nullopt;
}

NodeBox describe(const NodeInstance& n, const NodeRegistry& reg) {
    NodeBox b;
    b.node = &n;
    if (n.subgraph) {
        b.caption = "group of " + std::to_string(n.subgraph->body.nodes.size());
        b.category = "Groups";
        for (const auto& [name, e] : n.subgraph->inputs)
            b.ins.push_back({name, inner_type(n.subgraph->body, e, reg, false).value_or(ValueType::Number), false,
                             "exposes " + e.node + "." + e.key, {}});
        for (const auto& [name, e] : n.subgraph->outputs)
            b.outs.push_back({name, inner_type(n.subgraph->body, e, reg, true).value_or(ValueType::Number), false,
                              "exposes " + e.node + "." + e.key, {}});
    } else if (const NodeType* t = reg.find(n.type)) {
        b.caption = t->decl.type;
        b.category = t->decl.category;
        for (const auto& p : t->decl.inputs) b.ins.push_back({p.key, p.type, p.optional, pin_tip(p.type, p.unit, p.doc), {}});
        for (const auto& p : t->decl.outputs) b.outs.push_back({p.key, p.type, false, pin_tip(p.type, p.unit, p.doc), {}});
    } else {
        b.caption = n.type + " (unknown type)";
        b.category = "?";
    }
    return b;
}

ImU32 category_colour(const std::string& c) {
    if (c == "Sources") return IM_COL32(60, 110, 70, 255);
    if (c == "Readers") return IM_COL32(50, 95, 130, 255);
    if (c == "Filters") return IM_COL32(110, 85, 45, 255);
    if (c == "Analysis") return IM_COL32(100, 60, 110, 255);
    if (c == "Rendering") return IM_COL32(125, 55, 60, 255);
    if (c == "Writers") return IM_COL32(75, 75, 85, 255);
    if (c == "Groups") return IM_COL32(45, 100, 105, 255);
    return IM_COL32(70, 70, 70, 255);
}

float distance2(ImVec2 a, ImVec2 b) { return (a.x - b.x) * (a.x - b.x) + (a.y - b.y) * (a.y - b.y); }

void draw_link(ImDrawList* dl, ImVec2 a, ImVec2 b, ImU32 colour, float zoom) {
    const float dx = std::max(40.0f * zoom, std::abs(b.x - a.x) * 0.5f);
    dl->AddBezierCubic(a, ImVec2(a.x + dx, a.y), ImVec2(b.x - dx, b.y), b, colour, 2.5f * std::max(0.6f, zoom));
}

std::string lower(std::string s) {
    for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return s;
}

void add_node_menu(EditorState& s) {
    if (!ImGui::BeginPopup("add_node")) return;
    s.targets["menu:filter"] = ImGui::GetCursorScreenPos();
    if (ImGui::IsWindowAppearing()) {
        s.add_menu_filter.clear();
        ImGui::SetKeyboardFocusHere();
    }
    ImGui::SetNextItemWidth(260.0f);
    const bool enter = ImGui::InputTextWithHint("##filter", "search nodes", &s.add_menu_filter,
                                                ImGuiInputTextFlags_EnterReturnsTrue);
    const std::string f = lower(s.add_menu_filter);
    std::map<std::string, std::vector<const NodeDecl*>> by_category;
    for (const auto& t : s.doc.registry().all()) {
        const NodeDecl& d = t.decl;
        if (!f.empty() && lower(d.type).find(f) == std::string::npos && lower(d.label).find(f) == std::string::npos &&
            lower(d.doc).find(f) == std::string::npos)
            continue;
        by_category[d.category].push_back(&d);
    }
    const NodeDecl* chosen = nullptr;
    const NodeDecl* first = nullptr;
    for (const auto& [category, decls] : by_category) {
        ImGui::TextDisabled("%s", category.c_str());
        for (const NodeDecl* d : decls) {
            if (!first) first = d;
            if (ImGui::Selectable(("  " + d->type).c_str())) chosen = d;
            s.targets["menu:" + d->type] = ImVec2(ImGui::GetItemRectMin().x + 20, (ImGui::GetItemRectMin().y + ImGui::GetItemRectMax().y) / 2);
            if (ImGui::IsItemHovered()) ImGui::SetTooltip("%s", d->doc.c_str());
        }
    }
    if (enter && first) chosen = first;
    if (chosen) {
        editor::EditResult r = s.doc.add_node(chosen->type, EditorPosition{s.add_menu_at.x, s.add_menu_at.y});
        if (r.ok) {
            s.selection = {r.new_ids.at(0)};
            s.say("added " + r.new_ids.at(0));
        } else {
            s.say(r.message, true);
        }
        ImGui::CloseCurrentPopup();
    }
    ImGui::EndPopup();
}

void node_menu(EditorState& s) {
    if (!ImGui::BeginPopup("node_menu")) return;
    std::vector<std::string> sel(s.selection.begin(), s.selection.end());
    const std::string one = sel.size() == 1 ? sel[0] : std::string();
    const NodeInstance* n = one.empty() ? nullptr : s.doc.graph().find(one);
    if (n) {
        bool shown = s.shown.count(one) > 0;
        if (ImGui::MenuItem("Show output", nullptr, shown)) {
            if (shown)
                s.shown.erase(one);
            else
                s.shown.insert(one);
        }
        if (ImGui::MenuItem("Run to here")) s.run_to_here = one;
        if (ImGui::MenuItem("Rename")) {
            s.renaming = one;
            s.rename_text = one;
        }
        if (n->subgraph && ImGui::MenuItem("Ungroup", "Ctrl+Shift+G")) {
            auto r = s.doc.ungroup(one);
            if (!r.ok) s.say(r.message, true);
        }
    }
    if (!sel.empty()) {
        if (ImGui::MenuItem("Duplicate", "Ctrl+D")) {
            auto r = s.doc.duplicate(sel);
            if (r.ok) s.selection = std::set<std::string>(r.new_ids.begin(), r.new_ids.end());
        }
        if (ImGui::MenuItem("Group", "Ctrl+G")) {
            auto r = s.doc.group(sel);
            if (r.ok)
                s.selection = {r.new_ids.at(0)};
            else
                s.say(r.message, true);
        }
        if (ImGui::MenuItem("Delete", "Del")) {
            s.doc.remove_nodes(sel);
            s.selection.clear();
        }
    }
    ImGui::EndPopup();
}

void rename_popup(EditorState& s) {
    if (!s.renaming.empty() && !ImGui::IsPopupOpen("rename")) ImGui::OpenPopup("rename");
    if (!ImGui::BeginPopup("rename")) return;
    if (ImGui::IsWindowAppearing()) ImGui::SetKeyboardFocusHere();
    if (ImGui::InputText("id", &s.rename_text, ImGuiInputTextFlags_EnterReturnsTrue)) {
        auto r = s.doc.rename(s.renaming, s.rename_text);
        if (r.ok) {
            if (s.selection.erase(s.renaming)) s.selection.insert(s.rename_text);
            if (s.shown.erase(s.renaming)) s.shown.insert(s.rename_text);
            s.renaming.clear();
            ImGui::CloseCurrentPopup();
        } else {
            s.say(r.message, true);
        }
    }
    if (ImGui::IsKeyPressed(ImGui::GetKeyIndex(ImGuiKey_Escape))) {
        s.renaming.clear();
        ImGui::CloseCurrentPopup();
    }
    ImGui::EndPopup();
    if (!ImGui::IsPopupOpen("rename")) s.renaming.clear();
}

}  // namespace

ImU32 type_colour(ValueType t) {
    switch (t) {
        case ValueType::ScalarField3D: return IM_COL32(90, 170, 255, 255);
        case ValueType::VectorField3D: return IM_COL32(190, 120, 255, 255);
        case ValueType::Particles: return IM_COL32(255, 200, 70, 255);
        case ValueType::TriangleMesh: return IM_COL32(120, 220, 120, 255);
        case ValueType::Polylines: return IM_COL32(80, 220, 200, 255);
        case ValueType::Image: return IM_COL32(255, 120, 160, 255);
        case ValueType::Histogram: return IM_COL32(220, 160, 110, 255);
        case ValueType::FilePath:
        case ValueType::String:
        case ValueType::Enum: return IM_COL32(200, 200, 200, 255);
        default: return IM_COL32(160, 160, 160, 255);
    }
}

void draw_canvas(EditorState& s) {
    const Graph& g = s.doc.graph();
    const NodeRegistry& reg = s.doc.registry();
    ImDrawList* dl = ImGui::GetWindowDrawList();
    const ImVec2 origin = ImGui::GetCursorScreenPos();
    ImVec2 size = ImGui::GetContentRegionAvail();
    size.x = std::max(size.x, 50.0f);
    size.y = std::max(size.y, 50.0f);
    s.canvas_size = size;
    ImGui::InvisibleButton("canvas", size,
                           ImGuiButtonFlags_MouseButtonLeft | ImGuiButtonFlags_MouseButtonRight | ImGuiButtonFlags_MouseButtonMiddle);
    const bool hovered = ImGui::IsItemHovered();
    s.targets["canvas"] = ImVec2(origin.x + size.x * 0.5f, origin.y + size.y * 0.85f);
    const ImVec2 clip_max(origin.x + size.x, origin.y + size.y);
    dl->PushClipRect(origin, clip_max, true);
    dl->AddRectFilled(origin, clip_max, IM_COL32(28, 29, 33, 255));
    const float z = s.zoom;
    const float grid = 32.0f * z;
    for (float x = std::fmod(s.pan.x, grid); x < size.x; x += grid)
        dl->AddLine(ImVec2(origin.x + x, origin.y), ImVec2(origin.x + x, clip_max.y), IM_COL32(40, 42, 48, 255));
    for (float y = std::fmod(s.pan.y, grid); y < size.y; y += grid)
        dl->AddLine(ImVec2(origin.x, origin.y + y), ImVec2(clip_max.x, origin.y + y), IM_COL32(40, 42, 48, 255));

    auto to_screen = [&](double x, double y) {
        return ImVec2(origin.x + s.pan.x + static_cast<float>(x) * z, origin.y + s.pan.y + static_cast<float>(y) * z);
    };
    auto to_canvas = [&](ImVec2 p) { return ImVec2((p.x - origin.x - s.pan.x) / z, (p.y - origin.y - s.pan.y) / z); };

    // Geometry of every node, from its declaration.
    std::vector<NodeBox> boxes;
    boxes.reserve(g.nodes.size());
    std::map<std::string, std::size_t, std::less<>> index;
    for (const auto& n : g.nodes) {
        NodeBox b = describe(n, reg);
        EditorPosition p{};
        if (auto it = g.layout.find(n.id); it != g.layout.end()) p = it->second;
        b.min = to_screen(p.x, p.y);
        const std::size_t rows = std::max<std::size_t>(1, std::max(b.ins.size(), b.outs.size()));
        b.header = kHeader * z;
        b.max = ImVec2(b.min.x + kNodeWidth * z, b.min.y + b.header + static_cast<float>(rows) * kRow * z + kFooter * z);
        for (std::size_t i = 0; i < b.ins.size(); ++i)
            b.ins[i].at = ImVec2(b.min.x, b.min.y + b.header + (static_cast<float>(i) + 0.5f) * kRow * z);
        for (std::size_t i = 0; i < b.outs.size(); ++i)
            b.outs[i].at = ImVec2(b.max.x, b.min.y + b.header + (static_cast<float>(i) + 0.5f) * kRow * z);
        for (const auto& pin : b.ins) s.targets["pin:" + n.id + "." + pin.key] = pin.at;
        for (const auto& pin : b.outs) s.targets["pin:" + n.id + "." + pin.key] = pin.at;
        s.targets["node:" + n.id] = ImVec2((b.min.x + b.max.x) * 0.5f, b.min.y + b.header * 0.5f);
        index[n.id] = boxes.size();
        boxes.push_back(std::move(b));
    }
    auto find_pin = [&](const std::string& node, const std::string& key, bool output) -> const Pin* {
        auto it = index.find(node);
        if (it == index.end()) return nullptr;
        for (const auto& p : output ? boxes[it->second].outs : boxes[it->second].ins)
            if (p.key == key) return &p;
        return nullptr;
    };

    // Links under the nodes; a link into a parameter ends at the node's header.
    for (const auto& l : g.links) {
        const Pin* a = find_pin(l.from.node, l.from.key, true);
        if (!a) continue;
        const Pin* b = find_pin(l.to.node, l.to.key, false);
        ImVec2 end;
        if (b) {
            end = b->at;
        } else if (auto it = index.find(l.to.node); it != index.end()) {
            end = ImVec2(boxes[it->second].min.x, boxes[it->second].min.y + boxes[it->second].header * 0.5f);
        } else {
            continue;
        }
        draw_link(dl, a->at, end, type_colour(a->type), z);
    }

    // Level of detail: zoomed out, pin labels and the state text are too small to read and cost
    // most of a frame on a software rasteriser (a triangle pair per glyph); the pins, links, titles
    // and the state's colour stay.
    const bool detail = z >= 0.7f;
    // For the same reason shapes lose their anti-aliased fringes (a third of the triangles) and
    // their rounded corners when many nodes are small; restored for the panels drawn after.
    const ImDrawListFlags flags_before = dl->Flags;
    const float rounding = detail ? 6.0f * z : 0.0f;
    if (!detail) dl->Flags &= ~(ImDrawListFlags_AntiAliasedFill | ImDrawListFlags_AntiAliasedLines | ImDrawListFlags_AntiAliasedLinesUseTex);
    const std::map<std::string, NodeRunState> states = s.evaluator.states();
    const ImVec2 mouse = ImGui::GetMousePos();
    const float pin_hit2 = (kPinRadius * 2.2f * z) * (kPinRadius * 2.2f * z);
    std::string hovered_node;
    const Pin* hovered_pin = nullptr;
    std::string hovered_pin_node;
    bool hovered_pin_output = false;
    for (const auto& b : boxes) {
        const std::string& id = b.node->id;
        const bool selected = s.selection.count(id) > 0;
        NodeRunState st;
        // A group shows the most telling state of its inner nodes ("group__inner").
        if (b.node->subgraph) {
            for (const auto& [sid, ss] : states)
                if (sid.rfind(id + "__", 0) == 0 && static_cast<int>(ss.kind) > static_cast<int>(st.kind)) st = ss;
        } else if (auto it = states.find(id); it != states.end()) {
            st = it->second;
        }
        const bool bad = st.kind == NodeRunState::Kind::Failed || st.kind == NodeRunState::Kind::Invalid;
        dl->AddRectFilled(b.min, b.max, IM_COL32(48, 50, 56, 240), rounding);
        dl->AddRectFilled(b.min, ImVec2(b.max.x, b.min.y + b.header), category_colour(b.category), rounding,
                          ImDrawFlags_RoundCornersTop);
        ImU32 border = bad ? IM_COL32(235, 60, 60, 255) : selected ? IM_COL32(250, 250, 250, 255) : IM_COL32(20, 20, 24, 255);
        dl->AddRect(b.min, b.max, border, rounding, 0, bad || selected ? 2.5f : 1.0f);
        if (s.shown.count(id)) dl->AddCircleFilled(ImVec2(b.max.x - 10 * z, b.min.y + b.header * 0.5f), 4.0f * z, IM_COL32(255, 230, 90, 255));
        const float font = ImGui::GetFontSize() * std::clamp(z, 0.6f, 1.6f);
        ImFont* f = ImGui::GetFont();
        const std::string title = detail ? id + "  " + b.caption : id;
        // Long titles end at the box: clipped on the CPU (a clip rectangle per node would be a
        // draw call per node, which costs a software rasteriser more than the text).
        const ImVec4 title_clip(b.min.x, b.min.y, b.max.x - 16 * z, b.min.y + b.header);
        dl->AddText(f, font, ImVec2(b.min.x + 8 * z, b.min.y + (b.header - font) * 0.5f), IM_COL32(240, 240, 240, 255),
                    title.c_str(), nullptr, 0.0f, &title_clip);
        for (const auto& p : b.ins) {
            bool grey = s.drag == EditorState::Drag::Link && s.drag_refusals.count(id + "." + p.key) &&
                        !s.drag_refusals.at(id + "." + p.key).empty();
            ImU32 c = grey ? IM_COL32(85, 85, 85, 255) : type_colour(p.type);
            if (p.optional)
                dl->AddCircle(p.at, kPinRadius * z, c, 12, 2.0f);
            else
                dl->AddCircleFilled(p.at, kPinRadius * z, c);
            if (detail)
                dl->AddText(f, font * 0.9f, ImVec2(p.at.x + 10 * z, p.at.y - font * 0.45f),
                            grey ? IM_COL32(110, 110, 110, 255) : IM_COL32(210, 210, 210, 255), p.key.c_str());
            if (distance2(mouse, p.at) < pin_hit2) {
                hovered_pin = &p;
                hovered_pin_node = id;
                hovered_pin_output = false;
            }
        }
        for (const auto& p : b.outs) {
            dl->AddCircleFilled(p.at, kPinRadius * z, type_colour(p.type));
            if (detail) {
                const ImVec2 ts = f->CalcTextSizeA(font * 0.9f, 1e9f, 0.0f, p.key.c_str());
                dl->AddText(f, font * 0.9f, ImVec2(p.at.x - 10 * z - ts.x, p.at.y - font * 0.45f), IM_COL32(210, 210, 210, 255),
                            p.key.c_str());
            }
            if (distance2(mouse, p.at) < pin_hit2) {
                hovered_pin = &p;
                hovered_pin_node = id;
                hovered_pin_output = true;
            }
        }
        // Footer: the run state, the time taken, a progress bar while running.
        const ImVec2 fmin(b.min.x + 8 * z, b.max.y - kFooter * z + 3 * z);
        const ImVec2 fmax(b.max.x - 8 * z, b.max.y - 5 * z);
        char text[96];
        if (st.kind == NodeRunState::Kind::Running) {
            dl->AddRectFilled(fmin, fmax, IM_COL32(30, 30, 34, 255), 3.0f);
            dl->AddRectFilled(fmin, ImVec2(fmin.x + (fmax.x - fmin.x) * static_cast<float>(std::clamp(st.progress, 0.0, 1.0)), fmax.y),
                              IM_COL32(90, 170, 255, 255), 3.0f);
            std::snprintf(text, sizeof text, "running %.0f%%", 100.0 * st.progress);
        } else if (st.kind == NodeRunState::Kind::Computed) {
            std::snprintf(text, sizeof text, "computed in %.3g s", st.seconds);
        } else {
            std::snprintf(text, sizeof text, "%s", run_state_name(st.kind));
        }
        ImU32 tc = bad ? IM_COL32(255, 110, 110, 255)
                   : st.kind == NodeRunState::Kind::Cached || st.kind == NodeRunState::Kind::Computed ? IM_COL32(150, 220, 150, 255)
                                                                                                        : IM_COL32(160, 160, 160, 255);
        if (detail)
            dl->AddText(f, font * 0.85f, ImVec2(fmin.x, fmin.y - 1), tc, text);
        else if (st.kind != NodeRunState::Kind::Running)
            dl->AddRectFilled(fmin, ImVec2(fmax.x, fmin.y + 3 * z), tc);
        if (mouse.x >= b.min.x && mouse.x <= b.max.x && mouse.y >= b.min.y && mouse.y <= b.max.y) {
            hovered_node = id;
            if (bad && !st.error.empty() && hovered && !hovered_pin) ImGui::SetTooltip("%s", st.error.c_str());
        }
    }
    if (hovered_pin && hovered && s.drag == EditorState::Drag::None) ImGui::SetTooltip("%s", hovered_pin->tip.c_str());

    ImGuiIO& io = ImGui::GetIO();
    // Zoom around the cursor.
    if (hovered && io.MouseWheel != 0.0f) {
        const ImVec2 before = to_canvas(mouse);
        s.zoom = std::clamp(s.zoom * std::pow(1.15f, io.MouseWheel), 0.25f, 3.0f);
        s.pan = ImVec2(mouse.x - origin.x - before.x * s.zoom, mouse.y - origin.y - before.y * s.zoom);
    }
    // Press: start a link, a move, a box selection or a pan.
    if (hovered && ImGui::IsMouseClicked(ImGuiMouseButton_Left) && s.drag == EditorState::Drag::None) {
        s.drag_start = mouse;
        if (hovered_pin && hovered_pin_output) {
            s.drag = EditorState::Drag::Link;
            s.drag_from = Endpoint{hovered_pin_node, hovered_pin->key};
            s.doc.begin_gesture("Connect");
        } else if (hovered_pin && !hovered_pin_output) {
            // Grabbing a linked input lifts the link off it, to drop elsewhere or nowhere.
            Endpoint to{hovered_pin_node, hovered_pin->key};
            auto into = std::find_if(g.links.begin(), g.links.end(), [&](const Link& l) { return l.to == to; });
            if (into != g.links.end()) {
                s.drag = EditorState::Drag::Link;
                s.drag_from = into->from;
                s.doc.begin_gesture("Reconnect");
                s.doc.disconnect(to);
            }
        } else if (!hovered_node.empty()) {
            if (io.KeyShift || io.KeyCtrl) {
                if (!s.selection.erase(hovered_node)) s.selection.insert(hovered_node);
            } else if (!s.selection.count(hovered_node)) {
                s.selection = {hovered_node};
            }
            s.drag = EditorState::Drag::Nodes;
            s.doc.begin_gesture("Move");
            if (ImGui::IsMouseDoubleClicked(ImGuiMouseButton_Left)) {
                s.renaming = hovered_node;
                s.rename_text = hovered_node;
            }
        } else {
            if (!io.KeyShift) s.selection.clear();
            s.drag = EditorState::Drag::Box;
        }
        if (s.drag == EditorState::Drag::Link) {
            // Which pins would take this link, computed once per drag (greyed while dragging).
            s.drag_refusals.clear();
            for (const auto& b : boxes)
                for (const auto& p : b.ins)
                    s.drag_refusals[b.node->id + "." + p.key] = s.doc.connect_refusal(s.drag_from, {b.node->id, p.key});
        }
    }
    if (hovered && (ImGui::IsMouseClicked(ImGuiMouseButton_Middle)) && s.drag == EditorState::Drag::None)
        s.drag = EditorState::Drag::Pan;
    if (hovered && ImGui::IsMouseDragging(ImGuiMouseButton_Right, 4.0f) && s.drag == EditorState::Drag::None)
        s.drag = EditorState::Drag::Pan;

    switch (s.drag) {
        case EditorState::Drag::Nodes:
            if (io.MouseDelta.x != 0.0f || io.MouseDelta.y != 0.0f) {
                std::vector<std::string> sel(s.selection.begin(), s.selection.end());
                s.doc.move_nodes(sel, io.MouseDelta.x / z, io.MouseDelta.y / z);
            }
            if (!ImGui::IsMouseDown(ImGuiMouseButton_Left)) {
                s.doc.end_gesture();
                s.drag = EditorState::Drag::None;
            }
            break;
        case EditorState::Drag::Link: {
            const Pin* from = find_pin(s.drag_from.node, s.drag_from.key, true);
            if (from) draw_link(dl, from->at, mouse, type_colour(from->type), z);
            if (!ImGui::IsMouseDown(ImGuiMouseButton_Left)) {
                if (hovered_pin && !hovered_pin_output) {
                    editor::EditResult r = s.doc.connect(s.drag_from, {hovered_pin_node, hovered_pin->key});
                    if (r.ok)
                        s.say("linked " + s.drag_from.node + "." + s.drag_from.key + " -> " + hovered_pin_node + "." + hovered_pin->key);
                    else
                        s.say(r.message, true);
                }
                s.doc.end_gesture();
                s.drag = EditorState::Drag::None;
                s.drag_refusals.clear();
            } else if (hovered_pin && !hovered_pin_output) {
                auto it = s.drag_refusals.find(hovered_pin_node + "." + hovered_pin->key);
                if (it != s.drag_refusals.end() && !it->second.empty()) ImGui::SetTooltip("%s", it->second.c_str());
            }
            break;
        }
        case EditorState::Drag::Box: {
            const ImVec2 a(std::min(s.drag_start.x, mouse.x), std::min(s.drag_start.y, mouse.y));
            const ImVec2 b(std::max(s.drag_start.x, mouse.x), std::max(s.drag_start.y, mouse.y));
            dl->AddRectFilled(a, b, IM_COL32(100, 150, 255, 40));
            dl->AddRect(a, b, IM_COL32(100, 150, 255, 200));
            if (!ImGui::IsMouseDown(ImGuiMouseButton_Left)) {
                if (distance2(a, b) > 16.0f)
                    for (const auto& bx : boxes)
                        if (bx.max.x >= a.x && bx.min.x <= b.x && bx.max.y >= a.y && bx.min.y <= b.y) s.selection.insert(bx.node->id);
                s.drag = EditorState::Drag::None;
            }
            break;
        }
        case EditorState::Drag::Pan:
            s.pan.x += io.MouseDelta.x;
            s.pan.y += io.MouseDelta.y;
            if (!ImGui::IsMouseDown(ImGuiMouseButton_Middle) && !ImGui::IsMouseDown(ImGuiMouseButton_Right))
                s.drag = EditorState::Drag::None;
            break;
        case EditorState::Drag::None: break;
    }

    // Right click (without a pan): the node's menu, or the add-node menu on empty canvas.
    if (hovered && ImGui::IsMouseReleased(ImGuiMouseButton_Right) && s.drag == EditorState::Drag::None &&
        ImGui::GetIO().MouseDragMaxDistanceSqr[ImGuiMouseButton_Right] < 16.0f) {
        if (!hovered_node.empty()) {
            if (!s.selection.count(hovered_node)) s.selection = {hovered_node};
            ImGui::OpenPopup("node_menu");
        } else {
            const ImVec2 c = to_canvas(mouse);
            s.add_menu_at = c;
            ImGui::OpenPopup("add_node");
        }
    }
    // Tab (or A) over the canvas: the add-node menu at the cursor.
    if (hovered && !io.WantTextInput &&
        (ImGui::IsKeyPressed(ImGui::GetKeyIndex(ImGuiKey_Tab)) || (ImGui::IsKeyPressed(static_cast<int>('A')) && !io.KeyCtrl))) {
        s.add_menu_at = to_canvas(mouse);
        ImGui::OpenPopup("add_node");
    }
    dl->PopClipRect();
    dl->Flags = flags_before;
    add_node_menu(s);
    node_menu(s);
    rename_popup(s);
}

}  // namespace pf::viewer
