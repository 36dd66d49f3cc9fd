#include "viewer/platform/window.hpp"

#include <glad/gl.h>
// GLFW after glad: glad provides the GL declarations, GLFW must not include its own.
#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>
#include <imgui.h>
#include <backends/imgui_impl_glfw.h>
#include <backends/imgui_impl_opengl3.h>

#include <algorithm>
#include <cstdlib>
#include <utility>
#include <stdexcept>
#include <vector>

namespace pf::viewer {

namespace {

std::string& glfw_error_text() {
    thread_local std::string text;
    return text;
}

void on_glfw_error(int code, const char* description) {
    glfw_error_text() = "GLFW error " + std::to_string(code) + ": " + (description ? description : "?");
}

}  // namespace

struct Window::Impl {
    GLFWwindow* window = nullptr;
    GladGLContext gl{};
    ImGuiContext* imgui = nullptr;
    struct Scripted {
        bool active = false;
        float mouse_x = -1.0f, mouse_y = -1.0f;
        bool buttons[5] = {};
        bool keys[512] = {};
        int mods = 0;
        std::vector<unsigned> chars;
        float wheel = 0.0f;
    } scripted;
    void apply_scripted_input();
    // Dear ImGui 1.86 reads keys as held-or-not once per frame, so a press and its release that
    // arrive between two frames (a quick tap while the editor is busy, xdotool) would be lost, and
    // so would a modifier released in the same batch: releases after a press since the last frame
    // wait for the next one.
    std::vector<int> pressed_since_frame;
    std::vector<std::pair<int, int>> deferred_releases;  // key, mods
    double frame_began_s = -1.0;  // glfwGetTime() when the previous frame began
    static void on_key(GLFWwindow* w, int key, int scancode, int action, int mods);
};

void Window::Impl::on_key(GLFWwindow* w, int key, int scancode, int action, int mods) {
    auto* self = static_cast<Impl*>(glfwGetWindowUserPointer(w));
    if (self && action == GLFW_PRESS) self->pressed_since_frame.push_back(key);
    // Any release after a press since the last frame waits: for the tapped key itself, and for a
    // modifier let go together with it (xdotool's ctrl+s ends "ctrl up, s up"), so that the frame
    // sees the chord as it was pressed.
    if (self && action == GLFW_RELEASE && (!self->pressed_since_frame.empty() || !self->deferred_releases.empty())) {
        self->deferred_releases.emplace_back(key, mods);
        return;
    }
    ImGui_ImplGlfw_KeyCallback(w, key, scancode, action, mods);
}

std::string window_unavailable_reason() {
    const char* display = std::getenv("DISPLAY");
    const char* wayland = std::getenv("WAYLAND_DISPLAY");
    if ((!display || !*display) && (!wayland || !*wayland))
        return "no display (DISPLAY is not set): run under X, or headless with xvfb-run";
    return {};
}

Window::Window(int width, int height, const std::string& title) : impl_(std::make_unique<Impl>()) {
    if (std::string why = window_unavailable_reason(); !why.empty()) throw std::runtime_error(why);
    glfwSetErrorCallback(on_glfw_error);
    if (!glfwInit()) throw std::runtime_error("glfwInit failed: " + glfw_error_text());
    glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 3);
    glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 3);
    glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
    glfwWindowHint(GLFW_OPENGL_FORWARD_COMPAT, GLFW_TRUE);
    impl_->window = glfwCreateWindow(width, height, title.c_str(), nullptr, nullptr);
    if (!impl_->window) {
        std::string why = glfw_error_text();
        glfwTerminate();
        throw std::runtime_error("glfwCreateWindow (OpenGL 3.3 core) failed: " + why);
    }
    glfwMakeContextCurrent(impl_->window);
    glfwSwapInterval(0);  // the editor paces itself (it waits for events when idle)
    if (!gladLoadGLContext(&impl_->gl, glfwGetProcAddress)) {
        glfwDestroyWindow(impl_->window);
        glfwTerminate();
        throw std::runtime_error("loading OpenGL 3.3 functions for the window failed");
    }
    IMGUI_CHECKVERSION();
    impl_->imgui = ImGui::CreateContext();
    ImGui::GetIO().IniFilename = nullptr;  // window placement is the graph's layout, not imgui.ini
    ImGui::StyleColorsDark();
    ImGui_ImplGlfw_InitForOpenGL(impl_->window, true);
    glfwSetWindowUserPointer(impl_->window, impl_.get());
    glfwSetKeyCallback(impl_->window, Impl::on_key);  // in front of the backend's (see on_key)
    ImGui_ImplOpenGL3_Init("#version 330 core");
}

Window::~Window() {
    ImGui_ImplOpenGL3_Shutdown();
    ImGui_ImplGlfw_Shutdown();
    ImGui::DestroyContext(impl_->imgui);
    glfwDestroyWindow(impl_->window);
    glfwTerminate();
}

bool Window::should_close() const { return glfwWindowShouldClose(impl_->window); }
void Window::wake() { glfwPostEmptyEvent(); }
void Window::request_close() { glfwSetWindowShouldClose(impl_->window, GLFW_TRUE); }
void Window::set_title(const std::string& title) { glfwSetWindowTitle(impl_->window, title.c_str()); }

void Window::begin_frame(double period_s) {
    // Releases held back from the last frame land now, before this frame's events.
    impl_->pressed_since_frame.clear();
    const bool released = !impl_->deferred_releases.empty();
    for (auto [key, mods] : std::exchange(impl_->deferred_releases, {}))
        ImGui_ImplGlfw_KeyCallback(impl_->window, key, glfwGetKeyScancode(key), GLFW_RELEASE, mods);
    const double left_s = impl_->frame_began_s < 0.0 ? 0.0 : impl_->frame_began_s + period_s - glfwGetTime();
    if (period_s > 0.0 && left_s > 0.0 && !released)  // a held-back release is drawn at once, without waiting
        glfwWaitEventsTimeout(left_s);
    else
        glfwPollEvents();
    impl_->frame_began_s = glfwGetTime();
    ImGui_ImplOpenGL3_NewFrame();
    ImGui_ImplGlfw_NewFrame();
    impl_->apply_scripted_input();
    ImGui::NewFrame();
}

void Window::end_frame(Image* capture) {
    ImGui::Render();
    int w = 0, h = 0;
    glfwGetFramebufferSize(impl_->window, &w, &h);
    auto& gl = impl_->gl;
    gl.Viewport(0, 0, w, h);
    // The window background's colour, opaque: the editor's panels draw no background of their own.
    const ImVec4 bg = ImGui::GetStyle().Colors[ImGuiCol_WindowBg];
    gl.ClearColor(bg.x, bg.y, bg.z, 1.0f);
    gl.Clear(GL_COLOR_BUFFER_BIT);
    ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());
    if (capture && w > 0 && h > 0) {
        capture->width = static_cast<std::size_t>(w);
        capture->height = static_cast<std::size_t>(h);
        std::vector<std::uint8_t> bottom_up(static_cast<std::size_t>(w) * static_cast<std::size_t>(h) * 4);
        gl.PixelStorei(GL_PACK_ALIGNMENT, 1);
        gl.ReadBuffer(GL_BACK);
        gl.ReadPixels(0, 0, w, h, GL_RGBA, GL_UNSIGNED_BYTE, bottom_up.data());
        capture->rgba.resize(bottom_up.size());
        const std::size_t row = static_cast<std::size_t>(w) * 4;
        for (int y = 0; y < h; ++y)
            std::copy_n(bottom_up.data() + static_cast<std::size_t>(h - 1 - y) * row, row,
                        capture->rgba.data() + static_cast<std::size_t>(y) * row);
    }
    glfwSwapBuffers(impl_->window);
}

void Window::inject(const InputEvent& e) {
    auto& in = impl_->scripted;
    in.active = true;
    switch (e.kind) {
        case InputEvent::Kind::MouseMove:
            in.mouse_x = static_cast<float>(e.x);
            in.mouse_y = static_cast<float>(e.y);
            break;
        case InputEvent::Kind::MouseButton:
            if (e.button_or_key >= 0 && e.button_or_key < 5) in.buttons[e.button_or_key] = e.press;
            break;
        case InputEvent::Kind::Key:
            if (e.button_or_key >= 0 && e.button_or_key < 512) in.keys[e.button_or_key] = e.press;
            in.mods = e.press ? e.mods : 0;
            break;
        case InputEvent::Kind::Char:
            in.chars.push_back(static_cast<unsigned>(e.button_or_key));
            break;
        case InputEvent::Kind::Scroll:
            in.wheel += static_cast<float>(e.y);
            break;
    }
}

void Window::Impl::apply_scripted_input() {
    if (!scripted.active) return;
    ImGuiIO& io = ImGui::GetIO();
    io.MousePos = ImVec2(scripted.mouse_x, scripted.mouse_y);
    for (int i = 0; i < 5; ++i) io.MouseDown[i] = scripted.buttons[i];
    for (int k = 0; k < 512; ++k) io.KeysDown[k] = scripted.keys[k];
    io.KeyCtrl = (scripted.mods & GLFW_MOD_CONTROL) != 0;
    io.KeyShift = (scripted.mods & GLFW_MOD_SHIFT) != 0;
    io.KeyAlt = (scripted.mods & GLFW_MOD_ALT) != 0;
    io.KeySuper = false;
    for (unsigned c : scripted.chars) io.AddInputCharacter(c);
    scripted.chars.clear();
    io.MouseWheel += scripted.wheel;
    scripted.wheel = 0.0f;
}

int Window::width() const {
    int w = 0, h = 0;
    glfwGetFramebufferSize(impl_->window, &w, &h);
    return w;
}

int Window::height() const {
    int w = 0, h = 0;
    glfwGetFramebufferSize(impl_->window, &w, &h);
    return h;
}

unsigned Window::upload_texture(const Image& image, unsigned texture) {
    auto& gl = impl_->gl;
    GLuint t = texture;
    if (t == 0) {
        gl.GenTextures(1, &t);
        gl.BindTexture(GL_TEXTURE_2D, t);
        gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
        gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
        gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
        gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    } else {
        gl.BindTexture(GL_TEXTURE_2D, t);
    }
    gl.PixelStorei(GL_UNPACK_ALIGNMENT, 1);
    gl.TexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, static_cast<GLsizei>(image.width), static_cast<GLsizei>(image.height), 0,
                  GL_RGBA, GL_UNSIGNED_BYTE, image.rgba.data());
    return t;
}

void Window::delete_texture(unsigned texture) {
    GLuint t = texture;
    if (t) impl_->gl.DeleteTextures(1, &t);
}

std::string Window::clipboard() const {
    const char* s = glfwGetClipboardString(impl_->window);
    return s ? s : "";
}

void Window::set_clipboard(const std::string& text) { glfwSetClipboardString(impl_->window, text.c_str()); }

double Window::time_s() { return glfwGetTime(); }

}  // namespace pf::viewer
