// Test helper for `occ studio --window` under Xvfb: waits for the studio's first frame (its
// --window-state file naming the widget), then moves the X pointer onto the centre of that
// widget and clicks it with the left button, as a user would.
//   occ_test_window_click STATE_FILE WIDGET
// Exits 0 after the click, 1 with a message when the state, the widget or the window never
// appears (60 s) or the display cannot be opened.
#include <X11/Xlib.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <string>
#include <thread>

#include <nlohmann/json.hpp>

namespace {

using namespace std::chrono_literals;

Window find_window(Display* d, Window w, const char* title) {
  char* name = nullptr;
  if (XFetchName(d, w, &name) != 0 && name != nullptr) {
    const bool match = std::strcmp(name, title) == 0;
    XFree(name);
    if (match) return w;
  }
  Window root = 0, parent = 0, *children = nullptr;
  unsigned n = 0;
  if (XQueryTree(d, w, &root, &parent, &children, &n) == 0) return 0;
  Window found = 0;
  for (unsigned i = 0; i < n && found == 0; ++i) found = find_window(d, children[i], title);
  if (children != nullptr) XFree(children);
  return found;
}

void send_button(Display* d, Window w, int x, int y, bool press) {
  XButtonEvent e;
  std::memset(&e, 0, sizeof e);
  e.type = press ? ButtonPress : ButtonRelease;
  e.display = d;
  e.window = w;
  e.root = DefaultRootWindow(d);
  e.same_screen = True;
  e.x = x;
  e.y = y;
  e.button = Button1;
  e.state = press ? 0 : Button1Mask;
  XSendEvent(d, w, True, press ? ButtonPressMask : ButtonReleaseMask,
             reinterpret_cast<XEvent*>(&e));
  XFlush(d);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: %s STATE_FILE WIDGET\n", argv[0]);
    return 1;
  }
  const std::string state_file = argv[1], widget = argv[2];
  const auto deadline = std::chrono::steady_clock::now() + 60s;
  nlohmann::json rect;
  while (rect.is_null()) {
    if (std::chrono::steady_clock::now() > deadline) {
      std::fprintf(stderr, "window_click: no widget '%s' in %s after 60 s\n", widget.c_str(),
                   state_file.c_str());
      return 1;
    }
    std::ifstream f(state_file);
    const std::string text((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
    const nlohmann::json state = nlohmann::json::parse(text, nullptr, false);
    if (state.is_object() && state.contains("widgets") && state["widgets"].contains(widget))
      rect = state["widgets"][widget];
    else
      std::this_thread::sleep_for(50ms);
  }
  Display* d = XOpenDisplay(nullptr);
  if (d == nullptr) {
    std::fprintf(stderr, "window_click: cannot open the display\n");
    return 1;
  }
  const Window w = find_window(d, DefaultRootWindow(d), "occ studio");
  if (w == 0) {
    std::fprintf(stderr, "window_click: no window named 'occ studio'\n");
    return 1;
  }
  const int x = int(rect[0].get<double>() + rect[2].get<double>() / 2);
  const int y = int(rect[1].get<double>() + rect[3].get<double>() / 2);
  // Hover first (ImGui's GLFW backend reads the pointer each frame), then press and release a
  // few frames apart.
  XWarpPointer(d, None, w, 0, 0, 0, 0, x, y);
  XFlush(d);
  std::this_thread::sleep_for(300ms);
  send_button(d, w, x, y, true);
  std::this_thread::sleep_for(250ms);
  send_button(d, w, x, y, false);
  std::this_thread::sleep_for(100ms);
  XCloseDisplay(d);
  std::fprintf(stderr, "window_click: clicked '%s' at %d,%d\n", widget.c_str(), x, y);
  return 0;
}
