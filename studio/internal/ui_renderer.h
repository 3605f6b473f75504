// The studio's display backend (render thread only): its own GL context, ImGui's OpenGL3
// backend compiled against it, an offscreen target the UI is drawn into and read back from, and
// the textures viewports are uploaded to.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "render/renderer.h"
#include "scenes/image.h"

struct ImDrawData;

namespace occ::gl {
class GlContext;
}

namespace occ::studio {

class UiRenderer {
 public:
  UiRenderer();  // throws occ::Error when no GL 4.5 context can be made
  // Draws with a native window's context instead (studio/window.cpp): draw() then also copies
  // the frame into the window's back buffer, for the caller to swap.
  explicit UiRenderer(std::unique_ptr<gl::GlContext> window_context);
  ~UiRenderer();
  UiRenderer(const UiRenderer&) = delete;
  UiRenderer& operator=(const UiRenderer&) = delete;

  // Makes the studio's context current again (the 3D renderer switches to its own).
  void make_current();
  // ImGui_ImplOpenGL3_Init / _Shutdown for the current ImGui context.
  void init_imgui();
  void shutdown_imgui();
  void new_frame();
  // Draws into a width x height target and reads it back: RGBA, bottom row first.
  const std::vector<uint8_t>& draw(ImDrawData* draw_data, int width, int height);
  // Frames draw() has made (a window swaps only after a new one).
  uint64_t frames_drawn() const { return frames_drawn_; }
  // The window's back buffer as it will be shown (top row first); window contexts only.
  ImageRGBA read_window(int width, int height);

  unsigned create_texture();
  // Replaces the texture's contents (any size).
  void upload(unsigned texture, const ImageRGBA& image);
  void delete_texture(unsigned texture);

  std::string description() const;
  // EGL or OSMesa: the 3D renderer must use the same kind. One thread switching between an EGL
  // and an OSMesa context breaks Mesa's dispatch (both set the same current-context slot).
  GlContextKind context_kind() const;

 private:
  std::unique_ptr<gl::GlContext> context_;
  unsigned framebuffer_ = 0, colour_ = 0;
  int width_ = 0, height_ = 0;
  std::vector<uint8_t> pixels_;
  bool window_ = false;
  uint64_t frames_drawn_ = 0;
};

}  // namespace occ::studio
