// One browser connection's studio: its ImGui context, view state, input queue and viewport
// images. The network thread feeds it input (ClientHandler); the render thread draws it.
#pragma once

#include <chrono>
#include <condition_variable>
#include <filesystem>
#include <functional>
#include <list>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "render/camera.h"
#include "render/renderer.h"
#include "studio/ask.h"
#include "studio/exports.h"
#include "studio/frame_encoder.h"
#include "studio/input.h"
#include "studio/panel_scene.h"
#include "studio/server.h"
#include "studio/ui.h"
#include "studio/view_state.h"

struct ImGuiContext;

namespace occ::studio {

class StudioData;
class UiRenderer;

using Clock = std::chrono::steady_clock;

// Prepared scenes (greedy meshes) shared by every session: orbiting re-renders, never re-meshes.
class PreparedCache {
 public:
  std::shared_ptr<const PreparedScene> get(const PanelSceneKey& key, bool bev,
                                           const std::function<RenderScene()>& make,
                                           const Camera& camera);

 private:
  static constexpr size_t kEntries = 16;
  struct Entry {
    PanelSceneKey key;
    bool bev;
    std::shared_ptr<const PreparedScene> prepared;
  };
  std::list<Entry> entries_;
};

// What the render thread lends a session to draw with.
struct RenderResources {
  UiRenderer& ui;
  Renderer& renderer;
  JpegEncoder& jpeg;
  DownloadRegistry& downloads;
  PreparedCache& prepared;
  ExportWorker& exporter;
  GlContextKind gl_context;  // the render thread's, for the exports' GL contexts
  std::filesystem::path export_dir;
  int jpeg_quality = 85;
  bool stream = true;  // encode frames and send them over the link (false: a native window)
  // The world model for the Ask window (nullptr: none given) and the worker that runs `occ ask`.
  const WorldModelSetup* world_model = nullptr;
  AskWorker* asker = nullptr;
};

// Where a session's input and display size come from when not from a page: a native window's
// platform backend (studio/window.cpp, ImGui's GLFW backend). Render thread only.
class SessionPlatform {
 public:
  virtual ~SessionPlatform() = default;
  // The session's ImGui context was just created and is current: start the backend.
  virtual void init() = 0;
  virtual void shutdown() = 0;
  // Before ImGui::NewFrame(): feeds input and sets io.DisplaySize in device pixels. Returns the
  // pixel ratio (device pixels per window unit) and sets `had_input`.
  virtual float new_frame(bool& had_input) = 0;
  // Input arrived since the last frame?
  virtual bool input_waiting() const = 0;
};

// Frame timing figures for the log and docs/PERFORMANCE.md.
struct FrameTimes {
  double ui_ms = 0, viewports_ms = 0, draw_ms = 0, encode_ms = 0, total_ms = 0;
  int viewports_rendered = 0;
};

class Session : public ClientHandler {
 public:
  // `wake` tells the render thread a session may want a frame.
  // `platform` (not owned, outlives the session): input and display size come from it instead
  // of on_event() (a native window; null for a browser connection).
  Session(std::shared_ptr<StudioData> data, std::shared_ptr<ClientLink> link,
          std::function<void()> wake, SessionPlatform* platform = nullptr);
  ~Session() override;

  // ClientHandler (network thread).
  void on_event(const InputEvent& event) override;
  void on_frame_sent() override;
  void on_close() override;

  // Render thread.
  bool closed() const;
  // When the next frame is due: now (input waiting or settling), a playback tick, or never.
  std::optional<Clock::time_point> next_frame_due() const;
  // Runs one UI frame, renders changed viewports, sends the frame and the state if the picture
  // changed. Errors (unreadable frames) are shown to this client, never thrown.
  FrameTimes render(RenderResources& resources);
  // Frees GL objects and the ImGui context; on the render thread before destruction.
  void release(UiRenderer& ui);

 private:
  struct Panel {
    unsigned texture = 0;
    int width = 0, height = 0;
    PanelSceneKey key;
    Camera camera;
    bool has_image = false;
    ImageRGBA color;
    Buffer2D<float> depth;
  };
  class Source;

  void ensure_context(UiRenderer& ui);
  void render_viewports(RenderResources& r, const UiOutput& out, FrameTimes& times);
  void start_exports(RenderResources& r, const UiOutput& out);
  void collect_exports(RenderResources& r);
  void start_ask(RenderResources& r, const UiOutput& out);
  void collect_asks();
  std::string export_name(const std::string& what, const std::string& extension);
  void export_screen(RenderResources& r, const std::vector<uint8_t>& rgba_bottom_up, int w, int h);
  std::string state_json(const UiOutput& out) const;

  std::shared_ptr<StudioData> data_;
  std::shared_ptr<ClientLink> link_;
  std::function<void()> wake_;
  SessionPlatform* platform_ = nullptr;

  mutable std::mutex mutex_;  // guards queue_, closed_, frame_sent_
  InputQueue queue_;
  bool closed_ = false;

  // Render thread only.
  ImGuiContext* imgui_ = nullptr;
  DisplaySize display_;
  float style_scale_ = 1.0f;
  ViewState state_;
  UiMemo memo_;
  std::vector<Panel> panels_;
  int settle_frames_ = 1;  // the first frame
  Clock::time_point last_frame_ = Clock::now();
  Clock::time_point last_playback_ = Clock::now();
  size_t last_hash_ = 0;
  uint64_t frames_sent_ = 0;
  int export_count_ = 0;
  int scores_seen_ = -1;  // SceneScores::generation() at the last frame
  std::vector<std::shared_ptr<ExportTicket>> exports_;  // in flight
  std::shared_ptr<AskTicket> ask_;                      // the question being answered
  std::string error_;
  bool camera_initialised_ = false;
};

}  // namespace occ::studio
