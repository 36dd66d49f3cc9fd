// The editor's main loop: panels, shortcuts, live evaluation requests, autosave, the restore
// offer, event scripts, screenshots and the frame-time report.
#include "viewer/app/editor.hpp"

#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>  // key codes only; every GLFW call is in viewer/platform
#include <imgui.h>
#include <imgui_stdlib.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <numeric>
#include <sstream>
#include <stdexcept>
#include <unistd.h>

#include "core/former_keys.hpp"
#include "core/atomic_file.hpp"
#include "core/graph_json.hpp"
#include "core/subgraph.hpp"
#include "io/png/png_io.hpp"
#include "viewer/app/editor_state.hpp"
#include "viewer/app/event_script.hpp"
#include "viewer/model/autosave.hpp"

namespace pf::viewer {

namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;
using Clock = std::chrono::steady_clock;

// Below this long without a camera move the view is at rest and refines.
constexpr double kRestAfterS = 0.15;
// While the camera moves: this many slices at most, at this fraction of the view's resolution.
constexpr std::int64_t kMovingSlices = 24;
constexpr double kMovingResolution = 0.4;

std::string view_state_json(const EditorState& s) {
    json j;
    j["pan"] = {s.pan.x, s.pan.y};
    j["zoom"] = s.zoom;
    j["shown"] = std::vector<std::string>(s.shown.begin(), s.shown.end());
    json cams = json::object();
    for (const auto& [id, o] : s.orbit)
        if (o.set) cams[id] = {{"azimuth", o.azimuth}, {"elevation", o.elevation}};
    j["cameras"] = cams;
    return j.dump();
}

void apply_view_state(EditorState& s, const std::string& text) {
    if (text.empty()) return;
    json j = json::parse(text, nullptr, false);
    if (!j.is_object()) return;
    if (j.contains("pan") && j["pan"].is_array() && j["pan"].size() == 2 && j["pan"][0].is_number())
        s.pan = ImVec2(j["pan"][0].get<float>(), j["pan"][1].get<float>());
    if (j.contains("zoom") && j["zoom"].is_number()) s.zoom = std::clamp(j["zoom"].get<float>(), 0.25f, 3.0f);
    if (j.contains("shown") && j["shown"].is_array())
        for (const auto& id : j["shown"])
            if (id.is_string()) s.shown.insert(id.get<std::string>());
    if (j.contains("cameras") && j["cameras"].is_object())
        for (const auto& [id, c] : j["cameras"].items())
            if (c.is_object() && c.value("azimuth", json()).is_number() && c.value("elevation", json()).is_number())
                s.orbit[id] = OrbitOverride{c["azimuth"].get<double>(), c["elevation"].get<double>(), true};
}

// The graph the evaluation runs: subgraphs flattened, and the output view's camera and
// resolution put into the shown nodes that have such parameters.
EvaluationRequest make_request(const EditorState& s, Problems& problems) {
    EvaluationRequest r;
    r.graph = flatten_subgraphs(s.doc.graph(), problems);
    const bool moving = s.camera_moving;
    // A shown node with a scalar field output and no camera of its own is drawn by a volume
    // render node added to the evaluated graph (never to the document): a node computes the
    // picture, with the defaults from the data, and the view only displays it.
    std::vector<std::string> shown(s.shown.begin(), s.shown.end());
    for (const std::string& id : s.shown) {
        const NodeInstance* n = r.graph.find(id);
        const NodeType* t = n ? s.doc.registry().find(n->type) : nullptr;
        if (!t || t->decl.find_param("azimuth") || !s.doc.registry().find(kFieldViewType) ||
            r.graph.find(field_view_id(id)))
            continue;
        for (const auto& out : t->decl.outputs)
            if (out.type == ValueType::ScalarField3D) {
                const std::string view = field_view_id(id);
                r.graph.nodes.push_back(NodeInstance{view, kFieldViewType, {}});
                r.graph.links.push_back(Link{{id, out.key}, {view, "field"}});
                shown.push_back(view);
                break;
            }
    }
    for (const std::string& id : shown) {
        NodeInstance* n = r.graph.find(id);
        if (!n) {
            // A shown group: its exposed outputs' inner nodes are what is needed.
            if (const NodeInstance* grp = s.doc.graph().find(id); grp && grp->subgraph)
                for (const auto& [name, e] : grp->subgraph->outputs) r.targets.push_back(id + "__" + e.node);
            continue;
        }
        r.targets.push_back(id);
        const NodeType* t = s.doc.registry().find(n->type);
        if (!t) continue;
        const NodeDecl& d = t->decl;
        if (auto it = s.orbit.find(id); it != s.orbit.end() && it->second.set && d.find_param("azimuth") && d.find_param("elevation")) {
            n->params["azimuth"] = it->second.azimuth;
            n->params["elevation"] = it->second.elevation;
        }
        if (d.find_param("width") && d.find_param("height") && d.find_param("azimuth")) {
            const double f = moving ? kMovingResolution : 1.0;
            n->params["width"] = std::max<std::int64_t>(64, std::llround(s.view_width * f));
            n->params["height"] = std::max<std::int64_t>(64, std::llround(s.view_height * f));
        }
        if (const ParamDecl* sl = d.find_param("slices"); sl && moving) {
            auto cur = coerce_plain(n->params.count("slices") ? n->params.at("slices") : sl->default_value, ValueType::Integer);
            if (cur) n->params["slices"] = std::min(std::get<std::int64_t>(*cur), kMovingSlices);
        }
    }
    if (!s.run_to_here.empty() && r.graph.find(s.run_to_here)) {
        r.targets.push_back(s.run_to_here);
        r.retry_failed = true;
    }
    return r;
}

std::string request_signature(const EvaluationRequest& r) {
    std::string sig = graph_to_json_text(r.graph);
    for (const auto& t : r.targets) sig += "|" + t;
    return sig;
}

int key_code(const std::string& name) {
    if (name.size() == 1 && std::isalpha(static_cast<unsigned char>(name[0])))
        return GLFW_KEY_A + (std::tolower(static_cast<unsigned char>(name[0])) - 'a');
    if (name.size() == 1 && std::isdigit(static_cast<unsigned char>(name[0]))) return GLFW_KEY_0 + (name[0] - '0');
    static const std::map<std::string, int> named{{"delete", GLFW_KEY_DELETE}, {"enter", GLFW_KEY_ENTER},
                                                  {"escape", GLFW_KEY_ESCAPE}, {"tab", GLFW_KEY_TAB},
                                                  {"backspace", GLFW_KEY_BACKSPACE}, {"space", GLFW_KEY_SPACE}};
    if (auto it = named.find(name); it != named.end()) return it->second;
    if (name.size() >= 2 && name[0] == 'f' && std::isdigit(static_cast<unsigned char>(name[1])))
        return GLFW_KEY_F1 + std::stoi(name.substr(1)) - 1;
    return -1;
}

// Seconds since this process started (its start time in /proc/self/stat against the uptime).
double process_age_s() {
    std::ifstream stat("/proc/self/stat"), up("/proc/uptime");
    std::string text((std::istreambuf_iterator<char>(stat)), std::istreambuf_iterator<char>());
    double uptime = 0.0;
    up >> uptime;
    const auto close = text.rfind(')');  // the command name may hold spaces
    if (close == std::string::npos) return -1.0;
    std::istringstream fields(text.substr(close + 2));
    std::string f;
    for (int i = 3; i < 22 && fields >> f; ++i) {}
    unsigned long long start_ticks = 0;
    if (!(fields >> start_ticks)) return -1.0;
    return uptime - static_cast<double>(start_ticks) / static_cast<double>(::sysconf(_SC_CLK_TCK));
}

double median(std::vector<double> v) {
    if (v.empty()) return 0.0;
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
}

class EditorApp {
public:
    EditorApp(const NodeRegistry& registry, const EditorOptions& opt, Graph graph, std::ostream& out, std::ostream& err)
        : opt_(opt), out_(out), err_(err), doc_(registry, std::move(graph)),
          window_(opt.width, opt.height, "plasmaflow"),
          evaluator_(registry, fs::absolute(opt.output_dir), opt.cache_mb << 20, [] { Window::wake(); }),
          state_{doc_, window_, evaluator_}, autosave_(opt.graph_file) {
        apply_view_state(state_, doc_.graph().view_state_json);
        if (!opt.startup_notice.empty()) state_.say(opt.startup_notice);
        for (const auto& id : opt.shown) state_.shown.insert(id);
        if (!opt.events.empty()) script_ = load_event_script(opt.events);
        if (auto restorable = editor::restorable_autosave(opt.graph_file)) {
            if (opt.restore == "yes")
                restore(std::move(*restorable));
            else if (opt.restore == "ask")
                offer_restore_ = std::move(restorable);
        }
        frame_all_pending_ = doc_.graph().view_state_json.empty();
    }

    ~EditorApp() {
        for (auto& [k, img] : state_.images) window_.delete_texture(img.texture);
    }

    int run() {
        const auto started = Clock::now();
        while (!window_.should_close()) {
            // An idle editor waits for events; one with something moving (a run's progress, a camera,
            // a script) draws at most ~60 frames/s, leaving the CPU to the evaluation.
            // Also for a few frames after any input: a popup opening, a field taking the keyboard
            // focus take a frame or two each, and keys typed meanwhile must find them ready.
            const bool animate = evaluator_.busy() || !script_.empty() || !opt_.screenshot.empty() ||
                                 state_.camera_moving || quiet_frames_ < 8;
            // While a run draws, the window itself draws at most 30 times a second during an orbit
            // (its pictures) and 10 times otherwise (a refinement, a long run: only progress bars
            // move): on a software rasteriser every window frame takes CPU from the picture. A run
            // that finishes wakes the window (Window::wake), so its picture is not held back by the pace.
            const double period_s = !animate                  ? 0.25
                                    : !evaluator_.busy()      ? 1.0 / 60.0
                                    : state_.camera_moving    ? 1.0 / 30.0
                                    : had_input_recently()    ? 1.0 / 30.0
                                                              : 1.0 / 10.0;
            window_.begin_frame(period_s);
            const auto t0 = Clock::now();  // the frame's own cost, without the wait
            draw();
            Image capture;
            const bool want_capture = !pending_screenshot_.empty();
            window_.end_frame(want_capture ? &capture : nullptr);
            if (want_capture) {
                try {
                    render::write_png(pending_screenshot_, capture);
                    out_ << "screenshot: " << pending_screenshot_.string() << " (" << capture.width << " x " << capture.height << ")\n";
                } catch (const std::exception& e) {
                    err_ << "error: screenshot " << pending_screenshot_.string() << ": " << e.what() << "\n";
                    exit_code_ = 2;
                }
                pending_screenshot_.clear();
                if (screenshot_then_quit_) window_.request_close();
            }
            ++frames_;
            quiet_frames_ = had_input() ? 0 : quiet_frames_ + 1;
            frame_ms_.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
            if (first_picture_s_ < 0 && !state_.images.empty()) {
                first_picture_s_ = std::chrono::duration<double>(Clock::now() - started).count();
                first_picture_process_s_ = process_age_s();
            }
            if (const std::uint64_t gen = evaluator_.results_generation(); gen != seen_generation_) {
                seen_generation_ = gen;
                if (state_.camera_moving) moving_picture_times_.push_back(Window::time_s());
            }
            autosave_.tick(doc_);
            step_script();
            step_screenshot_mode(started);
        }
        if (doc_.modified())
            autosave_.flush(doc_);  // quitting with unsaved work: the latest of it, for the next start
        else
            autosave_.discard();  // nothing unsaved: the autosave is stale
        write_bench_report();
        return exit_code_;
    }

private:
    // Input in the last few frames: the user is doing something and wants to see it.
    bool had_input_recently() const { return quiet_frames_ < 8; }

    // Did this frame see input, or leave something open that wants the next frames soon?
    static bool had_input() {
        const ImGuiIO& io = ImGui::GetIO();
        if (io.MouseDelta.x != 0.0f || io.MouseDelta.y != 0.0f || io.MouseWheel != 0.0f || io.InputQueueCharacters.Size > 0)
            return true;
        for (bool down : io.MouseDown)
            if (down) return true;
        for (bool down : io.KeysDown)
            if (down) return true;
        return ImGui::IsAnyItemActive() || ImGui::IsPopupOpen("", ImGuiPopupFlags_AnyPopupId);
    }

    void restore(Graph g) {
        g.base_dir = doc_.graph().base_dir;
        rename_former_keys(g, doc_.registry());  // an autosave of an older version
        doc_.replace_graph(std::move(g), "Restore autosave");
        state_.say("restored the autosave " + autosave_.path().string());
    }

    void draw() {
        ImGuiIO& io = ImGui::GetIO();
        const float w = io.DisplaySize.x, h = io.DisplaySize.y;
        const float menu_h = ImGui::GetFrameHeight();
        const float status_h = ImGui::GetFrameHeight() + 6.0f;
        menu_bar();
        // The panels tile the window, whose clear colour is the window background (Window::end_frame):
        // on a software rasteriser a background per panel is a textured, blended pass over the
        // whole screen each frame, for nothing.
        const ImGuiWindowFlags fixed = ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoResize | ImGuiWindowFlags_NoCollapse |
                                       ImGuiWindowFlags_NoBringToFrontOnFocus | ImGuiWindowFlags_NoBackground;
        const float left = std::floor(w * 0.56f);
        ImGui::SetNextWindowPos(ImVec2(0, menu_h));
        ImGui::SetNextWindowSize(ImVec2(left, h - menu_h - status_h));
        ImGui::PushStyleVar(ImGuiStyleVar_WindowPadding, ImVec2(0, 0));
        ImGui::Begin("Graph", nullptr, fixed | ImGuiWindowFlags_NoScrollbar | ImGuiWindowFlags_NoScrollWithMouse);
        ImGui::PopStyleVar();
        draw_canvas(state_);
        if (frame_all_pending_) {
            frame_all();
            frame_all_pending_ = false;
        }
        ImGui::End();
        const float out_h = std::floor((h - menu_h - status_h) * 0.58f);
        ImGui::SetNextWindowPos(ImVec2(left, menu_h));
        ImGui::SetNextWindowSize(ImVec2(w - left, out_h));
        ImGui::Begin("Output", nullptr, fixed | ImGuiWindowFlags_AlwaysVerticalScrollbar);
        draw_output_view(state_);
        ImGui::End();
        ImGui::SetNextWindowPos(ImVec2(left, menu_h + out_h));
        ImGui::SetNextWindowSize(ImVec2(w - left, h - menu_h - status_h - out_h));
        ImGui::Begin("Parameters", nullptr, fixed);
        draw_parameter_panel(state_);
        ImGui::End();
        status_bar(w, h, status_h);
        shortcuts();
        restore_dialog();
        update_evaluation();
        update_title();
    }

    void menu_bar() {
        if (!ImGui::BeginMainMenuBar()) return;
        if (ImGui::BeginMenu("File")) {
            if (ImGui::MenuItem("Save", "Ctrl+S")) save();
            if (ImGui::MenuItem("Quit", "Ctrl+Q")) window_.request_close();
            ImGui::EndMenu();
        }
        if (ImGui::BeginMenu("Edit")) {
            if (ImGui::MenuItem(("Undo " + doc_.undo_name()).c_str(), "Ctrl+Z", false, doc_.can_undo())) doc_.undo();
            if (ImGui::MenuItem(("Redo " + doc_.redo_name()).c_str(), "Ctrl+Shift+Z", false, doc_.can_redo())) doc_.redo();
            ImGui::Separator();
            if (ImGui::MenuItem("Copy", "Ctrl+C")) copy();
            if (ImGui::MenuItem("Paste", "Ctrl+V")) paste();
            if (ImGui::MenuItem("Duplicate", "Ctrl+D")) duplicate();
            if (ImGui::MenuItem("Delete", "Del")) remove();
            if (ImGui::MenuItem("Group", "Ctrl+G")) group();
            ImGui::EndMenu();
        }
        if (ImGui::BeginMenu("View")) {
            if (ImGui::MenuItem("Frame all", "F")) frame_all();
            ImGui::EndMenu();
        }
        ImGui::EndMainMenuBar();
    }

    void status_bar(float w, float h, float status_h) {
        ImGui::SetNextWindowPos(ImVec2(0, h - status_h));
        ImGui::SetNextWindowSize(ImVec2(w, status_h));
        ImGui::Begin("status", nullptr,
                     ImGuiWindowFlags_NoDecoration | ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoSavedSettings |
                         ImGuiWindowFlags_NoBringToFrontOnFocus | ImGuiWindowFlags_NoBackground);
        if (evaluator_.busy()) {
            ImGui::TextColored(ImVec4(0.5f, 0.75f, 1.0f, 1.0f), "running");
            ImGui::SameLine();
        }
        if (problems_revision_ != doc_.revision()) {  // validation once per change, not per frame
            problems_ = doc_.problems();
            problems_revision_ = doc_.revision();
        }
        const Problems& problems = problems_;
        if (!problems.empty()) {
            ImGui::TextColored(ImVec4(1.0f, 0.7f, 0.3f, 1.0f), "%zu problem(s)", problems.size());
            if (ImGui::IsItemHovered()) {
                std::string all;
                for (const auto& p : problems) all += p.format() + "\n";
                ImGui::SetTooltip("%s", all.c_str());
            }
            ImGui::SameLine();
        }
        if (!state_.status.empty()) {
            if (state_.status_is_error)
                ImGui::TextColored(ImVec4(1.0f, 0.45f, 0.45f, 1.0f), "%s", state_.status.c_str());
            else
                ImGui::TextUnformatted(state_.status.c_str());
        }
        ImGui::End();
    }

    void shortcuts() {
        ImGuiIO& io = ImGui::GetIO();
        if (io.WantTextInput) return;
        const bool ctrl = io.KeyCtrl, shift = io.KeyShift;
        auto pressed = [](int key) { return ImGui::IsKeyPressed(key, false); };
        if (ctrl && pressed(GLFW_KEY_Z) && !shift) doc_.undo();
        if ((ctrl && shift && pressed(GLFW_KEY_Z)) || (ctrl && pressed(GLFW_KEY_Y))) doc_.redo();
        if (ctrl && pressed(GLFW_KEY_S)) save();
        if (ctrl && pressed(GLFW_KEY_Q)) window_.request_close();
        if (ctrl && pressed(GLFW_KEY_D)) duplicate();
        if (ctrl && pressed(GLFW_KEY_C)) copy();
        if (ctrl && pressed(GLFW_KEY_V)) paste();
        if (ctrl && !shift && pressed(GLFW_KEY_G)) group();
        if (ctrl && shift && pressed(GLFW_KEY_G))
            for (const auto& id : std::vector<std::string>(state_.selection.begin(), state_.selection.end())) doc_.ungroup(id);
        if (!ctrl && (pressed(GLFW_KEY_DELETE) || pressed(GLFW_KEY_BACKSPACE))) remove();
        if (!ctrl && pressed(GLFW_KEY_F)) frame_all();
    }

    std::vector<std::string> selected() const { return {state_.selection.begin(), state_.selection.end()}; }
    void remove() {
        if (state_.selection.empty()) return;
        doc_.remove_nodes(selected());
        state_.selection.clear();
    }
    void duplicate() {
        if (state_.selection.empty()) return;
        auto r = doc_.duplicate(selected());
        if (r.ok) state_.selection = std::set<std::string>(r.new_ids.begin(), r.new_ids.end());
    }
    void copy() {
        if (state_.selection.empty()) return;
        window_.set_clipboard(doc_.copy(selected()));
        state_.say("copied " + std::to_string(state_.selection.size()) + " node(s) as graph JSON");
    }
    void paste() {
        auto r = doc_.paste(window_.clipboard());
        if (r.ok)
            state_.selection = std::set<std::string>(r.new_ids.begin(), r.new_ids.end());
        else
            state_.say(r.message, true);
    }
    void group() {
        if (state_.selection.empty()) return;
        auto r = doc_.group(selected());
        if (r.ok)
            state_.selection = {r.new_ids.at(0)};
        else
            state_.say(r.message, true);
    }

    void save() {
        if (opt_.graph_file.empty()) {
            state_.say("untitled graph: start with `plasmaflow edit FILE.json` to save", true);
            return;
        }
        doc_.set_view_state(view_state_json(state_));
        try {
            save_graph_file(doc_.graph(), opt_.graph_file);
            doc_.mark_saved();
            autosave_.discard();
            state_.say("saved " + opt_.graph_file.string());
        } catch (const std::exception& e) {
            state_.say(std::string("save failed: ") + e.what(), true);
        }
    }

    void frame_all() {
        const Graph& g = doc_.graph();
        if (g.nodes.empty()) return;
        double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
        for (const auto& n : g.nodes) {
            EditorPosition p{};
            if (auto it = g.layout.find(n.id); it != g.layout.end()) p = it->second;
            x0 = std::min(x0, p.x);
            y0 = std::min(y0, p.y);
            x1 = std::max(x1, p.x + 200.0);
            y1 = std::max(y1, p.y + 150.0);
        }
        const ImVec2 size = state_.canvas_size;
        const double zx = (size.x - 60.0) / (x1 - x0), zy = (size.y - 60.0) / (y1 - y0);
        state_.zoom = static_cast<float>(std::clamp(std::min(zx, zy), 0.25, 1.25));
        state_.pan = ImVec2(static_cast<float>(size.x * 0.5 - (x0 + x1) * 0.5 * state_.zoom),
                            static_cast<float>(size.y * 0.5 - (y0 + y1) * 0.5 * state_.zoom));
    }

    void restore_dialog() {
        if (!offer_restore_) return;
        if (!ImGui::IsPopupOpen("Restore unsaved work?")) ImGui::OpenPopup("Restore unsaved work?");
        if (ImGui::BeginPopupModal("Restore unsaved work?", nullptr, ImGuiWindowFlags_AlwaysAutoResize)) {
            ImGui::Text("%s holds work newer than the graph file.", autosave_.path().string().c_str());
            if (ImGui::Button("Restore")) {
                restore(std::move(*offer_restore_));
                offer_restore_.reset();
                ImGui::CloseCurrentPopup();
            }
            ImGui::SameLine();
            if (ImGui::Button("Discard")) {
                autosave_.discard();
                offer_restore_.reset();
                ImGui::CloseCurrentPopup();
            }
            ImGui::EndPopup();
        }
    }

    void update_evaluation() {
        if (state_.camera_moving && Window::time_s() - state_.camera_moved_at > kRestAfterS &&
            !ImGui::IsMouseDown(ImGuiMouseButton_Left))
            state_.camera_moving = false;
        // "Run to here" stays among the targets until a run that had it has finished.
        if (!state_.run_to_here.empty() && run_to_here_request_ && evaluator_.finished_revision() >= run_to_here_request_) {
            state_.run_to_here.clear();
            run_to_here_request_ = 0;
        }
        // What the request depends on, cheaply: the document's revision and the view's state. The
        // graph is only flattened and compared when one of them moved.
        std::string key = std::to_string(doc_.revision()) + "|" + std::to_string(state_.camera_moving) + "|" +
                          std::to_string(state_.view_width) + "x" + std::to_string(state_.view_height) + "|" + state_.run_to_here;
        for (const auto& id : state_.shown) key += "|" + id;
        for (const auto& [id, o] : state_.orbit) key += "|" + id + ":" + std::to_string(o.azimuth) + "," + std::to_string(o.elevation);
        if (!edit_mark_.empty() && doc_.revision() != edit_mark_revision_) {  // mark-edit: the edit just landed
            marks_[edit_mark_] = Clock::now();
            edit_mark_.clear();
        }
        if (key == last_request_key_) return;
        last_request_key_ = std::move(key);
        Problems problems;
        EvaluationRequest r = make_request(state_, problems);
        std::string sig = request_signature(r);
        if (sig == last_signature_) return;
        last_signature_ = std::move(sig);
        r.revision = ++request_counter_;
        if (!state_.run_to_here.empty()) run_to_here_request_ = r.revision;
        // Only the camera moved (same document): let the picture in flight finish.
        const bool camera_only = doc_.revision() == requested_doc_revision_ && state_.camera_moving;
        requested_doc_revision_ = doc_.revision();
        evaluator_.request(std::move(r), !camera_only);
    }

    void update_title() {
        std::string t = "plasmaflow - " + (opt_.graph_file.empty() ? std::string("untitled") : opt_.graph_file.filename().string()) +
                        (doc_.modified() ? " *" : "");
        if (t != title_) {
            window_.set_title(t);
            title_ = t;
        }
    }

    // The evaluation is idle and what it made is on screen.
    bool settled() const {
        if (state_.camera_moving || evaluator_.busy() || evaluator_.finished_revision() != request_counter_) return false;
        const std::uint64_t gen = evaluator_.results_generation();
        for (const auto& [k, img] : state_.images)
            if (img.generation != gen) return false;
        return true;
    }

    void step_screenshot_mode(Clock::time_point started) {
        if (opt_.screenshot.empty() || screenshot_taken_) return;
        const double waited = std::chrono::duration<double>(Clock::now() - started).count();
        if (frames_ >= opt_.frames && (settled() || waited > opt_.settle_timeout_s)) {
            if (!settled()) err_ << "warning: the evaluation did not settle in " << opt_.settle_timeout_s << " s\n";
            pending_screenshot_ = opt_.screenshot;
            screenshot_then_quit_ = script_.empty();
            screenshot_taken_ = true;
        }
    }

    bool target(const std::string& name, ImVec2& at) {
        if (auto comma = name.find(','); comma != std::string::npos && std::isdigit(static_cast<unsigned char>(name[0]))) {
            at = ImVec2(std::stof(name.substr(0, comma)), std::stof(name.substr(comma + 1)));
            return true;
        }
        auto it = state_.targets.find(name);
        if (it == state_.targets.end()) return false;
        at = it->second;
        return true;
    }

    void fail(const ScriptCommand& c, const std::string& why) {
        err_ << "error: " << opt_.events.string() << ":" << c.line << ": " << c.verb << " " << c.rest << ": " << why << "\n";
        exit_code_ = 1;
        script_.clear();
        window_.request_close();
    }

    void mouse(double x, double y) { window_.inject({InputEvent::Kind::MouseMove, x, y, 0, true, 0}); }
    void button(int b, bool press) { window_.inject({InputEvent::Kind::MouseButton, 0, 0, b, press, 0}); }

    // One step of the event script per frame (a drag takes several): the editor draws between
    // steps exactly as between real events.
    void step_script() {
        if (script_.empty() || script_pos_ >= script_.size()) return;
        if (!pending_screenshot_.empty()) return;
        const ScriptCommand& c = script_[script_pos_];
        const double waited = std::chrono::duration<double>(Clock::now() - step_started_).count();
        auto next = [&] {
            ++script_pos_;
            step_frame_ = 0;
            step_started_ = Clock::now();
        };
        const int f = step_frame_++;
        if (c.verb == "frames") {
            if (f + 1 >= std::stoi(c.args[0])) next();
        } else if (c.verb == "mark") {
            marks_[c.args[0]] = Clock::now();
            next();
        } else if (c.verb == "mark-edit") {
            edit_mark_ = c.args[0];
            edit_mark_revision_ = doc_.revision();
            next();
        } else if (c.verb == "wait-idle") {
            if (f >= 2 && settled()) {
                // Every open mark gets the time from it to this settled picture (bench report).
                for (const auto& [name, at] : marks_) mark_seconds_[name] = std::chrono::duration<double>(Clock::now() - at).count();
                marks_.clear();
                next();
            }
            else if (waited > opt_.settle_timeout_s) fail(c, "the evaluation did not settle");
        } else if (c.verb == "move" || c.verb == "click") {
            ImVec2 at;
            if (!target(c.args[0], at)) return fail(c, "no such target on screen");
            const int b = c.args.size() > 1 && c.args[1] == "right" ? 1 : 0;
            // A parameter below the panel's fold is scrolled into view first, as a user would.
            if (f == 0 && c.args[0].rfind("param:", 0) == 0) state_.scroll_to = c.args[0];
            // (the scroll lands a frame after the request, the new positions a frame after that)
            if (f == 2) mouse(at.x, at.y);
            if (c.verb == "move" && f == 2) return next();
            if (f == 3) button(b, true);
            if (f == 4) button(b, false);
            if (f == 5) next();
        } else if (c.verb == "drag") {
            ImVec2 a, b;
            const int steps = c.args.size() > 2 ? std::max(1, std::stoi(c.args[2])) : 10;
            if (f == 0) {
                if (!target(c.args[0], a)) return fail(c, "no such target on screen: " + c.args[0]);
                drag_to_ = ImVec2(-1, -1);
                drag_from_ = a;
                mouse(a.x, a.y);
            } else if (f == 1) {
                button(0, true);
            } else if (f <= steps + 1) {
                if (!target(c.args[1], b)) return fail(c, "no such target on screen: " + c.args[1]);
                if (drag_to_.x < 0) drag_to_ = b;  // aim where the target was when the drag began
                const float t = static_cast<float>(f - 1) / static_cast<float>(steps);
                mouse(drag_from_.x + (drag_to_.x - drag_from_.x) * t, drag_from_.y + (drag_to_.y - drag_from_.y) * t);
            } else if (f == steps + 2) {
                button(0, false);
            } else {
                next();
            }
        } else if (c.verb == "key") {
            std::string k = c.args[0];
            int mods = 0;
            for (;;) {
                if (k.rfind("ctrl+", 0) == 0) {
                    mods |= GLFW_MOD_CONTROL;
                    k = k.substr(5);
                } else if (k.rfind("shift+", 0) == 0) {
                    mods |= GLFW_MOD_SHIFT;
                    k = k.substr(6);
                } else {
                    break;
                }
            }
            const int code = key_code(k);
            if (code < 0) return fail(c, "unknown key");
            if (f == 0) window_.inject({InputEvent::Kind::Key, 0, 0, code, true, mods});
            if (f == 1) window_.inject({InputEvent::Kind::Key, 0, 0, code, false, 0});
            if (f == 2) next();
        } else if (c.verb == "type") {
            if (f == 0)
                for (unsigned char ch : c.rest) window_.inject({InputEvent::Kind::Char, 0, 0, ch, true, 0});
            if (f == 1) next();
        } else if (c.verb == "screenshot") {
            pending_screenshot_ = c.args[0];
            screenshot_then_quit_ = false;
            next();
        } else if (c.verb == "picture" || c.verb == "expect-picture-same" || c.verb == "expect-picture-differs") {
            std::uint64_t sum = 0;
            for (const auto& [k, img] : state_.images) sum = sum * 31 + img.checksum;
            if (state_.images.empty()) return fail(c, "no picture is shown");
            if (c.verb == "picture") {
                pictures_[c.args[0]] = sum;
            } else {
                auto it = pictures_.find(c.args[0]);
                if (it == pictures_.end()) return fail(c, "no picture remembered as " + c.args[0]);
                if (c.verb == "expect-picture-same" && it->second != sum) return fail(c, "the picture differs");
                if (c.verb == "expect-picture-differs" && it->second == sum) return fail(c, "the picture is the same");
            }
            next();
        } else if (c.verb == "expect-node" || c.verb == "expect-no-node") {
            const bool has = doc_.graph().find(c.args[0]) != nullptr;
            if (has != (c.verb == "expect-node")) return fail(c, has ? "the node exists" : "no such node");
            next();
        } else if (c.verb == "expect-link" || c.verb == "expect-no-link") {
            auto from = parse_endpoint(c.args[0]);
            auto to = parse_endpoint(c.args[1]);
            if (!from || !to) return fail(c, "expected NODE.PORT NODE.KEY");
            const bool has = std::find(doc_.graph().links.begin(), doc_.graph().links.end(), Link{*from, *to}) !=
                             doc_.graph().links.end();
            if (has != (c.verb == "expect-link")) return fail(c, has ? "the link exists" : "no such link");
            next();
        } else if (c.verb == "expect-param") {
            auto e = parse_endpoint(c.args[0]);
            const NodeInstance* n = e ? doc_.graph().find(e->node) : nullptr;
            if (!n) return fail(c, "no such node");
            auto it = n->params.find(e->key);
            const std::string want = c.rest.substr(c.rest.find(c.args[1]));
            const std::string have = it == n->params.end() ? "default" : plain_to_string(it->second);
            if (have != want && !(it != n->params.end() && plain_to_string(parse_param_literal(want)) == have))
                return fail(c, "the parameter is " + have);
            next();
        } else if (c.verb == "expect-state") {
            auto states = evaluator_.states();
            auto it = states.find(c.args[0]);
            const std::string have = it == states.end() ? "not run" : run_state_name(it->second.kind);
            const bool ok = have == c.args[1] || (c.args[1] == "done" && (have == "computed" || have == "cached"));
            if (!ok) return fail(c, "the node is " + have);
            next();
        } else if (c.verb == "quit") {
            window_.request_close();
            next();
        }
    }

    void write_bench_report() {
        if (opt_.bench_report.empty()) return;
        std::vector<double> steady(frame_ms_.begin() + std::min<std::ptrdiff_t>(10, static_cast<std::ptrdiff_t>(frame_ms_.size())),
                                   frame_ms_.end());
        json j;
        j["frames"] = frames_;
        j["frame_ms_median"] = median(steady);
        j["fps"] = median(steady) > 0 ? 1000.0 / median(steady) : 0.0;
        j["first_picture_s"] = first_picture_s_;
        j["first_picture_since_process_start_s"] = first_picture_process_s_;
        j["last_run_s"] = evaluator_.last_run_seconds();
        j["marks_s"] = mark_seconds_;
        if (moving_picture_times_.size() >= 2)
            j["orbit_pictures_per_s"] = static_cast<double>(moving_picture_times_.size() - 1) /
                                        (moving_picture_times_.back() - moving_picture_times_.front());
        j["orbit_pictures"] = moving_picture_times_.size();
        json nodes = json::object();
        for (const auto& [id, st] : evaluator_.states()) nodes[id] = {{"state", run_state_name(st.kind)}, {"seconds", st.seconds}};
        j["nodes"] = nodes;
        try {
            write_file_atomically(opt_.bench_report, [&](const fs::path& tmp) { std::ofstream(tmp) << j.dump(2) << "\n"; });
        } catch (const std::exception& e) {
            err_ << "error: bench report: " << e.what() << "\n";
        }
    }

    const EditorOptions& opt_;
    std::ostream& out_;
    std::ostream& err_;
    editor::GraphDocument doc_;
    Window window_;
    Evaluator evaluator_;
    EditorState state_;
    editor::Autosaver autosave_;
    std::optional<Graph> offer_restore_;
    bool frame_all_pending_ = false;
    std::string last_signature_;
    std::string last_request_key_;
    std::uint64_t problems_revision_ = ~std::uint64_t{0};
    Problems problems_;
    std::uint64_t request_counter_ = 0;
    std::uint64_t run_to_here_request_ = 0;
    std::uint64_t requested_doc_revision_ = ~std::uint64_t{0};
    std::string title_;
    int frames_ = 0;
    int quiet_frames_ = 0;  // frames since the last input
    std::vector<double> frame_ms_;
    double first_picture_s_ = -1.0;          // since the window's start
    double first_picture_process_s_ = -1.0;  // since the process's start (exec), 10 ms resolution
    fs::path pending_screenshot_;
    bool screenshot_then_quit_ = false;
    bool screenshot_taken_ = false;
    int exit_code_ = 0;
    std::vector<ScriptCommand> script_;
    std::size_t script_pos_ = 0;
    int step_frame_ = 0;
    Clock::time_point step_started_ = Clock::now();
    ImVec2 drag_to_{-1, -1};
    ImVec2 drag_from_{-1, -1};
    std::map<std::string, std::uint64_t> pictures_;
    std::map<std::string, Clock::time_point> marks_;
    std::map<std::string, double> mark_seconds_;
    std::string edit_mark_;  // mark-edit: starts when the document next changes
    std::uint64_t edit_mark_revision_ = 0;
    // Pictures that reached the screen while the camera moved, and when (orbit rate).
    std::vector<double> moving_picture_times_;
    std::uint64_t seen_generation_ = 0;
};

}  // namespace

int run_editor(const NodeRegistry& registry, const EditorOptions& options, std::ostream& out, std::ostream& err) {
    Graph graph;
    if (options.initial_graph) {
        graph = *options.initial_graph;
    } else if (!options.graph_file.empty() && fs::exists(options.graph_file)) {
        LoadResult loaded = load_graph_file(options.graph_file);
        if (!loaded.ok()) {
            for (const auto& p : loaded.problems) err << "error: " << options.graph_file.string() << ": " << p.format() << "\n";
            return 2;
        }
        for (const std::string& w : rename_former_keys(loaded.graph, registry))
            err << "warning: " << options.graph_file.string() << ": " << w << "\n";
        graph = std::move(loaded.graph);
    } else if (!options.graph_file.empty()) {
        graph.base_dir = fs::absolute(options.graph_file).parent_path();  // a new file, saved on Ctrl+S
    }
    try {
        EditorApp app(registry, options, std::move(graph), out, err);
        return app.run();
    } catch (const std::runtime_error& e) {
        err << "error: edit: " << e.what() << "\n";
        return 2;
    }
}

}  // namespace pf::viewer
