#include "studio/input.h"

#include <imgui.h>

#include <algorithm>
#include <cmath>
#include <string>

namespace occ::studio {
namespace {

// KeysDown[] slots: named keys first, then letters. Only what the UI uses (navigation, text
// editing, shortcuts).
struct KeyName {
  const char* code;
  int imgui_key;  // ImGuiKey_* or -1 (a letter used only as text / shortcut)
};
constexpr KeyName kKeys[] = {
    {"Tab", ImGuiKey_Tab},
    {"ArrowLeft", ImGuiKey_LeftArrow},
    {"ArrowRight", ImGuiKey_RightArrow},
    {"ArrowUp", ImGuiKey_UpArrow},
    {"ArrowDown", ImGuiKey_DownArrow},
    {"PageUp", ImGuiKey_PageUp},
    {"PageDown", ImGuiKey_PageDown},
    {"Home", ImGuiKey_Home},
    {"End", ImGuiKey_End},
    {"Insert", ImGuiKey_Insert},
    {"Delete", ImGuiKey_Delete},
    {"Backspace", ImGuiKey_Backspace},
    {"Space", ImGuiKey_Space},
    {"Enter", ImGuiKey_Enter},
    {"Escape", ImGuiKey_Escape},
    {"NumpadEnter", ImGuiKey_KeyPadEnter},
    {"KeyA", ImGuiKey_A},
    {"KeyC", ImGuiKey_C},
    {"KeyV", ImGuiKey_V},
    {"KeyX", ImGuiKey_X},
    {"KeyY", ImGuiKey_Y},
    {"KeyZ", ImGuiKey_Z},
};
constexpr int kNumKeys = int(sizeof kKeys / sizeof kKeys[0]);

constexpr float kMaxFramePixels = 4096.0f;

}  // namespace

float DisplaySize::effective_ratio() const {
  const float r = pixel_ratio;
  const float fit = std::min(kMaxFramePixels / float(std::max(css_width, 1)),
                             kMaxFramePixels / float(std::max(css_height, 1)));
  return std::max(0.05f, std::min(r, fit));
}
int DisplaySize::pixel_width() const {
  return std::max(1, int(std::lround(css_width * effective_ratio())));
}
int DisplaySize::pixel_height() const {
  return std::max(1, int(std::lround(css_height * effective_ratio())));
}

void configure_key_map(ImGuiIO& io) {
  for (int i = 0; i < kNumKeys; ++i) io.KeyMap[kKeys[i].imgui_key] = i;
}

int key_index(std::string_view code) {
  for (int i = 0; i < kNumKeys; ++i)
    if (code == kKeys[i].code) return i;
  return -1;
}

void InputQueue::push(const InputEvent& e) {
  // Consecutive moves collapse into the latest.
  if (e.kind == EventKind::MouseMove && !events_.empty() &&
      events_.back().kind == EventKind::MouseMove) {
    events_.back() = e;
    return;
  }
  events_.push_back(e);
  while (events_.size() > kMaxEvents) {
    auto move = std::find_if(events_.begin(), events_.end(),
                             [](const InputEvent& x) { return x.kind == EventKind::MouseMove; });
    if (move == events_.end()) {
      events_.pop_front();
    } else {
      events_.erase(move);
    }
  }
}

size_t InputQueue::apply_frame(ImGuiIO& io, DisplaySize& display) {
  bool button_changed[5] = {};
  bool key_changed[kNumKeys] = {};
  bool pressed_this_frame = false, moved_this_frame = false;
  size_t applied = 0;
  while (!events_.empty()) {
    const InputEvent& e = events_.front();
    const float r = display.effective_ratio();
    bool stop = false;
    switch (e.kind) {
      case EventKind::Resize:
        display.css_width = e.width;
        display.css_height = e.height;
        display.pixel_ratio = e.pixel_ratio;
        break;
      case EventKind::MouseMove:
        // A move after a press this frame would move the press itself: next frame.
        if (pressed_this_frame) {
          stop = true;
          break;
        }
        io.MousePos = ImVec2(e.x * r, e.y * r);
        moved_this_frame = true;
        break;
      case EventKind::MouseDown:
      case EventKind::MouseUp: {
        const int b = std::clamp(e.button, 0, 4);
        // A press or release after a move this frame would land at the moved-to position one
        // frame late for widgets that track the drag: next frame.
        if (button_changed[b] || moved_this_frame) {
          stop = true;
          break;
        }
        io.MousePos = ImVec2(e.x * r, e.y * r);
        io.MouseDown[b] = e.kind == EventKind::MouseDown;
        button_changed[b] = true;
        pressed_this_frame = true;
        break;
      }
      case EventKind::Wheel:
        // DOM deltaY > 0 scrolls down; ImGui's MouseWheel > 0 scrolls up.
        io.MouseWheel -= e.dy;
        io.MouseWheelH -= e.dx;
        break;
      case EventKind::Key: {
        const int k = key_index(e.key);
        if (k >= 0 && key_changed[k]) {
          stop = true;
          break;
        }
        if (k >= 0) {
          io.KeysDown[k] = e.down;
          key_changed[k] = true;
        }
        io.KeyCtrl = e.ctrl;
        io.KeyShift = e.shift;
        io.KeyAlt = e.alt;
        io.KeySuper = e.super;
        break;
      }
      case EventKind::Text:
        io.AddInputCharactersUTF8(e.text.c_str());
        break;
      case EventKind::Leave:
        io.MousePos = ImVec2(-FLT_MAX, -FLT_MAX);
        break;
    }
    if (stop) break;
    events_.pop_front();
    ++applied;
  }
  return applied;
}

}  // namespace occ::studio
