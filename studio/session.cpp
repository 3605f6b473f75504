#include "studio/internal/session.h"

#include <imgui.h>
#include <imgui_internal.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>

#include <nlohmann/json.hpp>

#include "exports/png.h"
#include "render/scene_geometry.h"
#include "scenes/error.h"
#include "studio/internal/ui_renderer.h"
#include "studio/studio_data.h"

namespace occ::studio {
namespace {

double ms_between(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

bool same_pose(const Camera& a, const Camera& b) {
  return a.eye == b.eye && a.target == b.target && a.up == b.up && a.projection == b.projection &&
         a.fov_y_deg == b.fov_y_deg && a.ortho_height == b.ortho_height && a.width == b.width &&
         a.height == b.height;
}

}  // namespace

std::shared_ptr<const PreparedScene> PreparedCache::get(const PanelSceneKey& key, bool bev,
                                                        const std::function<RenderScene()>& make,
                                                        const Camera& camera) {
  for (auto it = entries_.begin(); it != entries_.end(); ++it)
    if (it->key == key && it->bev == bev) {
      entries_.splice(entries_.end(), entries_, it);
      return entries_.back().prepared;
    }
  entries_.push_back(Entry{key, bev, prepare_scene(make(), camera)});
  while (entries_.size() > kEntries) entries_.pop_front();
  return entries_.back().prepared;
}

// The UI's view of this session's panels.
class Session::Source : public ViewportSource {
 public:
  Source(Session& s, UiRenderer& ui) : s_(s), ui_(ui) {}
  void* texture(int index, int width, int height) override {
    if (int(s_.panels_.size()) <= index) s_.panels_.resize(size_t(index) + 1);
    Panel& p = s_.panels_[size_t(index)];
    if (p.texture == 0) p.texture = ui_.create_texture();
    p.width = width;
    p.height = height;
    return reinterpret_cast<void*>(static_cast<intptr_t>(p.texture));
  }
  std::optional<Eigen::Vector3f> surface_point(int index, float px, float py) override {
    if (index >= int(s_.panels_.size())) return std::nullopt;
    const Panel& p = s_.panels_[size_t(index)];
    if (!p.has_image || p.depth.width == 0 || px < 0 || py < 0) return std::nullopt;
    const int x = int(px), y = int(py);
    if (x >= p.depth.width || y >= p.depth.height) return std::nullopt;
    const float depth = p.depth.at(x, y);
    if (!std::isfinite(depth)) return std::nullopt;
    Eigen::Vector3f origin, dir;
    p.camera.ray(float(x) + 0.5f, float(y) + 0.5f, origin, dir);
    const float along = dir.dot(p.camera.forward());
    if (along <= 1e-6f) return std::nullopt;
    // Depth runs along the forward axis; step a few centimetres past the surface, into the voxel.
    return Eigen::Vector3f(origin + dir * (depth / along + 0.05f));
  }

 private:
  Session& s_;
  UiRenderer& ui_;
};

Session::Session(std::shared_ptr<StudioData> data, std::shared_ptr<ClientLink> link,
                 std::function<void()> wake, SessionPlatform* platform)
    : data_(std::move(data)), link_(std::move(link)), wake_(std::move(wake)), platform_(platform) {
  select_scene(state_, *data_, 0);
}

Session::~Session() = default;

void Session::on_event(const InputEvent& event) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    queue_.push(event);
  }
  wake_();
}

void Session::on_frame_sent() {
  wake_();
}

void Session::on_close() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    closed_ = true;
  }
  wake_();
}

bool Session::closed() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return closed_;
}

std::optional<Clock::time_point> Session::next_frame_due() const {
  if (link_->frame_pending()) return std::nullopt;  // woken again by on_frame_sent()
  bool input = false;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (closed_) return std::nullopt;
    input = !queue_.empty();
  }
  if (platform_ != nullptr) input = platform_->input_waiting();
  if (input || settle_frames_ > 0) return Clock::now();
  for (const auto& t : exports_)
    if (t->changed.load()) return Clock::now();  // a progress bar to redraw
  if (ask_) {
    if (ask_->finished.load()) return Clock::now();  // the answer to show
    // The busy indicator moves a few times a second while the world model runs.
    return last_frame_ + std::chrono::milliseconds(330);
  }
  if (!data_->forecasts().empty() && data_->scores().generation() != scores_seen_)
    return Clock::now();  // more scene scores for the browser and the curves
  const double wait = seconds_to_next_frame(state_);
  if (!std::isfinite(wait)) return std::nullopt;
  return last_playback_ +
         std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(wait));
}

void Session::ensure_context(UiRenderer& ui) {
  if (imgui_ != nullptr) {
    ImGui::SetCurrentContext(imgui_);
    return;
  }
  imgui_ = ImGui::CreateContext();
  ImGui::SetCurrentContext(imgui_);
  ImGuiIO& io = ImGui::GetIO();
  io.IniFilename = nullptr;  // no imgui.ini on the server
  io.LogFilename = nullptr;
  if (platform_ != nullptr) {
    platform_->init();  // the native window's backend sets its name and key map
  } else {
    io.BackendPlatformName = "occ-studio-websocket";
    configure_key_map(io);
  }
  ImGui::StyleColorsDark();
  ui.init_imgui();
}

void Session::release(UiRenderer& ui) {
  for (Panel& p : panels_)
    if (p.texture != 0) ui.delete_texture(p.texture);
  panels_.clear();
  if (imgui_ != nullptr) {
    ImGui::SetCurrentContext(imgui_);
    ui.shutdown_imgui();
    if (platform_ != nullptr) platform_->shutdown();
    ImGui::DestroyContext(imgui_);
    imgui_ = nullptr;
  }
}

void Session::render_viewports(RenderResources& r, const UiOutput& out, FrameTimes& times) {
  const float ego = ego_height(state_, *data_, memo_);
  for (size_t i = 0; i < out.viewports.size() && i < panels_.size(); ++i) {
    const ViewportRect& v = out.viewports[i];
    Panel& p = panels_[i];
    const Camera camera =
        state_.camera.at_size(std::max(p.width, 8), std::max(p.height, 8), GridSpec::occ3d(), ego);
    const PanelSceneKey key = panel_scene_key(state_, v.panel);
    if (p.has_image && p.key == key && same_pose(p.camera, camera)) continue;
    std::optional<RenderScene> scene = panel_scene(state_, v.panel, *data_);
    if (!scene) {
      ImageRGBA blank(camera.width, camera.height, 0x2a2d33ff);
      r.ui.upload(p.texture, blank);
      p.color = std::move(blank);
      p.depth = Buffer2D<float>();
    } else {
      const bool bev = scene->quality.fast_bev && is_top_down(camera);
      auto prepared = r.prepared.get(
          key, bev, [&]() { return *std::move(scene); }, camera);
      RenderOutput o = r.renderer.render(*prepared, camera);
      r.ui.upload(p.texture, o.color);
      p.color = std::move(o.color);
      p.depth = std::move(o.depth);
      ++times.viewports_rendered;
    }
    p.key = key;
    p.camera = camera;
    p.has_image = true;
  }
  r.ui.make_current();
}

std::string Session::export_name(const std::string& what, const std::string& extension) {
  const Scene& sc = data_->dataset().scenes[size_t(state_.scene)];
  return "studio-" + std::to_string(link_->id()) + "-" + std::to_string(++export_count_) + "-" +
         sc.name + "-" + std::to_string(state_.frame) + what + extension;
}

void Session::start_exports(RenderResources& r, const UiOutput& out) {
  for (ExportKind kind : out.requests.exports) {
    static const char* const extension[] = {".png", ".pdf", ".svg", ".mp4", ".glb"};
    static const char* const what[] = {"", "-figure", "-figure", "", ""};
    const std::string name = export_name(what[int(kind)], extension[int(kind)]);
    // The panels' size as drawn (device pixels), for the PNG.
    int w = 640, h = 360;
    if (!panels_.empty() && panels_[0].width > 0)
      std::tie(w, h) = std::pair{panels_[0].width, panels_[0].height};
    try {
      ExportJob job = plan_export(kind, state_, *data_, w, h, r.gl_context, r.export_dir / name);
      exports_.push_back(r.exporter.submit(std::move(job), name));
      memo_.export_message.clear();
    } catch (const Error& e) {
      memo_.export_message = e.what();
    }
  }
}

void Session::collect_exports(RenderResources& r) {
  memo_.exports.clear();
  std::vector<std::shared_ptr<ExportTicket>> running;
  for (auto& t : exports_) {
    t->changed.store(false);
    if (!t->finished.load()) {
      memo_.exports.push_back({t->name, t->progress.load()});
      running.push_back(t);
      continue;
    }
    if (!t->error.empty()) {
      memo_.export_message = t->error;
      link_->send_text(nlohmann::json{{"t", "error"}, {"message", t->error}}.dump());
      continue;
    }
    static const char* const types[] = {"image/png", "application/pdf", "image/svg+xml",
                                        "video/mp4", "model/gltf-binary"};
    const std::string url = r.downloads.add({t->job.output, t->name, types[int(t->job.kind)]});
    memo_.export_message = "exported " + t->name;
    std::string command = "occ";
    for (const std::string& a : t->job.command()) command += " " + a;
    link_->send_text(
        nlohmann::json{{"t", "download"}, {"url", url}, {"name", t->name}, {"command", command}}
            .dump());
  }
  exports_ = std::move(running);
}

void Session::start_ask(RenderResources& r, const UiOutput& out) {
  if (!out.requests.ask) return;
  const UiRequests::Ask& a = *out.requests.ask;
  if (r.asker == nullptr || ask_) {  // the UI only asks when set up and idle
    memo_.ask.busy = ask_ != nullptr;
    if (r.asker == nullptr && !memo_.ask.history.empty())
      memo_.ask.history.back().error = "no world model (start with --world-model)";
    return;
  }
  ask_ = r.asker->submit(a.sample, a.question, a.arguments);
}

void Session::collect_asks() {
  if (!ask_ || !ask_->finished.load()) return;
  if (!memo_.ask.history.empty()) {
    UiMemo::AskMemo::Entry& e = memo_.ask.history.back();
    e.answer = ask_->answer;
    e.error = ask_->error;
  }
  if (!ask_->error.empty())
    link_->send_text(nlohmann::json{{"t", "error"}, {"message", ask_->error}}.dump(
        -1, ' ', false, nlohmann::json::error_handler_t::replace));
  ask_.reset();
  memo_.ask.busy = false;
}

void Session::export_screen(RenderResources& r, const std::vector<uint8_t>& rgba, int w, int h) {
  ImageRGBA image(w, h);
  for (int y = 0; y < h; ++y)
    std::copy(rgba.begin() + ptrdiff_t(size_t(h - 1 - y) * size_t(w) * 4),
              rgba.begin() + ptrdiff_t(size_t(h - y) * size_t(w) * 4), image.at(0, y));
  const std::string name = "studio-" + std::to_string(link_->id()) + "-" +
                           std::to_string(++export_count_) + "-screen.png";  // not of a scene
  const auto path = r.export_dir / name;
  write_png(path, image, PngWriteOptions{6, true, false});
  const std::string url = r.downloads.add({path, name, "image/png"});
  memo_.export_message = "exported " + name;
  link_->send_text(nlohmann::json{{"t", "download"}, {"url", url}, {"name", name}}.dump());
}

std::string Session::state_json(const UiOutput& out) const {
  const float r = display_.effective_ratio();
  nlohmann::json widgets = nlohmann::json::object();
  for (const auto& [name, rect] : out.widgets)
    widgets[name] = {rect[0] / r, rect[1] / r, rect[2] / r, rect[3] / r};  // CSS pixels
  nlohmann::json visible = nlohmann::json::array();
  for (int c = 0; c < kNumSemanticClasses; ++c) visible.push_back(bool(state_.visible[size_t(c)]));
  const Scene& sc = data_->dataset().scenes[size_t(state_.scene)];
  nlohmann::json j{{"t", "state"},
                   {"frame_number", frames_sent_},
                   {"scene", state_.scene},
                   {"scene_name", sc.name},
                   {"frame", state_.frame},
                   {"frames", int(sc.frames.size())},
                   {"horizon", state_.horizon},
                   {"max_horizon", data_->horizon()},
                   {"playing", state_.playing},
                   {"preset", state_.camera.preset()},
                   {"camera_moved", state_.camera.moved()},
                   {"yaw", state_.camera.yaw_deg()},
                   {"pitch", state_.camera.pitch_deg()},
                   {"visible", visible},
                   {"panels", int(out.viewports.size())},
                   {"width", display_.pixel_width()},
                   {"height", display_.pixel_height()},
                   {"pixel_ratio", r},
                   {"widgets", widgets}};
  if (out.hover) {
    const HoverReadout& h = *out.hover;
    j["hover"] = {{"voxel", {h.voxel.x(), h.voxel.y(), h.voxel.z()}},
                  {"truth", h.truth_class},
                  {"forecast", h.forecast_classes}};
  }
  if (!memo_.ask.history.empty()) {
    const UiMemo::AskMemo::Entry& e = memo_.ask.history.back();
    j["ask"] = {{"busy", memo_.ask.busy},
                {"where", e.where},
                {"question", e.question},
                {"answer", e.answer},
                {"error", e.error}};
  }
  if (!error_.empty()) j["error"] = error_;
  // An untrained model's answer may hold invalid UTF-8 (byte pieces): replaced, not thrown.
  return j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

FrameTimes Session::render(RenderResources& r) {
  FrameTimes times;
  const auto t0 = Clock::now();
  ensure_context(r.ui);
  ImGuiIO& io = ImGui::GetIO();
  bool had_input = false, more_input = false;
  float ratio = 1.0f;
  if (platform_ != nullptr) {
    ratio = platform_->new_frame(had_input);
    display_.css_width = std::max(1, int(std::lround(io.DisplaySize.x / ratio)));
    display_.css_height = std::max(1, int(std::lround(io.DisplaySize.y / ratio)));
    display_.pixel_ratio = ratio;
  } else {
    std::lock_guard<std::mutex> lock(mutex_);
    had_input = queue_.apply_frame(io, display_) > 0;
    more_input = !queue_.empty();
    ratio = display_.effective_ratio();
  }
  if (ratio != style_scale_) {
    ImGuiStyle style;
    ImGui::StyleColorsDark(&style);
    style.ScaleAllSizes(ratio);
    ImGui::GetStyle() = style;
    io.FontGlobalScale = ratio;
    style_scale_ = ratio;
  }
  const int width =
      platform_ != nullptr ? std::max(1, int(io.DisplaySize.x)) : display_.pixel_width();
  const int height =
      platform_ != nullptr ? std::max(1, int(io.DisplaySize.y)) : display_.pixel_height();
  io.DisplaySize = ImVec2(float(width), float(height));
  io.DeltaTime = float(std::clamp(ms_between(last_frame_, t0) / 1000.0, 1e-3, 0.5));
  last_frame_ = t0;
  advance_playback(state_, *data_, ms_between(last_playback_, t0) / 1000.0);
  last_playback_ = t0;

  collect_exports(r);
  collect_asks();
  if (r.world_model != nullptr && !memo_.ask.world_model) memo_.ask.world_model = *r.world_model;
  if (!data_->forecasts().empty()) scores_seen_ = data_->scores().generation();
  UiOutput out;
  try {
    if (!camera_initialised_) {
      state_.camera.apply_preset("chase", GridSpec::occ3d(), ego_height(state_, *data_, memo_),
                                 width, height);
      camera_initialised_ = true;
    }
    Source source(*this, r.ui);
    r.ui.new_frame();
    ImGui::NewFrame();
    try {
      out = draw_ui(state_, *data_, source, memo_, ratio);
    } catch (...) {
      ImGui::ErrorCheckEndFrameRecover(nullptr);
      ImGui::EndFrame();
      throw;
    }
    ImGui::Render();
    const auto t1 = Clock::now();
    times.ui_ms = ms_between(t0, t1);
    render_viewports(r, out, times);
    const auto t2 = Clock::now();
    times.viewports_ms = ms_between(t1, t2);
    const std::vector<uint8_t>& pixels = r.ui.draw(ImGui::GetDrawData(), width, height);
    const auto t3 = Clock::now();
    times.draw_ms = ms_between(t2, t3);
    // Only a changed picture goes out (hovering over empty UI, a settle frame, ...).
    const size_t hash = std::hash<std::string_view>{}(
        std::string_view(reinterpret_cast<const char*>(pixels.data()), pixels.size()));
    if (hash != last_hash_ || frames_sent_ == 0) {
      last_hash_ = hash;
      if (r.stream) {
        auto jpeg = std::make_shared<const std::string>(
            r.jpeg.encode(pixels.data(), width, height, /*bottom_up=*/true, r.jpeg_quality));
        link_->send_frame(std::move(jpeg));
      }
      ++frames_sent_;
      link_->send_text(state_json(out));
    }
    times.encode_ms = ms_between(t3, Clock::now());
    start_exports(r, out);
    start_ask(r, out);
    if (out.requests.export_screen) export_screen(r, pixels, width, height);
    error_.clear();
  } catch (const Error& e) {
    // A frame that cannot be read: say so and fall back to the first frame of the scene.
    error_ = e.what();
    std::fprintf(stderr, "studio: %s\n", e.what());
    memo_.export_message = e.what();
    link_->send_text(nlohmann::json{{"t", "error"}, {"message", e.what()}}.dump());
    // Retry once at a frame that may be readable; if that fails too, wait for the user.
    if (state_.frame != 0 || state_.scene != 0) {
      state_.frame = 0;
      state_.scene = 0;
      more_input = true;
    }
    memo_.metrics_key = {-1, -1, -1, -1};
    if (!ask_) memo_.ask.busy = false;  // a question the failed frame asked was not sent
  }
  if (had_input || more_input) {
    settle_frames_ = 1;
  } else if (settle_frames_ > 0) {
    --settle_frames_;
  }
  times.total_ms = ms_between(t0, Clock::now());
  return times;
}

}  // namespace occ::studio
