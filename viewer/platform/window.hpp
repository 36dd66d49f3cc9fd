// The editor's window: GLFW 3 + Dear ImGui (Debian's libimgui.a with its GLFW and OpenGL3
// backends) on the main thread. Every GLFW and GL call of the viewer is in viewer/platform/.
// The window's context is its own: images rendered elsewhere (the render thread) arrive as CPU
// pixels and are uploaded here as 2D textures.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "core/data_types.hpp"

namespace pf::viewer {

// One synthetic input event (the event scripts of the tests and of `--events`). Dear ImGui 1.86's
// GLFW backend reads the cursor and the buttons by polling GLFW each frame, so synthetic events
// go in where the backend's readings go: once a script has sent one, the window's ImGui input
// (mouse position, buttons, keys, modifiers, typed characters, wheel) is the script's, set right
// after the backend's own update every frame, and everything downstream (hit tests, drags,
// shortcuts, text fields) runs as for real events. Real X events (xdotool) go the normal way.
struct InputEvent {
    enum class Kind { MouseMove, MouseButton, Key, Char, Scroll } kind = Kind::MouseMove;
    double x = 0.0, y = 0.0;  // MouseMove: window pixels; Scroll: offsets
    int button_or_key = 0;    // MouseButton: 0 left, 1 right, 2 middle; Key: GLFW_KEY_*; Char: code point
    bool press = true;
    int mods = 0;             // GLFW_MOD_* held (Key events)
};

class Window {
public:
    // Throws std::runtime_error naming the failing call (no display, no GL 3.3 context).
    Window(int width, int height, const std::string& title);
    ~Window();
    Window(const Window&) = delete;
    Window& operator=(const Window&) = delete;

    bool should_close() const;
    void request_close();
    void set_title(const std::string& title);
    // Polls events (`period_s` <= 0), or waits for one until `period_s` after the previous frame
    // began (a frame pace, not a pause after each frame: a frame that took 20 ms of a 33 ms period
    // waits 13 ms), then starts an ImGui frame. wake() ends the wait early.
    void begin_frame(double period_s = 0.0);
    // Draws the ImGui frame; `capture` (when not null) gets the frame's pixels, top row first;
    // then swaps.
    void end_frame(Image* capture = nullptr);
    void inject(const InputEvent& e);
    int width() const;   // framebuffer pixels
    int height() const;

    // Uploads RGBA8 pixels into a 2D texture (a new one when `texture` is 0); returns its name,
    // usable as an ImTextureID.
    unsigned upload_texture(const Image& image, unsigned texture = 0);
    void delete_texture(unsigned texture);

    std::string clipboard() const;
    void set_clipboard(const std::string& text);
    static double time_s();
    // Ends a begin_frame() wait now; callable from any thread (a finished background run, so that
    // its picture is drawn at once rather than at the next frame of the pace).
    static void wake();

    struct Impl;

private:
    std::unique_ptr<Impl> impl_;
};

// Why no window can open here (no DISPLAY, GLFW fails), or "" when one can.
std::string window_unavailable_reason();

}  // namespace pf::viewer
