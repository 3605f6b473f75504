// The studio in a GLFW window: one Session (the browser studio's per-connection state, UI and
// viewports) whose input comes from ImGui's GLFW backend and whose frames are copied into the
// window instead of being encoded and streamed.
//
// GL: the window's context is an EGL one (GLFW_EGL_CONTEXT_API) and the 3D renderer's and the
// exports' contexts are EGL too, because one thread switching between contexts of different
// kinds breaks Mesa's dispatch (see studio/internal/ui_renderer.h).
#include "studio/window.h"

#include <GLFW/glfw3.h>
#include <imgui.h>
#include <imgui_impl_glfw.h>

#include <atomic>
#include <cfloat>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <mutex>
#include <string>

#include <nlohmann/json.hpp>

#include "exports/png.h"
#include "render/gl/gl_context.h"
#include "render/renderer.h"
#include "scenes/atomic_file.h"
#include "scenes/error.h"
#include "studio/exports.h"
#include "studio/frame_encoder.h"
#include "studio/internal/session.h"
#include "studio/internal/ui_renderer.h"
#include "studio/server.h"
#include "studio/studio_data.h"

namespace occ::studio {
namespace {

constexpr const char* kWhere = "studio --window";
constexpr const char* kUseBrowser =
    " Use the browser studio instead: run `occ studio` without --window and open the link it "
    "prints (from another machine, through `ssh -L PORT:127.0.0.1:PORT`).";

// GLFW reports errors through a callback; the last one goes into the occ::Error.
std::mutex glfw_error_mutex;
std::string glfw_error;
void record_glfw_error(int code, const char* description) {
  std::lock_guard<std::mutex> lock(glfw_error_mutex);
  glfw_error = std::string(description != nullptr ? description : "unknown error") + " (GLFW " +
               std::to_string(code) + ")";
}
std::string last_glfw_error() {
  std::lock_guard<std::mutex> lock(glfw_error_mutex);
  return glfw_error.empty() ? std::string("no reason given") : glfw_error;
}

std::atomic<bool> window_open{false};  // GLFW is process-wide: one studio window at a time

std::string env(const char* name) {
  const char* v = std::getenv(name);
  return v != nullptr ? std::string(v) : std::string();
}

// The window's GL context, as the UI renderer sees contexts.
class WindowContext : public gl::GlContext {
 public:
  explicit WindowContext(GLFWwindow* window) : window_(window) {
    glfwMakeContextCurrent(window_);
    using GetString = const unsigned char* (*)(unsigned);
    auto get_string = reinterpret_cast<GetString>(glfwGetProcAddress("glGetString"));
    auto text = [&](unsigned name) {
      const unsigned char* s = get_string != nullptr ? get_string(name) : nullptr;
      return s != nullptr ? std::string(reinterpret_cast<const char*>(s)) : std::string("?");
    };
    description_ =
        "GLFW window (EGL): " + text(0x1F01 /*GL_RENDERER*/) + ", " + text(0x1F02 /*GL_VERSION*/);
  }
  void make_current() override { glfwMakeContextCurrent(window_); }
  void* proc_address(const char* name) const override {
    return reinterpret_cast<void*>(glfwGetProcAddress(name));
  }
  std::string description() const override { return description_; }
  GlContextKind kind() const override { return GlContextKind::Egl; }

 private:
  GLFWwindow* window_;
  std::string description_;
};

// Input and display size from ImGui's GLFW backend (Debian's libimgui-dev builds it), in the
// studio's convention: io.DisplaySize and the mouse in device (framebuffer) pixels.
class WindowPlatform : public SessionPlatform {
 public:
  explicit WindowPlatform(GLFWwindow* window) : window_(window) {}
  void init() override {
    if (!ImGui_ImplGlfw_InitForOpenGL(window_, /*install_callbacks=*/true))
      throw Error(kWhere, "ImGui's GLFW backend did not start");
    started_ = true;
  }
  void shutdown() override {
    if (started_) ImGui_ImplGlfw_Shutdown();
    started_ = false;
  }
  float new_frame(bool& had_input) override {
    had_input = input_.exchange(false);
    ImGui_ImplGlfw_NewFrame();
    ImGuiIO& io = ImGui::GetIO();
    int window_w = 0, window_h = 0, pixels_w = 0, pixels_h = 0;
    glfwGetWindowSize(window_, &window_w, &window_h);
    glfwGetFramebufferSize(window_, &pixels_w, &pixels_h);
    const float ratio = window_w > 0 && pixels_w > 0 ? float(pixels_w) / float(window_w) : 1.0f;
    io.DisplaySize = ImVec2(float(pixels_w), float(pixels_h));
    io.DisplayFramebufferScale = ImVec2(1, 1);
    if (io.MousePos.x > -FLT_MAX / 2 && io.MousePos.y > -FLT_MAX / 2)
      io.MousePos = ImVec2(io.MousePos.x * ratio, io.MousePos.y * ratio);
    return ratio;
  }
  bool input_waiting() const override { return input_.load(); }
  void note_input() { input_.store(true); }

 private:
  GLFWwindow* window_;
  std::atomic<bool> input_{true};
  bool started_ = false;
};

// Where the session's messages go: exports are announced on stderr with their path (there is no
// browser to download them); frames and state stay in the window.
class WindowLink : public ClientLink {
 public:
  WindowLink(std::filesystem::path export_dir, std::filesystem::path state_file)
      : export_dir_(std::move(export_dir)), state_file_(std::move(state_file)) {}
  void send_frame(std::shared_ptr<const std::string>) override {}
  void send_text(std::string json) override {
    const nlohmann::json j = nlohmann::json::parse(json, nullptr, false);
    if (!j.is_object()) return;
    if (j.value("t", "") == "state" && !state_file_.empty()) {
      AtomicFile file(state_file_);
      {
        std::ofstream out(file.temp_path());
        out << json << "\n";
        if (!out) throw Error(state_file_.string(), "cannot write the window's state");
      }
      file.commit();
      return;
    }
    if (j.value("t", "") != "download") return;
    const std::string path = (export_dir_ / j.value("name", "")).string();
    const std::string command = j.value("command", "");
    if (command.empty()) {
      std::fprintf(stderr, "studio: exported %s\n", path.c_str());
    } else {
      std::fprintf(stderr, "studio: exported %s (as %s)\n", path.c_str(), command.c_str());
    }
  }
  bool frame_pending() const override { return false; }
  void close() override {}
  int id() const override { return 0; }

 private:
  std::filesystem::path export_dir_;
  std::filesystem::path state_file_;
};

WindowPlatform* platform_of(GLFWwindow* window) {
  return static_cast<WindowPlatform*>(glfwGetWindowUserPointer(window));
}

// Every window event asks for a frame; ImGui's backend chains to these once it is installed.
void install_input_callbacks(GLFWwindow* window) {
  glfwSetCursorPosCallback(window, [](GLFWwindow* w, double, double) {
    if (auto* p = platform_of(w)) p->note_input();
  });
  glfwSetMouseButtonCallback(window, [](GLFWwindow* w, int, int, int) {
    if (auto* p = platform_of(w)) p->note_input();
  });
  glfwSetScrollCallback(window, [](GLFWwindow* w, double, double) {
    if (auto* p = platform_of(w)) p->note_input();
  });
  glfwSetKeyCallback(window, [](GLFWwindow* w, int, int, int, int) {
    if (auto* p = platform_of(w)) p->note_input();
  });
  glfwSetCharCallback(window, [](GLFWwindow* w, unsigned) {
    if (auto* p = platform_of(w)) p->note_input();
  });
  glfwSetWindowFocusCallback(window, [](GLFWwindow* w, int) {
    if (auto* p = platform_of(w)) p->note_input();
  });
  glfwSetCursorEnterCallback(window, [](GLFWwindow* w, int) {
    if (auto* p = platform_of(w)) p->note_input();
  });
  glfwSetFramebufferSizeCallback(window, [](GLFWwindow* w, int, int) {
    if (auto* p = platform_of(w)) p->note_input();
  });
  glfwSetWindowRefreshCallback(window, [](GLFWwindow* w) {
    if (auto* p = platform_of(w)) p->note_input();
  });
}

}  // namespace

struct StudioWindow::Impl {
  std::shared_ptr<StudioData> data;
  WindowOptions options;
  GLFWwindow* window = nullptr;
  std::atomic<bool> stopping{false};
  std::mutex post_mutex;  // guards `alive` against glfwTerminate()
  bool alive = false;

  // Wakes glfwWaitEvents() from any thread (exports, scene scores, stop()).
  void post() {
    std::lock_guard<std::mutex> lock(post_mutex);
    if (alive) glfwPostEmptyEvent();
  }
};

StudioWindow::StudioWindow(std::shared_ptr<StudioData> data, WindowOptions options)
    : impl_(std::make_unique<Impl>()) {
  Impl& s = *impl_;
  s.data = std::move(data);
  s.options = std::move(options);
  if (s.options.width < 64 || s.options.height < 64)
    throw Error(kWhere, "the window must be at least 64x64");
  const std::string display = env("DISPLAY"), wayland = env("WAYLAND_DISPLAY");
  if (display.empty() && wayland.empty())
    throw Error(kWhere, std::string("no display to open a window on (neither DISPLAY nor "
                                    "WAYLAND_DISPLAY is set).") +
                            kUseBrowser);
  if (window_open.exchange(true))
    throw Error(kWhere, "a studio window is already open in this process");
  glfwSetErrorCallback(record_glfw_error);
  if (glfwInit() == GLFW_FALSE) {
    window_open = false;
    throw Error(kWhere, "cannot open the display " + (display.empty() ? wayland : display) + ": " +
                            last_glfw_error() + "." + kUseBrowser);
  }
  glfwWindowHint(GLFW_CONTEXT_CREATION_API, GLFW_EGL_CONTEXT_API);
  glfwWindowHint(GLFW_CLIENT_API, GLFW_OPENGL_API);
  glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 3);
  glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 3);
  glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
  glfwWindowHint(GLFW_OPENGL_FORWARD_COMPAT, GLFW_TRUE);
  s.window = glfwCreateWindow(s.options.width, s.options.height, "occ studio", nullptr, nullptr);
  if (s.window == nullptr) {
    const std::string why = last_glfw_error();
    glfwTerminate();
    window_open = false;
    throw Error(kWhere, "cannot open a window with an EGL OpenGL 3.3 core context on " +
                            (display.empty() ? wayland : display) + ": " + why + "." + kUseBrowser);
  }
  try {  // only once the window is up, so a failed --window leaves no empty temp folder
    s.options.export_dir = make_export_dir(s.options.export_dir);
  } catch (...) {
    glfwDestroyWindow(s.window);
    s.window = nullptr;
    glfwTerminate();
    window_open = false;
    throw;
  }
  glfwMakeContextCurrent(s.window);
  glfwSwapInterval(1);
  install_input_callbacks(s.window);
  {
    std::lock_guard<std::mutex> lock(s.post_mutex);
    s.alive = true;
  }
  Impl* impl = impl_.get();
  s.data->set_wake([impl]() { impl->post(); });
}

StudioWindow::~StudioWindow() {
  if (!impl_ || impl_->window == nullptr) return;
  Impl& s = *impl_;
  s.data->set_wake(nullptr);  // the data may outlive the window
  {
    std::lock_guard<std::mutex> lock(s.post_mutex);
    s.alive = false;
  }
  glfwDestroyWindow(s.window);
  s.window = nullptr;
  glfwTerminate();
  window_open = false;
}

const std::filesystem::path& StudioWindow::export_dir() const {
  return impl_->options.export_dir;
}

void StudioWindow::stop() {
  impl_->stopping = true;
  impl_->post();
}

void StudioWindow::run() {
  Impl& s = *impl_;
  UiRenderer ui(std::make_unique<WindowContext>(s.window));
  RendererOptions renderer_options;
  renderer_options.gl_context = GlContextKind::Egl;  // the window's kind (see the top)
  std::unique_ptr<Renderer> renderer = create_renderer(Backend::GL, renderer_options);
  JpegEncoder jpeg;  // unused: nothing is streamed
  DownloadRegistry downloads;
  PreparedCache prepared;
  ExportWorker exporter([&s]() { s.post(); });
  RenderResources resources{
      ui, *renderer, jpeg, downloads, prepared, exporter, GlContextKind::Egl, s.options.export_dir,
      85};
  resources.stream = false;
  std::unique_ptr<AskWorker> asker;  // `occ ask` children for the Ask window
  if (s.options.world_model) {
    asker = std::make_unique<AskWorker>(s.options.world_model->occ, [&s]() { s.post(); });
    resources.world_model = &*s.options.world_model;
    resources.asker = asker.get();
  }
  std::fprintf(stderr, "studio: rendering with %s; UI on %s\n", renderer->description().c_str(),
               ui.description().c_str());

  WindowPlatform platform(s.window);
  glfwSetWindowUserPointer(s.window, &platform);
  auto session = std::make_shared<Session>(
      s.data, std::make_shared<WindowLink>(s.options.export_dir, s.options.state_file),
      [&s]() { s.post(); }, &platform);
  struct Release {
    GLFWwindow* window;
    Session& session;
    UiRenderer& ui;
    ~Release() {
      session.release(ui);  // ImGui's backends off before the window's callbacks go
      glfwSetWindowUserPointer(window, nullptr);
    }
  } release{s.window, *session, ui};

  const bool test = s.options.close_after_frames > 0;
  int frames = 0;
  while (!s.stopping && glfwWindowShouldClose(s.window) == GLFW_FALSE) {
    int w = 0, h = 0;
    glfwGetFramebufferSize(s.window, &w, &h);
    std::optional<Clock::time_point> due;
    if (w > 0 && h > 0) due = test ? Clock::now() : session->next_frame_due();  // not minimised
    const auto now = Clock::now();
    if (!due) {
      glfwWaitEvents();  // idle: no CPU until something happens
      continue;
    }
    if (*due > now) {
      glfwWaitEventsTimeout(std::chrono::duration<double>(*due - now).count());
      continue;
    }
    glfwPollEvents();
    if (s.stopping || glfwWindowShouldClose(s.window) == GLFW_TRUE) break;
    const uint64_t drawn = ui.frames_drawn();
    const FrameTimes t = session->render(resources);
    if (ui.frames_drawn() == drawn) continue;  // an unreadable frame: shown next time
    if (s.options.log_frames)
      std::fprintf(stderr, "studio: frame %.1f ms (ui %.1f, %d viewports %.1f, draw %.1f)\n",
                   t.total_ms, t.ui_ms, t.viewports_rendered, t.viewports_ms, t.draw_ms);
    ui.make_current();
    if (test && ++frames >= s.options.close_after_frames) {
      if (!s.options.screenshot.empty()) {
        glfwGetFramebufferSize(s.window, &w, &h);
        write_png(s.options.screenshot, ui.read_window(w, h), PngWriteOptions{6, true, false});
      }
      break;
    }
    glfwSwapBuffers(s.window);
  }
}

}  // namespace occ::studio
