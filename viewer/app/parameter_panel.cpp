// The parameter panel of the selected node, generated from its declaration: a widget per
// parameter type (sliders with the declared range and unit, combo boxes for enums, a file picker
// for paths), one undo step per gesture (a whole slider drag), refusals shown under the widget.
#include <imgui.h>
#include <imgui_stdlib.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <system_error>

#include "core/validate.hpp"
#include "render/colormap.hpp"
#include "viewer/app/editor_state.hpp"

namespace pf::viewer {

namespace {

namespace fs = std::filesystem;

// Gesture bookkeeping for the widget just drawn: a drag or an edit is one undo step.
void gesture_edges(EditorState& s, const std::string& name) {
    if (ImGui::IsItemActivated()) s.doc.begin_gesture(name);
    if (ImGui::IsItemDeactivated()) s.doc.end_gesture();
}

void set(EditorState& s, const std::string& node, const std::string& key, const Value& v) {
    editor::EditResult r = s.doc.set_param(node, key, v);
    if (!r.ok) s.say(r.message, true);
}

// A file chooser that lists one folder at a time (Dear ImGui has none built in).
void file_picker(EditorState& s, const std::string& node, const ParamDecl& pd, const std::string& current) {
    const std::string popup = "files##" + pd.key;
    if (ImGui::Button(("...##" + pd.key).c_str())) ImGui::OpenPopup(popup.c_str());
    if (!ImGui::BeginPopup(popup.c_str())) return;
    fs::path& folder = s.picker_folder;
    if (ImGui::IsWindowAppearing()) {
        fs::path p = current.empty() ? s.doc.graph().base_dir : fs::path(current);
        if (p.is_relative()) p = (s.doc.graph().base_dir.empty() ? fs::current_path() : s.doc.graph().base_dir) / p;
        std::error_code ec;
        folder = fs::is_directory(p, ec) ? p : p.parent_path();
        if (folder.empty()) folder = fs::current_path();
    }
    ImGui::TextUnformatted(folder.string().c_str());
    ImGui::Separator();
    if (ImGui::Selectable("..", false, ImGuiSelectableFlags_DontClosePopups)) folder = folder.parent_path();
    std::vector<fs::directory_entry> entries;
    std::error_code ec;
    for (fs::directory_iterator it(folder, ec), end; !ec && it != end; it.increment(ec)) entries.push_back(*it);
    std::sort(entries.begin(), entries.end(), [](const auto& a, const auto& b) { return a.path() < b.path(); });
    ImGui::BeginChild("entries", ImVec2(420, 260));
    for (const auto& e : entries) {
        const bool dir = e.is_directory(ec);
        const std::string name = e.path().filename().string() + (dir ? "/" : "");
        if (ImGui::Selectable(name.c_str(), false, ImGuiSelectableFlags_DontClosePopups)) {
            if (dir) {
                folder = e.path();
            } else {
                set(s, node, pd.key, Value{e.path().string()});
                ImGui::CloseCurrentPopup();
            }
        }
    }
    ImGui::EndChild();
    ImGui::EndPopup();
}

// The colour map and the opacity ramp a node's colour parameters give, drawn as a bar with the
// alpha curve over it (VolumeRender, Slice: any node with a "colour_map" parameter).
void colormap_preview(const NodeInstance& n, const NodeDecl& d) {
    const ParamDecl* cm = d.find_param("colour_map");
    if (!cm) return;
    std::string name = std::get<std::string>(*coerce_plain(literal_param_value(n, *cm), ValueType::Enum));
    auto map = render::colormap_from_name(name);
    ImGui::Separator();
    ImGui::TextUnformatted("Transfer function");
    if (!map) {
        ImGui::TextDisabled("colormap %s: chosen from the data when the node runs", name.c_str());
        map = render::Colormap::Sequential;
    }
    double scale = 1.0, exponent = 1.0;
    if (const ParamDecl* p = d.find_param("opacity_scale"))
        if (auto v = coerce_plain(literal_param_value(n, *p), ValueType::Number)) scale = std::get<double>(*v);
    if (const ParamDecl* p = d.find_param("opacity_exponent"))
        if (auto v = coerce_plain(literal_param_value(n, *p), ValueType::Number)) exponent = std::get<double>(*v);
    const auto table = render::colormap_table(*map, 64);
    ImDrawList* dl = ImGui::GetWindowDrawList();
    const ImVec2 a = ImGui::GetCursorScreenPos();
    const float w = std::max(100.0f, ImGui::GetContentRegionAvail().x), h = 36.0f;
    for (std::size_t i = 0; i < table.size(); ++i) {
        const float x0 = a.x + w * static_cast<float>(i) / static_cast<float>(table.size());
        const float x1 = a.x + w * static_cast<float>(i + 1) / static_cast<float>(table.size());
        const auto& c = table[i];
        dl->AddRectFilled(ImVec2(x0, a.y), ImVec2(x1, a.y + h),
                          IM_COL32(static_cast<int>(c[0] * 255), static_cast<int>(c[1] * 255), static_cast<int>(c[2] * 255), 255));
    }
    ImVec2 prev{};
    for (int i = 0; i <= 48; ++i) {
        const double t = i / 48.0;
        const double alpha = std::min(1.0, scale * std::pow(t, exponent));
        ImVec2 p(a.x + w * static_cast<float>(t), a.y + h - static_cast<float>(alpha) * h);
        if (i > 0) dl->AddLine(prev, p, IM_COL32(255, 255, 255, 230), 2.0f);
        prev = p;
    }
    ImGui::Dummy(ImVec2(w, h + 4));
    ImGui::TextDisabled("white: opacity = opacity_scale * t^opacity_exponent");
}

}  // namespace

void draw_parameter_panel(EditorState& s) {
    if (s.selection.size() != 1) {
        ImGui::TextDisabled(s.selection.empty() ? "Select a node to see its parameters." : "Several nodes selected.");
        return;
    }
    const std::string id = *s.selection.begin();
    const NodeInstance* n = s.doc.graph().find(id);
    if (!n) return;
    if (n->subgraph) {
        ImGui::Text("%s: a group of %zu nodes", id.c_str(), n->subgraph->body.nodes.size());
        for (const auto& [name, e] : n->subgraph->inputs) ImGui::BulletText("input %s -> %s.%s", name.c_str(), e.node.c_str(), e.key.c_str());
        for (const auto& [name, e] : n->subgraph->outputs) ImGui::BulletText("output %s <- %s.%s", name.c_str(), e.node.c_str(), e.key.c_str());
        if (ImGui::Button("Ungroup")) s.doc.ungroup(id);
        return;
    }
    const NodeType* t = s.doc.registry().find(n->type);
    if (!t) {
        ImGui::TextColored(ImVec4(1, 0.4f, 0.4f, 1), "unknown node type %s", n->type.c_str());
        return;
    }
    const NodeDecl& d = t->decl;
    ImGui::Text("%s", id.c_str());
    ImGui::SameLine();
    ImGui::TextDisabled("%s (%s)", d.type.c_str(), d.category.c_str());
    ImGui::TextWrapped("%s", d.doc.c_str());
    bool shown = s.shown.count(id) > 0;
    s.targets["check:show"] = ImVec2(ImGui::GetCursorScreenPos().x + ImGui::GetFrameHeight() * 0.5f,
                                     ImGui::GetCursorScreenPos().y + ImGui::GetFrameHeight() * 0.5f);
    if (ImGui::Checkbox("show output", &shown)) {
        if (shown)
            s.shown.insert(id);
        else
            s.shown.erase(id);
    }
    ImGui::SameLine();
    if (ImGui::Button("Run to here")) s.run_to_here = id;
    ImGui::Separator();

    const auto links = s.doc.graph().links_into(id);
    for (const ParamDecl& pd : d.params) {
        ImGui::PushID(pd.key.c_str());
        const std::string label = pd.label + (pd.unit.empty() ? std::string() : " [" + pd.unit + "]");
        const auto linked = std::find_if(links.begin(), links.end(), [&](const Link* l) { return l->to.key == pd.key; });
        if (s.scroll_to == "param:" + pd.key) {
            ImGui::SetScrollHereY(0.5f);
            s.scroll_to.clear();
        }
        const ImVec2 at = ImGui::GetCursorScreenPos();
        s.targets["param:" + pd.key] = ImVec2(at.x + ImGui::GetContentRegionAvail().x * 0.3f, at.y + ImGui::GetFrameHeight() * 0.5f);
        if (linked != links.end()) {
            ImGui::Text("%s: from %s.%s", label.c_str(), (*linked)->from.node.c_str(), (*linked)->from.key.c_str());
            ImGui::PopID();
            continue;
        }
        const Value raw = literal_param_value(*n, pd);
        const std::optional<Value> v = is_empty(raw) ? std::nullopt : coerce_plain(raw, pd.type);
        const bool set_here = n->params.count(pd.key) > 0;
        ImGui::SetNextItemWidth(-150.0f);
        switch (pd.type) {
            case ValueType::Number: {
                double x = v ? std::get<double>(*v) : 0.0;
                bool changed;
                if (pd.min && pd.max && std::isfinite(*pd.min) && std::isfinite(*pd.max)) {
                    // Ranges over many decades slide logarithmically (densities, sizes in m).
                    const bool log = *pd.min > 0.0 && *pd.max / *pd.min > 1e3;
                    changed = ImGui::SliderScalar(label.c_str(), ImGuiDataType_Double, &x, &*pd.min, &*pd.max, "%.6g",
                                                  log ? ImGuiSliderFlags_Logarithmic : 0);
                } else {
                    changed = ImGui::InputDouble(label.c_str(), &x, 0.0, 0.0, "%.6g");
                }
                gesture_edges(s, "Set " + id + "." + pd.key);
                if (changed) set(s, id, pd.key, Value{x});
                break;
            }
            case ValueType::Integer: {
                std::int64_t x = v ? std::get<std::int64_t>(*v) : 0;
                bool changed;
                if (pd.min && pd.max && *pd.max - *pd.min <= 1e5) {
                    std::int64_t lo = static_cast<std::int64_t>(*pd.min), hi = static_cast<std::int64_t>(*pd.max);
                    changed = ImGui::SliderScalar(label.c_str(), ImGuiDataType_S64, &x, &lo, &hi);
                } else {
                    changed = ImGui::InputScalar(label.c_str(), ImGuiDataType_S64, &x);
                }
                gesture_edges(s, "Set " + id + "." + pd.key);
                if (changed) set(s, id, pd.key, Value{x});
                break;
            }
            case ValueType::Bool: {
                bool b = v && std::get<bool>(*v);
                if (ImGui::Checkbox(label.c_str(), &b)) set(s, id, pd.key, Value{b});
                break;
            }
            case ValueType::Enum: {
                const std::string cur = v ? std::get<std::string>(*v) : std::string();
                if (ImGui::BeginCombo(label.c_str(), cur.c_str())) {
                    for (const auto& o : pd.options) {
                        s.targets["option:" + pd.key + "=" + o] = ImGui::GetCursorScreenPos();
                        if (ImGui::Selectable(o.c_str(), o == cur)) set(s, id, pd.key, Value{o});
                    }
                    ImGui::EndCombo();
                }
                break;
            }
            case ValueType::String:
            case ValueType::FilePath: {
                std::string text = v ? std::get<std::string>(*v) : std::string();
                if (pd.type == ValueType::FilePath) ImGui::SetNextItemWidth(-180.0f);
                ImGui::InputText(label.c_str(), &text);
                gesture_edges(s, "Set " + id + "." + pd.key);
                if (ImGui::IsItemDeactivatedAfterEdit()) set(s, id, pd.key, Value{text});
                if (pd.type == ValueType::FilePath) {
                    ImGui::SameLine();
                    file_picker(s, id, pd, text);
                }
                break;
            }
            case ValueType::Vec3: {
                Vec3 x = v ? std::get<Vec3>(*v) : Vec3{};
                const bool changed = ImGui::InputScalarN(label.c_str(), ImGuiDataType_Double, x.data(), 3, nullptr, nullptr, "%.4g");
                gesture_edges(s, "Set " + id + "." + pd.key);
                if (changed) set(s, id, pd.key, Value{x});
                break;
            }
            case ValueType::Int3: {
                Int3 x = v ? std::get<Int3>(*v) : Int3{};
                const bool changed = ImGui::InputScalarN(label.c_str(), ImGuiDataType_S64, x.data(), 3);
                gesture_edges(s, "Set " + id + "." + pd.key);
                if (changed) set(s, id, pd.key, Value{x});
                break;
            }
            default: ImGui::Text("%s", label.c_str());
        }
        if (ImGui::IsItemHovered() && !pd.doc.empty()) ImGui::SetTooltip("%s", pd.doc.c_str());
        if (set_here) {
            ImGui::SameLine();
            if (ImGui::SmallButton("reset")) s.doc.reset_param(id, pd.key);
        }
        ImGui::PopID();
    }
    colormap_preview(*n, d);
}

}  // namespace pf::viewer
