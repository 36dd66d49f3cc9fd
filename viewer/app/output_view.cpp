// The output view: what the shown nodes produced, displayed, never computed here. Images (a
// VolumeRender's picture, a Slice) are uploaded as textures; numbers, strings, histograms and the
// grids of fields are listed. Dragging the picture of a node with azimuth/elevation parameters
// orbits its camera: the view's camera goes into the evaluated graph (not the document), coarse
// while it moves and refined at rest (viewer/app/editor.cpp).
#include <algorithm>
#include <cfloat>
#include <cmath>
#include <cstdint>
#include <cstdio>

#include "viewer/app/editor_state.hpp"

namespace pf::viewer {

namespace {

std::uint64_t fnv1a(const std::vector<std::uint8_t>& bytes) {
    std::uint64_t h = 1469598103934665603ull;
    for (std::uint8_t b : bytes) {
        h ^= b;
        h *= 1099511628211ull;
    }
    return h;
}

bool orbits(const NodeDecl* d) { return d && d->find_param("azimuth") && d->find_param("elevation"); }

void describe_value(const std::string& key, const Value& v) {
    if (const double* x = std::get_if<double>(&v)) {
        ImGui::Text("%s = %.6g", key.c_str(), *x);
    } else if (const std::int64_t* i = std::get_if<std::int64_t>(&v)) {
        ImGui::Text("%s = %lld", key.c_str(), static_cast<long long>(*i));
    } else if (const std::string* str = std::get_if<std::string>(&v)) {
        ImGui::TextWrapped("%s: %s", key.c_str(), str->c_str());
    } else if (const auto* f = std::get_if<std::shared_ptr<const ScalarField3D>>(&v); f && *f) {
        const auto& g = (*f)->grid();
        ImGui::Text("%s: scalar field %zu x %zu x %zu", key.c_str(), g.dims[0], g.dims[1], g.dims[2]);
    } else if (const auto* vf = std::get_if<std::shared_ptr<const VectorField3D>>(&v); vf && *vf) {
        const auto& g = (*vf)->grid();
        ImGui::Text("%s: vector field %zu x %zu x %zu", key.c_str(), g.dims[0], g.dims[1], g.dims[2]);
    } else if (const auto* m = std::get_if<std::shared_ptr<const TriangleMesh>>(&v); m && *m) {
        ImGui::Text("%s: mesh, %zu triangles", key.c_str(), (*m)->triangles.size());
    } else if (const auto* h = std::get_if<std::shared_ptr<const Histogram>>(&v); h && *h) {
        std::vector<float> counts((*h)->counts.begin(), (*h)->counts.end());
        ImGui::PlotHistogram(key.c_str(), counts.data(), static_cast<int>(counts.size()), 0, nullptr, 0.0f, FLT_MAX,
                             ImVec2(0, 60));
    }
}

}  // namespace

void draw_output_view(EditorState& s) {
    const ImVec2 avail = ImGui::GetContentRegionAvail();
    s.view_width = std::max(64, static_cast<int>(avail.x));
    s.view_height = std::max(64, static_cast<int>(avail.y) - 30);
    s.targets["output"] = ImVec2(ImGui::GetCursorScreenPos().x + avail.x * 0.5f, ImGui::GetCursorScreenPos().y + avail.y * 0.5f);
    if (s.shown.empty()) {
        ImGui::TextDisabled("No output shown: right-click a node > Show output, or tick \"show output\".");
        return;
    }
    const std::uint64_t generation = s.evaluator.results_generation();
    for (const std::string& id : std::vector<std::string>(s.shown.begin(), s.shown.end())) {
        const NodeInstance* n = s.doc.graph().find(id);
        if (!n) {
            s.shown.erase(id);
            continue;
        }
        const NodeType* t = s.doc.registry().find(n->type);
        ValueMap outputs = s.evaluator.outputs(id);
        // A field drawn by its view node (editor.cpp): that node's picture and camera.
        std::string camera_node = id;
        if (ValueMap view = s.evaluator.outputs(field_view_id(id)); !view.empty()) {
            for (auto& [k, v] : view)
                if (std::holds_alternative<std::shared_ptr<const Image>>(v)) outputs[k] = v;
            camera_node = field_view_id(id);
            t = s.doc.registry().find(kFieldViewType);
        }
        ImGui::PushID(id.c_str());
        ImGui::Text("%s", id.c_str());
        if (outputs.empty()) {
            ImGui::SameLine();
            ImGui::TextDisabled("(no result yet)");
        }
        auto is_picture = [](const Value& v) {
            const auto* img = std::get_if<std::shared_ptr<const Image>>(&v);
            return img && *img && (*img)->width > 0;
        };
        // Pictures first, sized to the view; the other outputs listed under them.
        for (const auto& [key, v] : outputs) {
            if (!is_picture(v)) continue;
            const auto* img = std::get_if<std::shared_ptr<const Image>>(&v);
            ShownImage& shown = s.images[id + "." + key];
            if (shown.generation != generation || shown.texture == 0) {
                shown.texture = s.window.upload_texture(**img, shown.texture);
                shown.width = (*img)->width;
                shown.height = (*img)->height;
                shown.generation = generation;
                shown.checksum = fnv1a((*img)->rgba);
            }
            const float sx = static_cast<float>(s.view_width) / static_cast<float>(shown.width);
            const float sy = static_cast<float>(s.view_height) / static_cast<float>(shown.height);
            const float scale = std::min(sx, sy);
            const ImVec2 size(static_cast<float>(shown.width) * scale, static_cast<float>(shown.height) * scale);
            const ImVec2 at = ImGui::GetCursorScreenPos();
            ImGui::Image(reinterpret_cast<ImTextureID>(static_cast<std::intptr_t>(shown.texture)), size);
            ImGui::SetCursorScreenPos(at);
            ImGui::InvisibleButton("picture", size);  // makes the picture draggable
            s.targets["output:" + id] = ImVec2(at.x + size.x * 0.5f, at.y + size.y * 0.5f);
            if (orbits(t ? &t->decl : nullptr)) {
                OrbitOverride& o = s.orbit[camera_node];
                if (!o.set) {
                    auto number = [&](const char* k) {
                        const ParamDecl* pd = t->decl.find_param(k);
                        const bool own = camera_node == id && n->params.count(k);
                        auto c = coerce_plain(own ? n->params.at(k) : pd->default_value, ValueType::Number);
                        return c ? std::get<double>(*c) : 0.0;
                    };
                    o.azimuth = number("azimuth");
                    o.elevation = number("elevation");
                    o.set = true;
                }
                if (ImGui::IsItemActive() && ImGui::IsMouseDragging(ImGuiMouseButton_Left, 1.0f)) {
                    const ImVec2 d = ImGui::GetIO().MouseDelta;
                    if (d.x != 0.0f || d.y != 0.0f) {
                        o.azimuth = std::fmod(o.azimuth - d.x * 0.4 + 720.0, 720.0) - 360.0;
                        o.elevation = std::clamp(o.elevation + d.y * 0.3, -89.0, 89.0);
                        s.camera_moving = true;
                        s.camera_moved_at = Window::time_s();
                    }
                }
                if (ImGui::IsItemHovered()) ImGui::SetTooltip("drag to orbit (azimuth %.1f, elevation %.1f deg)", o.azimuth, o.elevation);
            }
        }
        for (const auto& [key, v] : outputs)
            if (!is_picture(v)) describe_value(key, v);
        ImGui::PopID();
    }
}

}  // namespace pf::viewer
