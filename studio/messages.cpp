#include "studio/messages.h"

#include <algorithm>
#include <cmath>

#include <nlohmann/json.hpp>

#include "scenes/error.h"

namespace occ::studio {
namespace {

constexpr const char* kWhere = "studio message";
constexpr double kMaxCoordinate = 1e5;

double number(const nlohmann::json& j, const char* name, double lo, double hi) {
  const auto it = j.find(name);
  if (it == j.end() || !it->is_number())
    throw Error(kWhere, std::string("field '") + name + "' must be a number");
  const double v = it->get<double>();
  if (!std::isfinite(v) || v < lo || v > hi)
    throw Error(kWhere, std::string("field '") + name + "' is out of range");
  return v;
}

bool flag(const nlohmann::json& j, const char* name) {
  const auto it = j.find(name);
  if (it == j.end()) return false;
  if (!it->is_boolean()) throw Error(kWhere, std::string("field '") + name + "' must be a boolean");
  return it->get<bool>();
}

std::string text_field(const nlohmann::json& j, const char* name, size_t max_bytes) {
  const auto it = j.find(name);
  if (it == j.end() || !it->is_string())
    throw Error(kWhere, std::string("field '") + name + "' must be a string");
  std::string s = it->get<std::string>();
  if (s.size() > max_bytes) throw Error(kWhere, std::string("field '") + name + "' is too long");
  return s;
}

}  // namespace

InputEvent parse_client_message(std::string_view message) {
  if (message.size() > kMaxClientMessageBytes) throw Error(kWhere, "message too large");
  const nlohmann::json j = nlohmann::json::parse(message, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded()) throw Error(kWhere, "not valid JSON");
  if (!j.is_object()) throw Error(kWhere, "not a JSON object");
  const std::string type = text_field(j, "t", 16);
  InputEvent e;
  if (type == "resize") {
    e.kind = EventKind::Resize;
    e.width = int(number(j, "w", 1, kMaxViewportCssPixels));
    e.height = int(number(j, "h", 1, kMaxViewportCssPixels));
    e.pixel_ratio = float(std::clamp(number(j, "dpr", 0.1, 16), 0.5, 4.0));
  } else if (type == "move" || type == "down" || type == "up") {
    e.kind = type == "move"   ? EventKind::MouseMove
             : type == "down" ? EventKind::MouseDown
                              : EventKind::MouseUp;
    e.x = float(number(j, "x", -kMaxCoordinate, kMaxCoordinate));
    e.y = float(number(j, "y", -kMaxCoordinate, kMaxCoordinate));
    if (e.kind != EventKind::MouseMove) {
      // DOM buttons: 0 left, 1 middle, 2 right; ImGui: 0 left, 1 right, 2 middle.
      const int dom = int(number(j, "b", 0, 4));
      e.button = dom == 1 ? 2 : dom == 2 ? 1 : dom;
    }
  } else if (type == "wheel") {
    e.kind = EventKind::Wheel;
    e.dx = float(number(j, "dx", -1000, 1000));
    e.dy = float(number(j, "dy", -1000, 1000));
  } else if (type == "key") {
    e.kind = EventKind::Key;
    e.key = text_field(j, "code", 32);
    e.down = flag(j, "down");
    e.ctrl = flag(j, "ctrl");
    e.shift = flag(j, "shift");
    e.alt = flag(j, "alt");
    e.super = flag(j, "meta");
  } else if (type == "text") {
    e.kind = EventKind::Text;
    e.text = text_field(j, "s", kMaxTextInputBytes);
  } else if (type == "leave") {
    e.kind = EventKind::Leave;
  } else {
    throw Error(kWhere, "unknown type '" + type + "'");
  }
  return e;
}

}  // namespace occ::studio
