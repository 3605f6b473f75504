// The studio in a native window (`occ studio DATA --window`): the same ImGui windows, viewports,
// view state and UI logic as the browser studio (one Session, studio/ui.h), drawn into a GLFW
// window on this machine's display instead of being streamed. Input comes through ImGui's GLFW
// backend (Debian's libimgui-dev). No GLFW or GL type appears here.
#pragma once

#include <filesystem>
#include <memory>
#include <optional>

#include "studio/ask.h"

namespace occ::studio {

class StudioData;

struct WindowOptions {
  std::filesystem::path export_dir;  // empty = a new folder under the temp dir
  int width = 1600, height = 900;    // the window's initial size (screen coordinates)
  bool log_frames = false;           // one line of timings per frame on stderr
  // For tests: after this many frames (0 = never), write the window's framebuffer as shown to
  // `screenshot` (a PNG) if set, and close.
  int close_after_frames = 0;
  std::filesystem::path screenshot;
  // For tests: the browser's state message ({"t":"state",...}: frame, playing, the named
  // widgets' rectangles in window coordinates, ...) written here after each changed frame.
  std::filesystem::path state_file;
  std::optional<WorldModelSetup> world_model;  // the Ask window's (studio.h)
};

class StudioWindow {
 public:
  // Opens the window (on the calling thread, which must also call run()). Throws occ::Error when
  // there is no display (neither DISPLAY nor WAYLAND_DISPLAY set, or GLFW cannot reach it) or
  // no window with a GL context can be made; the message suggests the browser studio.
  StudioWindow(std::shared_ptr<StudioData> data, WindowOptions options);
  ~StudioWindow();
  StudioWindow(const StudioWindow&) = delete;
  StudioWindow& operator=(const StudioWindow&) = delete;

  const std::filesystem::path& export_dir() const;
  // Draws and handles input until the window is closed or stop() is called; idle (no CPU) while
  // nothing happens, as the browser studio.
  void run();
  // Thread-safe: ends run() soon.
  void stop();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace occ::studio
