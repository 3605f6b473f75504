#include "studio/internal/ui_renderer.h"

#include <imgui.h>
#include <imgui_impl_opengl3.h>

#include "render/gl/gl_context.h"
#include "scenes/error.h"
#include "studio/internal/imgui_gl_loader.h"

namespace occ::studio {

UiRenderer::UiRenderer() : context_(gl::create_gl_context(GlContextKind::Auto)) {
  context_->make_current();
  load_imgui_gl(*context_);
}

UiRenderer::UiRenderer(std::unique_ptr<gl::GlContext> window_context)
    : context_(std::move(window_context)), window_(true) {
  context_->make_current();
  load_imgui_gl(*context_);
}

UiRenderer::~UiRenderer() {
  context_->make_current();
  if (framebuffer_ != 0) glDeleteFramebuffers(1, &framebuffer_);
  if (colour_ != 0) glDeleteTextures(1, &colour_);
}

void UiRenderer::make_current() {
  context_->make_current();
}

void UiRenderer::init_imgui() {
  make_current();
  if (!ImGui_ImplOpenGL3_Init("#version 330 core"))
    throw Error("studio GL", "ImGui's OpenGL3 backend did not start");
}

void UiRenderer::shutdown_imgui() {
  make_current();
  ImGui_ImplOpenGL3_Shutdown();
}

void UiRenderer::new_frame() {
  make_current();
  ImGui_ImplOpenGL3_NewFrame();
}

const std::vector<uint8_t>& UiRenderer::draw(ImDrawData* draw_data, int width, int height) {
  make_current();
  if (width != width_ || height != height_ || framebuffer_ == 0) {
    if (framebuffer_ == 0) glGenFramebuffers(1, &framebuffer_);
    if (colour_ != 0) glDeleteTextures(1, &colour_);
    glGenTextures(1, &colour_);
    glBindTexture(GL_TEXTURE_2D, colour_);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, width, height, 0, GL_RGBA, GL_UNSIGNED_BYTE, nullptr);
    glBindFramebuffer(GL_FRAMEBUFFER, framebuffer_);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, colour_, 0);
    if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
      throw Error("studio GL", "the " + std::to_string(width) + "x" + std::to_string(height) +
                                   " UI target is incomplete");
    width_ = width;
    height_ = height;
  }
  glBindFramebuffer(GL_FRAMEBUFFER, framebuffer_);
  glViewport(0, 0, width, height);
  glClearColor(0.09f, 0.10f, 0.12f, 1.0f);
  glClear(GL_COLOR_BUFFER_BIT);
  ImGui_ImplOpenGL3_RenderDrawData(draw_data);
  pixels_.resize(size_t(width) * size_t(height) * 4);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadPixels(0, 0, width, height, GL_RGBA, GL_UNSIGNED_BYTE, pixels_.data());
  if (window_) {
    glBindFramebuffer(GL_READ_FRAMEBUFFER, framebuffer_);
    glBindFramebuffer(GL_DRAW_FRAMEBUFFER, 0);
    glBlitFramebuffer(0, 0, width, height, 0, 0, width, height, GL_COLOR_BUFFER_BIT, GL_NEAREST);
    glBindFramebuffer(GL_FRAMEBUFFER, framebuffer_);
  }
  if (const GLenum e = glGetError(); e != GL_NO_ERROR)
    throw Error("studio GL", "drawing the UI failed with GL error " + std::to_string(e));
  ++frames_drawn_;
  return pixels_;
}

ImageRGBA UiRenderer::read_window(int width, int height) {
  if (!window_) throw Error("studio GL", "the offscreen UI has no window to read");
  make_current();
  std::vector<uint8_t> rows(size_t(width) * size_t(height) * 4);
  glBindFramebuffer(GL_READ_FRAMEBUFFER, 0);
  glReadBuffer(GL_BACK);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadPixels(0, 0, width, height, GL_RGBA, GL_UNSIGNED_BYTE, rows.data());
  glBindFramebuffer(GL_FRAMEBUFFER, framebuffer_);
  if (const GLenum e = glGetError(); e != GL_NO_ERROR)
    throw Error("studio GL", "reading the window failed with GL error " + std::to_string(e));
  ImageRGBA image(width, height);
  for (int y = 0; y < height; ++y)  // GL's first row is the bottom one
    std::copy(rows.begin() + ptrdiff_t(size_t(height - 1 - y) * size_t(width) * 4),
              rows.begin() + ptrdiff_t(size_t(height - y) * size_t(width) * 4), image.at(0, y));
  return image;
}

unsigned UiRenderer::create_texture() {
  make_current();
  GLuint t = 0;
  glGenTextures(1, &t);
  glBindTexture(GL_TEXTURE_2D, t);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
  return t;
}

void UiRenderer::upload(unsigned texture, const ImageRGBA& image) {
  make_current();
  glBindTexture(GL_TEXTURE_2D, texture);
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
  glPixelStorei(GL_UNPACK_ROW_LENGTH, 0);
  // ImGui's default UVs put v = 0 at the top, which is the image's first (top) row.
  glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, image.width, image.height, 0, GL_RGBA, GL_UNSIGNED_BYTE,
               image.pixels.data());
}

void UiRenderer::delete_texture(unsigned texture) {
  make_current();
  GLuint t = texture;
  glDeleteTextures(1, &t);
}

std::string UiRenderer::description() const {
  return context_->description();
}

GlContextKind UiRenderer::context_kind() const {
  return context_->kind();
}

}  // namespace occ::studio
