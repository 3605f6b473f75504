// The page -> studio protocol: one JSON object per WebSocket text message, each one input event
// (docs/STUDIO.md, "Protocol"). Coordinates are CSS pixels of the page's canvas; the studio
// multiplies them by the device pixel ratio of the last resize. Anything else is rejected with an
// occ::Error and the connection is closed.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

namespace occ::studio {

// A message above this size is refused by the WebSocket itself (before parsing).
constexpr size_t kMaxClientMessageBytes = 4096;
constexpr size_t kMaxTextInputBytes = 256;
constexpr int kMaxViewportCssPixels = 8192;

enum class EventKind { Resize, MouseMove, MouseDown, MouseUp, Wheel, Key, Text, Leave };

struct InputEvent {
  EventKind kind = EventKind::MouseMove;
  float x = 0, y = 0;         // MouseMove/Down/Up: CSS pixels
  int button = 0;             // MouseDown/Up: 0 left, 1 right, 2 middle (DOM order 0, 2, 1 mapped)
  float dx = 0, dy = 0;       // Wheel: lines (positive dy = towards the user, as DOM deltaY > 0)
  int width = 0, height = 0;  // Resize: CSS pixels
  float pixel_ratio = 1;      // Resize: window.devicePixelRatio, clamped to 0.5..4
  std::string key;            // Key: DOM KeyboardEvent.code ("KeyA", "ArrowLeft", "Space")
  bool down = false;          // Key
  bool ctrl = false, shift = false, alt = false, super = false;  // Key
  std::string text;                                              // Text: UTF-8 characters typed
};

// Throws occ::Error("studio message", ...) naming what is wrong: not JSON, not an object, an
// unknown type, a missing or out-of-range field, text too long.
InputEvent parse_client_message(std::string_view message);

}  // namespace occ::studio
