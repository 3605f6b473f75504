// Page input -> ImGui. Dear ImGui 1.86 has no input event queue: it samples button and key
// states once per frame, so a press and release arriving together would be lost. InputQueue
// therefore hands ImGui one frame's worth of events at a time, holding a button or key change
// for the next frame when that button or key already changed in this one (a click is down for
// one frame, then up the next).
#pragma once

#include <cstddef>
#include <deque>
#include <string_view>

#include "studio/messages.h"

struct ImGuiIO;

namespace occ::studio {

// The page's canvas: CSS pixels and the device pixel ratio; frames are rendered at device pixels.
struct DisplaySize {
  int css_width = 1280, css_height = 720;
  float pixel_ratio = 1.0f;
  // Frames are capped at 4096 x 4096 device pixels (the ratio shrinks to fit).
  float effective_ratio() const;
  int pixel_width() const;
  int pixel_height() const;
};

// Sets io.KeyMap to the indices key_index() uses.
void configure_key_map(ImGuiIO& io);
// ImGui KeysDown[] index of a DOM KeyboardEvent.code, or -1 for keys the studio ignores.
int key_index(std::string_view dom_code);

class InputQueue {
 public:
  // Bounded: past kMaxEvents the oldest mouse moves are dropped (they carry no state).
  static constexpr size_t kMaxEvents = 1024;
  void push(const InputEvent& e);
  bool empty() const { return events_.empty(); }
  size_t size() const { return events_.size(); }
  // Applies events for one ImGui frame (see above); returns how many were applied.
  size_t apply_frame(ImGuiIO& io, DisplaySize& display);

 private:
  std::deque<InputEvent> events_;
};

}  // namespace occ::studio
