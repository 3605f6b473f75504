// The page -> studio protocol (studio/messages.h): every WebSocket text message a browser, or
// anyone who has the token, sends. Accepted events must hold what the studio relies on.
#include <cmath>

#include "studio/messages.h"
#include "tests/fuzz/fuzz_target.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace occ::studio;
  InputEvent e;
  bool accepted = false;
  occ::fuzz::expect_only_occ_errors([&] {
    e = parse_client_message(occ::fuzz::as_text(data, size));
    accepted = true;
  });
  if (!accepted) return 0;
  occ::fuzz::require(size <= kMaxClientMessageBytes, "an oversized message was accepted");
  occ::fuzz::require(std::isfinite(e.x) && std::isfinite(e.y) && std::isfinite(e.dx) &&
                         std::isfinite(e.dy) && std::isfinite(e.pixel_ratio),
                     "a non-finite coordinate was accepted");
  if (e.kind == EventKind::Resize)
    occ::fuzz::require(e.width >= 1 && e.width <= kMaxViewportCssPixels && e.height >= 1 &&
                           e.height <= kMaxViewportCssPixels && e.pixel_ratio >= 0.5f &&
                           e.pixel_ratio <= 4.0f,
                       "a resize out of range was accepted");
  if (e.kind == EventKind::MouseDown || e.kind == EventKind::MouseUp)
    occ::fuzz::require(e.button >= 0 && e.button <= 4, "a mouse button out of range");
  occ::fuzz::require(e.text.size() <= kMaxTextInputBytes, "text over the limit was accepted");
  return 0;
}
