// The editor's window, for real: under an Xvfb the test starts itself (on a free display), the
// built `plasmaflow` opens graphs, draws, takes screenshots through the program, and is driven by
// input events (an event script) to add a node, connect two pins, change a parameter, see the
// picture change, undo it and see it revert, and quit cleanly. Each run is a subprocess with its
// output in a file (a crash at exit shows as an exit code, not as a dead test binary).
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "core/graph_json.hpp"
#include "io/png/png_io.hpp"
#include "tests/support/files.hpp"

namespace pf {
namespace {
namespace editor_window_test {

namespace fs = std::filesystem;
using test::file_text;

// In the sanitizer build the editor runs with leak detection off, and only there: Mesa's GLX
// driver (llvmpipe, swrast_dri) leaves 2 x 56 bytes at exit whose allocation stacks end in
// JIT-compiled code, so no suppression can name them, and the slow unwinder that could deadlocks
// inside libgcc while LLVM registers the JIT's frames. Every other ASan and UBSan check stays on
// (a report aborts: a non-zero exit fails the test); the editing model and the evaluator are
// leak-checked in-process by their own tests (graph_document_test.cpp, evaluator_test.cpp).
const char* const kGuiEnv = "ASAN_OPTIONS=detect_leaks=0:halt_on_error=1:abort_on_error=1 ";

bool have_program(const char* name) {
    return std::system(("command -v " + std::string(name) + " >/dev/null 2>&1").c_str()) == 0;
}

// An Xvfb on the first free display from :91, stopped when the object goes.
class VirtualDisplay {
public:
    VirtualDisplay() {
        if (!have_program("Xvfb")) return;
        for (int n = 91; n < 160; ++n) {
            if (fs::exists("/tmp/.X" + std::to_string(n) + "-lock") || fs::exists("/tmp/.X11-unix/X" + std::to_string(n))) continue;
            pid_ = ::fork();
            if (pid_ == 0) {
                const std::string d = ":" + std::to_string(n);
                std::freopen("/dev/null", "w", stdout);
                std::freopen("/dev/null", "w", stderr);
                ::execlp("Xvfb", "Xvfb", d.c_str(), "-screen", "0", "1600x1000x24", "-nolisten", "tcp", static_cast<char*>(nullptr));
                ::_exit(127);
            }
            // Ours only when the lock names our server: with tests in parallel (ctest -j), another
            // test's Xvfb can take the number first, and its socket appears while ours is still
            // starting (then to fail on the lock); using that display, this test would lose its X
            // connection when the other test ends and stops its server.
            const fs::path socket = "/tmp/.X11-unix/X" + std::to_string(n);
            const fs::path lock = "/tmp/.X" + std::to_string(n) + "-lock";
            auto lock_holder = [&] {
                std::ifstream f(lock);
                long holder = -1;
                f >> holder;
                return f ? holder : -1L;
            };
            bool ours = false;
            for (int i = 0; i < 100; ++i) {
                int status = 0;
                if (::waitpid(pid_, &status, WNOHANG) == pid_) {  // lost the race for the number
                    pid_ = -1;
                    break;
                }
                if (fs::exists(socket) && lock_holder() == static_cast<long>(pid_)) {
                    ours = true;
                    break;
                }
                std::this_thread::sleep_for(std::chrono::milliseconds(100));
            }
            if (ours) {
                display_ = ":" + std::to_string(n);
                return;
            }
            stop();
        }
    }
    ~VirtualDisplay() { stop(); }
    const std::string& display() const { return display_; }

private:
    void stop() {
        if (pid_ > 0) {
            ::kill(pid_, SIGTERM);
            ::waitpid(pid_, nullptr, 0);
        }
        pid_ = -1;
    }
    pid_t pid_ = -1;
    std::string display_;
};

class EditorWindowTest : public ::testing::Test {
protected:
    fs::path dir = fs::temp_directory_path() / ("pf_editor_" + std::to_string(::getpid()) + "_" +
                                                ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::unique_ptr<VirtualDisplay> x;

    void SetUp() override {
        fs::remove_all(dir);
        fs::create_directories(dir);
        x = std::make_unique<VirtualDisplay>();
        if (x->display().empty()) GTEST_SKIP() << "no Xvfb here (Debian package xvfb): the window is not tested";
    }
    void TearDown() override { fs::remove_all(dir); }

    // A small wakefield into a volume render; `linked` = the two are connected.
    fs::path write_graph(bool linked, bool shown) {
        std::string text = R"({"format": "plasmaflow-graph", "version": 1,
          "nodes": [
            {"id": "wake", "type": "SyntheticWakefield", "params": {"dims": [40, 56, 56], "particles_per_species": 0}})";
        if (linked) text += R"(, {"id": "render", "type": "VolumeRender", "params": {"slices": 48}})";
        text += R"(], "links": [)";
        if (linked) text += R"({"from": "wake.rho", "to": "render.field"})";
        text += R"(], "layout": {"wake": [20, 60])";
        if (linked) text += R"(, "render": [300, 60])";
        text += std::string(R"(, "@view": {"pan": [40, 40], "zoom": 1, "shown": [)") + (shown && linked ? R"("render")" : "") + "]}}}";
        const fs::path f = dir / "g.json";
        std::ofstream(f) << text;
        return f;
    }

    int editor(const std::string& args, std::string& log) {
        const fs::path out = dir / "editor.log";
        const std::string cmd = "cd " + dir.string() + " && " + kGuiEnv + "DISPLAY=" + x->display() + " timeout -k 5 240 " +
                                PLASMAFLOW_CLI_EXE + " edit " + args + " > " + out.string() + " 2>&1";
        const int status = std::system(cmd.c_str());
        log = file_text(out);
        return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    }
};

struct Rgb {
    int r, g, b;
};
Rgb pixel(const Image& im, std::size_t x, std::size_t y) {
    const std::uint8_t* p = &im.rgba[(y * im.width + x) * 4];
    return {p[0], p[1], p[2]};
}
bool near(Rgb a, Rgb b, int tol = 12) { return std::abs(a.r - b.r) <= tol && std::abs(a.g - b.g) <= tol && std::abs(a.b - b.b) <= tol; }
// Pixels in the rectangle close to `c`.
std::size_t count_near(const Image& im, std::size_t x0, std::size_t y0, std::size_t x1, std::size_t y1, Rgb c, int tol = 12) {
    std::size_t n = 0;
    for (std::size_t y = y0; y < y1 && y < im.height; ++y)
        for (std::size_t x = x0; x < x1 && x < im.width; ++x) n += near(pixel(im, x, y), c, tol);
    return n;
}

TEST_F(EditorWindowTest, OpensAGraphAndDrawsNodesLinksAndTheOutputView) {
    const fs::path g = write_graph(true, true);
    std::string log;
    ASSERT_EQ(editor(g.string() + " --size 1200x760 --screenshot shot.png --frames 3", log), 0) << log;
    EXPECT_NE(log.find("screenshot: shot.png (1200 x 760)"), std::string::npos) << log;
    const Image im = render::read_png(dir / "shot.png");
    ASSERT_EQ(im.width, 1200u);
    ASSERT_EQ(im.height, 760u);
    // The canvas starts under the menu bar and the Graph window's title (19 px each); pan (40, 40).
    // The wakefield's header (Sources, green) and the render's (Rendering, red) at their layout,
    // each 200 x 24 px with the title text in it.
    const std::size_t top = 19 + 19 + 40 + 60;
    EXPECT_GT(count_near(im, 40 + 20 + 4, top + 3, 40 + 20 + 196, top + 21, {60, 110, 70}), 2000u);
    EXPECT_GT(count_near(im, 40 + 300 + 4, top + 3, 40 + 300 + 196, top + 21, {125, 55, 60}), 2000u);
    // The link between them (rho's pin to field's pin), in the colour of scalar fields.
    EXPECT_GT(count_near(im, 40 + 220 + 8, top + 24, 40 + 300 - 8, top + 24 + 20, {90, 170, 255}, 30), 20u);
    // The output view (right column, top): a picture, not the empty panel.
    std::size_t lit = 0;
    for (std::size_t y = 80; y < 400; ++y)
        for (std::size_t x = 700; x < 1190; ++x) {
            Rgb p = pixel(im, x, y);
            lit += (p.r + p.g + p.b) > 120 && !(std::abs(p.r - p.g) < 6 && std::abs(p.g - p.b) < 6);
        }
    EXPECT_GT(lit, 3000u) << "the volume's colours in the output view";
    // The headless run of the same graph ignores the editor's view state.
    LoadResult loaded = load_graph_file(g);
    ASSERT_TRUE(loaded.ok());
    EXPECT_FALSE(loaded.graph.view_state_json.empty());
}

TEST_F(EditorWindowTest, InputEventsAddConnectEditUndoAndQuit) {
    const fs::path g = write_graph(false, false);
    const fs::path script = dir / "events.txt";
    std::ofstream(script) << R"(# add a VolumeRender from the searchable menu, at the cursor
frames 3
move 420,300
key tab
frames 2
type VolumeRender
key enter
frames 2
expect-node volume_render
# connect the wakefield's rho to its field input
drag pin:wake.rho pin:volume_render.field
expect-link wake.rho volume_render.field
# show its output and wait for the picture
click node:volume_render
click check:show
wait-idle
expect-state volume_render done
picture before
# change a parameter in the panel: the colour map
click param:colour_map
frames 2
click option:colour_map=hot
wait-idle
expect-param volume_render.colour_map "hot"
expect-picture-differs before
screenshot edited.png
# undo: the parameter and the picture come back
key ctrl+z
wait-idle
expect-param volume_render.colour_map default
expect-picture-same before
key ctrl+z
expect-no-link wake.rho volume_render.field
key ctrl+shift+z
expect-link wake.rho volume_render.field
screenshot final.png
key ctrl+q
)";
    std::string log;
    ASSERT_EQ(editor(g.string() + " --size 1200x760 --events " + script.string(), log), 0) << log;
    EXPECT_TRUE(fs::exists(dir / "edited.png")) << log;
    EXPECT_TRUE(fs::exists(dir / "final.png")) << log;
    // Quitting with unsaved changes keeps them in the autosave, for the next start to offer.
    ASSERT_TRUE(fs::exists(dir / "g.json.autosave")) << log;
    // The next start restores it (here without asking): the added node and its link are back.
    const fs::path check = dir / "restored.txt";
    std::ofstream(check) << "frames 3\nexpect-node volume_render\nexpect-link wake.rho volume_render.field\nquit\n";
    ASSERT_EQ(editor(g.string() + " --restore yes --events " + check.string(), log), 0) << log;
    // --restore no: the graph as saved, and the stale autosave is gone after a clean quit.
    std::ofstream(check) << "frames 3\nexpect-no-node volume_render\nquit\n";
    ASSERT_EQ(editor(g.string() + " --restore no --events " + check.string(), log), 0) << log;
    EXPECT_FALSE(fs::exists(dir / "g.json.autosave")) << log;
}

TEST_F(EditorWindowTest, ABadScriptCheckFailsWithTheLineAndNoWindowIsAClearError) {
    const fs::path g = write_graph(true, false);
    const fs::path script = dir / "bad.txt";
    std::ofstream(script) << "frames 2\nexpect-node nobody\n";
    std::string log;
    EXPECT_EQ(editor(g.string() + " --events " + script.string(), log), 1) << log;
    EXPECT_NE(log.find("bad.txt:2: expect-node nobody: no such node"), std::string::npos) << log;
    const std::string cmd = std::string("cd ") + dir.string() + " && env -u DISPLAY " + kGuiEnv + PLASMAFLOW_CLI_EXE + " edit " +
                            g.string() + " > nodisplay.log 2>&1";
    const int status = std::system(cmd.c_str());
    EXPECT_EQ(WEXITSTATUS(status), 2);
    EXPECT_NE(file_text(dir / "nodisplay.log").find("no display"), std::string::npos) << file_text(dir / "nodisplay.log");
}

TEST_F(EditorWindowTest, RealXEventsFromXdotoolAddANodeSaveAndQuit) {
    if (!have_program("xdotool")) GTEST_SKIP() << "no xdotool here (Debian package xdotool)";
    const fs::path g = write_graph(true, false);
    // The editor in the background; xdotool waits for its window, then types as a user would: the
    // pointer over the canvas, Tab for the add-node menu, a search, Enter, Ctrl+S, Ctrl+Q. Without
    // a window manager the keyboard focus follows the pointer.
    const std::string script = "set -e\ncd " + dir.string() + "\nexport DISPLAY=" + x->display() + "\nexport " + std::string(kGuiEnv) + "\n(timeout -k 5 120 " +
                               PLASMAFLOW_CLI_EXE + " edit g.json --size 1000x700 > editor.log 2>&1; echo $? > editor.rc) &\n" +
                               "timeout 60 xdotool search --sync --onlyvisible --name 'plasmaflow' > /dev/null && sleep 1 && "
                               "xdotool mousemove 300 500 && sleep 0.5 && xdotool key Tab && sleep 0.5 && "
                               "xdotool type Magnitude && sleep 0.3 && xdotool key Return && sleep 0.5 && "
                               "xdotool key ctrl+s && sleep 0.5 && xdotool key ctrl+q\nwait";
    std::ofstream(dir / "drive.sh") << script << "\n";
    ASSERT_EQ(std::system(("bash " + (dir / "drive.sh").string() + " > " + (dir / "xdotool.log").string() + " 2>&1").c_str()), 0)
        << file_text(dir / "xdotool.log");
    EXPECT_EQ(file_text(dir / "editor.rc"), "0\n") << file_text(dir / "editor.log");
    LoadResult saved = load_graph_file(g);
    ASSERT_TRUE(saved.ok()) << file_text(dir / "editor.log");
    ASSERT_TRUE(saved.graph.find("magnitude")) << "the node added through real key events was saved\n" << file_text(g);
    EXPECT_EQ(saved.graph.find("magnitude")->type, "Magnitude");
    EXPECT_FALSE(fs::exists(dir / "g.json.autosave")) << "saved, then quit: no stale autosave";
}

}  // namespace editor_window_test
}  // namespace
}  // namespace pf
