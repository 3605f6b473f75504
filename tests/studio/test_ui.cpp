// The studio's UI driven with synthetic input and no display: ImGui runs on the CPU, a fake
// ViewportSource stands in for the GL viewports, and InputQueue feeds events exactly as the page
// sends them.
#include <imgui.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <thread>

#include <cmath>
#include <memory>
#include <string>

#include <gtest/gtest.h>

#include "analysis/occupancy_metrics.h"
#include "scenes/error.h"
#include "studio/ask.h"
#include "studio/input.h"
#include "studio/studio_data.h"
#include "studio/ui.h"
#include "studio/view_state.h"
#include "studio_world.h"

namespace occ::studio {
namespace {

// Viewport images that are not there; surface_point answers with a fixed world point so hover
// can be checked against the grids.
class FakeSource : public ViewportSource {
 public:
  void* texture(int index, int, int) override {
    return reinterpret_cast<void*>(intptr_t(index + 1));
  }
  std::optional<Eigen::Vector3f> surface_point(int, float, float) override { return point; }
  std::optional<Eigen::Vector3f> point;
};

class UiDriver {
 public:
  explicit UiDriver(std::shared_ptr<StudioData> data) : data_(std::move(data)) {
    context_ = ImGui::CreateContext();
    ImGui::SetCurrentContext(context_);
    ImGuiIO& io = ImGui::GetIO();
    io.IniFilename = nullptr;
    configure_key_map(io);
    unsigned char* pixels = nullptr;
    int w = 0, h = 0;
    io.Fonts->GetTexDataAsRGBA32(&pixels, &w, &h);  // builds the atlas: no GPU needed
    io.Fonts->SetTexID(reinterpret_cast<void*>(intptr_t(99)));
    select_scene(state, *data_, 0);
    frame();
  }
  ~UiDriver() { ImGui::DestroyContext(context_); }

  void frame() {
    ImGui::SetCurrentContext(context_);
    ImGuiIO& io = ImGui::GetIO();
    queue.apply_frame(io, display);
    io.DisplaySize = ImVec2(float(display.pixel_width()), float(display.pixel_height()));
    io.DeltaTime = 1.0f / 60.0f;
    ImGui::NewFrame();
    out = draw_ui(state, *data_, source, memo, display.effective_ratio());
    ImGui::Render();
  }
  // Frames until every queued event is applied, then one more (as the studio settles).
  void run() {
    do frame();
    while (!queue.empty());
    frame();
  }

  std::array<float, 4> rect(const std::string& name) const {
    const auto it = out.widgets.find(name);
    EXPECT_NE(it, out.widgets.end()) << "no widget " << name;
    return it == out.widgets.end() ? std::array<float, 4>{} : it->second;
  }
  // A point inside widget `name` at fractions (fx, fy) of its size.
  ImVec2 at(const std::string& name, float fx = 0.5f, float fy = 0.5f) const {
    const auto r = rect(name);
    return ImVec2(r[0] + fx * r[2], r[1] + fy * r[3]);
  }

  void push(EventKind kind, ImVec2 p, int dom_button = 0) {
    InputEvent e;
    e.kind = kind;
    e.x = p.x;
    e.y = p.y;
    e.button = dom_button;
    queue.push(e);
  }
  void click(const std::string& name) {
    const ImVec2 p = at(name);
    push(EventKind::MouseMove, p);
    push(EventKind::MouseDown, p);
    push(EventKind::MouseUp, p);
    run();
  }
  void drag(ImVec2 from, ImVec2 to, int button = 0, int steps = 6) {
    push(EventKind::MouseMove, from);
    push(EventKind::MouseDown, from, button);
    run();
    for (int i = 1; i <= steps; ++i) {
      const float t = float(i) / float(steps);
      push(EventKind::MouseMove,
           ImVec2(from.x + t * (to.x - from.x), from.y + t * (to.y - from.y)));
      run();
    }
    push(EventKind::MouseUp, to, button);
    run();
  }
  void key(const char* code) {
    InputEvent e;
    e.kind = EventKind::Key;
    e.key = code;
    e.down = true;
    queue.push(e);
    e.down = false;
    queue.push(e);
    run();
  }

  StudioData& data() { return *data_; }

  ViewState state;
  UiMemo memo;
  InputQueue queue;
  DisplaySize display;
  FakeSource source;
  UiOutput out;

 private:
  std::shared_ptr<StudioData> data_;
  ImGuiContext* context_ = nullptr;
};

std::shared_ptr<StudioData> world_data() {
  const auto& w = test::studio_world();
  return StudioData::open(w.data, {w.copy});
}

TEST(StudioUi, PlayButtonTogglesPlayback) {
  UiDriver ui(world_data());
  EXPECT_FALSE(ui.state.playing);
  ui.click("play");
  EXPECT_TRUE(ui.state.playing);
  ui.click("play");
  EXPECT_FALSE(ui.state.playing);
}

TEST(StudioUi, DraggingTheTimelineMovesTheFrame) {
  UiDriver ui(world_data());
  const int start = ui.state.frame;
  ui.drag(ui.at("timeline", 0.02f), ui.at("timeline", 0.99f));
  EXPECT_EQ(ui.state.frame, test::kStudioWorldFrames - 1);
  ui.drag(ui.at("timeline", 0.99f), ui.at("timeline", 0.01f));
  EXPECT_EQ(ui.state.frame, 0);
  EXPECT_NE(start, test::kStudioWorldFrames - 1);
}

TEST(StudioUi, PresetButtonsSetTheCamera) {
  UiDriver ui(world_data());
  ui.click("preset_bev");
  EXPECT_EQ(ui.state.camera.preset(), "bev");
  EXPECT_FALSE(ui.state.camera.moved());
  EXPECT_EQ(ui.state.camera.pose().projection, ProjectionKind::Orthographic);
  ui.click("preset_front");
  EXPECT_EQ(ui.state.camera.preset(), "front");
  EXPECT_EQ(ui.state.camera.pose().projection, ProjectionKind::Perspective);
}

TEST(StudioUi, DraggingAViewportOrbitsAndTheWheelZooms) {
  UiDriver ui(world_data());
  ui.click("preset_orbit");
  const float yaw = ui.state.camera.yaw_deg();
  ui.drag(ui.at("viewport_0", 0.3f), ui.at("viewport_0", 0.7f));
  EXPECT_TRUE(ui.state.camera.moved());
  EXPECT_GT(std::abs(ui.state.camera.yaw_deg() - yaw), 10.0f);

  const Camera before = ui.state.camera.pose();
  const float distance = (before.eye - before.target).norm();
  ui.push(EventKind::MouseMove, ui.at("viewport_0"));
  InputEvent wheel;
  wheel.kind = EventKind::Wheel;
  wheel.dy = -2;  // DOM: negative deltaY = away from the user = zoom in
  ui.queue.push(wheel);
  ui.run();
  const Camera after = ui.state.camera.pose();
  EXPECT_LT((after.eye - after.target).norm(), distance * 0.95f);

  // A right-button drag pans: eye and target move together.
  ui.drag(ui.at("viewport_0", 0.5f), ui.at("viewport_0", 0.6f), /*dom right*/ 2);
  const Camera panned = ui.state.camera.pose();
  EXPECT_GT((panned.target - after.target).norm(), 0.5f);
  EXPECT_NEAR((panned.eye - panned.target).norm(), (after.eye - after.target).norm(), 1e-3f);
}

TEST(StudioUi, ClassTogglesHideClasses) {
  UiDriver ui(world_data());
  EXPECT_TRUE(ui.state.visible[0]);
  ui.click("class_others");
  EXPECT_FALSE(ui.state.visible[0]);
  EXPECT_FALSE(ui.state.all_visible());
  ui.click("class_others");
  EXPECT_TRUE(ui.state.all_visible());
}

TEST(StudioUi, SelectingASceneResetsTheTimeline) {
  UiDriver ui(world_data());
  ui.drag(ui.at("timeline", 0.02f), ui.at("timeline", 0.99f));
  ui.click("scene_1");
  EXPECT_EQ(ui.state.scene, 1);
  EXPECT_EQ(ui.state.frame, ui.state.horizon);
  EXPECT_FALSE(ui.state.playing);
}

TEST(StudioUi, KeyboardShortcutsPlayAndStep) {
  UiDriver ui(world_data());
  const int frame = ui.state.frame;
  ui.key("ArrowRight");
  EXPECT_EQ(ui.state.frame, frame + 1);
  ui.key("ArrowLeft");
  EXPECT_EQ(ui.state.frame, frame);
  ui.key("Space");
  EXPECT_TRUE(ui.state.playing);
  ui.key("ArrowUp");
  EXPECT_EQ(ui.state.horizon, 2);
}

TEST(StudioUi, HoverReadsTheVoxelInTruthAndForecast) {
  auto data = world_data();
  UiDriver ui(data);
  // A voxel that is occupied in the truth of the current frame.
  const auto truth = data->truth(ui.state.scene, ui.state.frame);
  int oi = -1, oj = -1, ok = -1;
  for (int i = 100; i < 200 && oi < 0; ++i)
    for (int k = 0; k < 16 && oi < 0; ++k)
      if (truth->occupied(i, 100, k)) oi = i, oj = 100, ok = k;
  ASSERT_GE(oi, 0);
  ui.source.point = truth->spec.voxel_center(oi, oj, ok);
  ui.push(EventKind::MouseMove, ui.at("viewport_0"));
  ui.run();
  ASSERT_TRUE(ui.out.hover.has_value());
  EXPECT_EQ(ui.out.hover->voxel, Eigen::Vector3i(oi, oj, ok));
  EXPECT_EQ(ui.out.hover->truth_class, truth->at(oi, oj, ok));
  ASSERT_EQ(ui.out.hover->forecast_classes.size(), 1u);
  const auto forecast = data->forecast(0, ui.state.scene, ui.state.frame, ui.state.horizon);
  ASSERT_TRUE(forecast);
  EXPECT_EQ(ui.out.hover->forecast_classes[0], forecast->at(oi, oj, ok));
}

TEST(StudioUi, MetricsComeFromTheEvalAccumulator) {
  auto data = world_data();
  UiDriver ui(data);
  ASSERT_EQ(ui.memo.metrics.size(), 1u);
  ASSERT_TRUE(ui.memo.metrics[0].has_value());
  OccupancyMetrics m(1, MetricConvention::OccWorld);
  m.add(0, *data->forecast(0, ui.state.scene, ui.state.frame, ui.state.horizon),
        *data->truth(ui.state.scene, ui.state.frame));
  EXPECT_DOUBLE_EQ(ui.memo.metrics[0]->miou, m.scores(0).miou);
  EXPECT_DOUBLE_EQ(ui.memo.metrics[0]->iou, m.scores(0).iou);
  // A copy forecast one step ahead of a moving ego is not perfect.
  EXPECT_LT(ui.memo.metrics[0]->iou, 1.0);
}

TEST(StudioUi, PanelsAreTruthForecastAndDiff) {
  UiDriver ui(world_data());
  ASSERT_EQ(ui.out.viewports.size(), 3u);
  EXPECT_EQ(ui.out.viewports[0].panel.kind, PanelKind::Truth);
  EXPECT_EQ(ui.out.viewports[1].panel.kind, PanelKind::Forecast);
  EXPECT_EQ(ui.out.viewports[2].panel.kind, PanelKind::Diff);
  // The three share the row: same size, side by side.
  EXPECT_FLOAT_EQ(ui.out.viewports[0].width, ui.out.viewports[2].width);
  EXPECT_LT(ui.out.viewports[0].x, ui.out.viewports[1].x);
}

TEST(StudioUi, ExportButtonsRequestExportsOnce) {
  const std::pair<const char*, ExportKind> buttons[] = {
      {"export_png", ExportKind::Png},
      {"export_figure_pdf", ExportKind::FigurePdf},
      {"export_figure_svg", ExportKind::FigureSvg},
      {"export_mp4", ExportKind::Video},
      {"export_gltf", ExportKind::Gltf}};
  for (const auto& [name, kind] : buttons) {
    UiDriver ui(world_data());
    const ImVec2 p = ui.at(name);
    ui.push(EventKind::MouseMove, p);
    ui.push(EventKind::MouseDown, p);
    ui.push(EventKind::MouseUp, p);
    // The move, the press and the release each get a frame; the release frame reports the click.
    int requests = 0;
    for (int i = 0; i < 6; ++i) {
      ui.frame();
      for (ExportKind k : ui.out.requests.exports) {
        EXPECT_EQ(k, kind) << name;
        ++requests;
      }
      EXPECT_FALSE(ui.out.requests.export_screen);
    }
    EXPECT_EQ(requests, 1) << name;
    EXPECT_TRUE(ui.queue.empty());
  }
}

TEST(StudioUi, ExportProgressIsShown) {
  UiDriver ui(world_data());
  ui.memo.exports.push_back({"studio-1-1-scene.mp4", 0.25});
  ui.frame();
  EXPECT_TRUE(ui.out.widgets.count("export_progress"));
  ui.memo.exports.clear();
  ui.frame();
  EXPECT_FALSE(ui.out.widgets.count("export_progress"));
}

TEST(StudioUi, SingleLabelsFileShowsOneTruthPanel) {
  const std::filesystem::path sample =
      std::filesystem::path(OCC_SHARED_DIR) / "data" / "occ3d_sample" / "labels.npz";
  ASSERT_TRUE(std::filesystem::exists(sample)) << sample;  // a real frame: must not be skipped
  auto data = StudioData::open(sample, {});
  EXPECT_TRUE(data->single_file());
  UiDriver ui(data);
  ASSERT_EQ(ui.out.viewports.size(), 1u);
  EXPECT_EQ(ui.out.viewports[0].panel.kind, PanelKind::Truth);
  ui.drag(ui.at("timeline", 0.1f), ui.at("timeline", 0.9f));
  EXPECT_EQ(ui.state.frame, 0);
}

// 1.86 samples button state once per frame: a press and release that arrive together must be
// split over two frames or the click is lost.
TEST(StudioInput, AClickIsHeldForAFrame) {
  ImGuiContext* ctx = ImGui::CreateContext();
  ImGuiIO& io = ImGui::GetIO();
  DisplaySize display;
  InputQueue q;
  InputEvent down;
  down.kind = EventKind::MouseDown;
  down.x = 10;
  down.y = 20;
  InputEvent up = down;
  up.kind = EventKind::MouseUp;
  q.push(down);
  q.push(up);
  EXPECT_EQ(q.apply_frame(io, display), 1u);
  EXPECT_TRUE(io.MouseDown[0]);
  EXPECT_EQ(q.apply_frame(io, display), 1u);
  EXPECT_FALSE(io.MouseDown[0]);
  EXPECT_TRUE(q.empty());
  ImGui::DestroyContext(ctx);
}

TEST(StudioInput, MovesCoalesceAndScaleByThePixelRatio) {
  ImGuiContext* ctx = ImGui::CreateContext();
  ImGuiIO& io = ImGui::GetIO();
  DisplaySize display;
  InputQueue q;
  InputEvent resize;
  resize.kind = EventKind::Resize;
  resize.width = 800;
  resize.height = 600;
  resize.pixel_ratio = 2;
  q.push(resize);
  for (int i = 0; i < 50; ++i) {
    InputEvent m;
    m.kind = EventKind::MouseMove;
    m.x = float(i);
    m.y = 7;
    q.push(m);
  }
  EXPECT_EQ(q.size(), 2u);
  q.apply_frame(io, display);
  EXPECT_EQ(display.pixel_width(), 1600);
  EXPECT_FLOAT_EQ(io.MousePos.x, 98.0f);
  EXPECT_FLOAT_EQ(io.MousePos.y, 14.0f);
  // Frames are capped at 4096 device pixels a side.
  display.css_width = 3000;
  EXPECT_LE(display.pixel_width(), 4096);
  ImGui::DestroyContext(ctx);
}

TEST(StudioViewState, PlaybackAdvancesAtTwoFramesPerSecondAndWraps) {
  auto data = world_data();
  ViewState s;
  select_scene(s, *data, 0);
  s.frame = 0;
  EXPECT_FALSE(advance_playback(s, *data, 10.0));  // paused
  s.playing = true;
  EXPECT_FALSE(advance_playback(s, *data, 0.3));
  EXPECT_TRUE(advance_playback(s, *data, 0.3));
  EXPECT_EQ(s.frame, 1);
  s.speed = 2;
  EXPECT_TRUE(advance_playback(s, *data, 0.5));
  EXPECT_EQ(s.frame, 3);
  s.frame = test::kStudioWorldFrames - 1;
  s.playback_clock = 0;
  EXPECT_TRUE(advance_playback(s, *data, 0.25));
  EXPECT_EQ(s.frame, 0);
  EXPECT_NEAR(seconds_to_next_frame(s), 0.25, 1e-9);
}

TEST(StudioViewState, ForecastPanelsWalkLikeRollingVideo) {
  auto data = world_data();
  // At frame n and horizon h the forecast made at n - h, step h - 1.
  EXPECT_EQ(data->forecast(0, 0, 0, 1), nullptr);  // no frame before the first
  EXPECT_EQ(data->forecast(0, 0, 3, 0), nullptr);
  EXPECT_EQ(data->forecast(0, 0, 3, 7), nullptr);  // beyond the horizon
  const auto g = data->forecast(0, 0, 3, 2);
  ASSERT_TRUE(g);
  const Scene& sc = data->dataset().scenes[0];
  const Forecast f = read_forecast(test::studio_world().copy, sc.name, sc.frames[1].token);
  EXPECT_EQ(g->semantics, f.steps[1].semantics);
}

// The Ask window without --world-model says how to enable it and sends nothing.
TEST(StudioUi, AskWithoutAWorldModelSaysHowToEnableIt) {
  UiDriver ui(world_data());
  EXPECT_TRUE(ui.out.widgets.count("ask_window"));
  EXPECT_FALSE(ui.out.widgets.count("ask_input"));
  EXPECT_FALSE(ui.out.widgets.count("ask_button"));
  EXPECT_FALSE(ui.out.requests.ask.has_value());
}

// Typing a question and pressing Ask sends `occ ask` about the frame on screen with the world
// model's files; while it runs the button is disabled and a second press sends nothing.
TEST(StudioUi, TypingAQuestionAndPressingAskQueuesOccAsk) {
  UiDriver ui(world_data());
  WorldModelSetup wm;
  wm.occ = "/usr/bin/occ";
  wm.weights = "/runs/r3/world_model.safetensors";
  wm.text_tokenizer = "/d/text.model";
  ui.memo.ask.world_model = wm;
  ui.run();
  set_frame(ui.state, ui.data(), 2);
  ui.run();
  ASSERT_EQ(ui.state.frame, 2);
  // An empty question is refused in the panel.
  ui.click("ask_button");
  EXPECT_FALSE(ui.out.requests.ask.has_value());
  EXPECT_EQ(ui.memo.ask.message, "type a question first");

  ui.click("ask_input");
  InputEvent text;
  text.kind = EventKind::Text;
  text.text = "How many cars are there?";
  ui.queue.push(text);
  ui.run();
  EXPECT_EQ(ui.memo.ask.input, "How many cars are there?");
  EXPECT_EQ(ui.state.frame, 2);  // typing (spaces included) is not a shortcut
  EXPECT_FALSE(ui.state.playing);

  // Press Ask: the request comes out of exactly one frame.
  const ImVec2 p = ui.at("ask_button");
  ui.push(EventKind::MouseMove, p);
  ui.push(EventKind::MouseDown, p);
  ui.push(EventKind::MouseUp, p);
  std::optional<UiRequests::Ask> asked;
  int requests = 0;
  do {
    ui.frame();
    if (ui.out.requests.ask) {
      asked = ui.out.requests.ask;
      ++requests;
    }
  } while (!ui.queue.empty());
  ui.frame();
  ASSERT_TRUE(asked.has_value());
  EXPECT_EQ(requests, 1);
  const auto& w = test::studio_world();
  const std::string scene = ui.data().dataset().scenes[0].name;
  const std::string sample = ui.data().dataset().root + ":" + scene + ":2";
  EXPECT_EQ(asked->sample, sample);
  EXPECT_EQ(asked->question, "How many cars are there?");
  const std::vector<std::string> expected{"ask",
                                          sample,
                                          "How many cars are there?",
                                          "-w",
                                          "/runs/r3/world_model.safetensors",
                                          "--text-tokenizer",
                                          "/d/text.model"};
  EXPECT_EQ(asked->arguments, expected);
  EXPECT_EQ(std::filesystem::path(ui.data().dataset().root), std::filesystem::path(w.data));
  EXPECT_TRUE(ui.memo.ask.busy);
  EXPECT_TRUE(ui.out.widgets.count("ask_busy"));
  ASSERT_EQ(ui.memo.ask.history.size(), 1u);
  EXPECT_EQ(ui.memo.ask.history[0].where, scene + ", frame 2");

  ui.click("ask_button");
  EXPECT_FALSE(ui.out.requests.ask.has_value());

  // The session fills the answer in (studio/session.cpp); the panel shows it below the question.
  ui.memo.ask.history[0].answer = "There are 2 cars.";
  ui.memo.ask.busy = false;
  ui.run();
  EXPECT_TRUE(ui.out.widgets.count("ask_answer"));
  EXPECT_FALSE(ui.out.widgets.count("ask_busy"));
  ui.memo.ask.history[0].error = "occ ask failed: x";
  ui.run();
  EXPECT_TRUE(ui.out.widgets.count("ask_error"));
}

// The worker runs the executable as a child: stdout is the answer, a failure is an error that
// ends with the child's last stderr line, a missing executable is an error too.
TEST(StudioAsk, TheWorkerRunsTheChildAndReportsAnswersAndErrors) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("occ_studio_ask_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const fs::path fake = dir / "occ";
  {
    std::ofstream f(fake);
    f << "#!/bin/sh\n"
         "if [ \"$3\" = fail ]; then echo 'loading' >&2; echo 'Error: x.safetensors: bad' >&2; "
         "exit 1; fi\n"
         "echo \"  $1|$2|$3  \"\n";
  }
  fs::permissions(fake, fs::perms::owner_all);
  std::atomic<int> wakes{0};
  AskWorker worker(fake, [&wakes]() { ++wakes; });
  auto wait = [](const std::shared_ptr<AskTicket>& t) {
    for (int i = 0; i < 500 && !t->finished.load(); ++i)
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    return t->finished.load();
  };
  auto ok = worker.submit("d:s:1", "how many?", {"ask", "d:s:1", "how many?"});
  auto bad = worker.submit("d:s:1", "fail", {"ask", "d:s:1", "fail"});
  ASSERT_TRUE(wait(ok));
  EXPECT_EQ(ok->answer, "ask|d:s:1|how many?");
  EXPECT_EQ(ok->error, "");
  ASSERT_TRUE(wait(bad));
  EXPECT_EQ(bad->answer, "");
  EXPECT_EQ(bad->error, "occ ask failed: Error: x.safetensors: bad");
  EXPECT_GE(wakes.load(), 2);

  AskWorker missing(dir / "no-such-occ", []() {});
  auto t = missing.submit("d:s:1", "q", {"ask"});
  ASSERT_TRUE(wait(t));
  EXPECT_NE(t->error.find("no-such-occ"), std::string::npos) << t->error;
  fs::remove_all(dir);
}

// --world-model takes a run folder or its weights; the files beside them must be there.
TEST(StudioAsk, ResolvingTheWorldModelNamesWhatIsMissing) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("occ_studio_wm_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  auto touch = [](const fs::path& p) { std::ofstream(p) << "x"; };
  try {
    resolve_world_model("occ", dir.string(), "", "", "");
    ADD_FAILURE() << "no weights accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("world_model.safetensors"), std::string::npos);
  }
  touch(dir / "world_model.safetensors");
  try {
    resolve_world_model("occ", dir.string(), "", "", "");
    ADD_FAILURE() << "no actions.json accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("actions.json"), std::string::npos);
  }
  touch(dir / "actions.json");
  touch(dir / "text.model");
  const WorldModelSetup s = resolve_world_model("occ", dir.string(), "", "", "");
  EXPECT_EQ(s.weights, (dir / "world_model.safetensors").string());
  EXPECT_EQ(s.actions, "");  // occ ask finds it beside the weights
  EXPECT_EQ(ask_arguments(s, "d:s:0", "q"),
            (std::vector<std::string>{"ask", "d:s:0", "q", "-w", s.weights}));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace occ::studio

namespace occ::studio {
namespace {

// The browser's per-scene scores are the accumulator `occ eval` uses, summed over every anchor
// with a forecast; the table sorts by the column header clicked (mIoU: worst first, then best
// first); the metrics panel draws the horizon curves.
TEST(StudioUi, SceneTableSortsByTheClickedColumn) {
  auto data = world_data();
  data->scores().wait(0, MetricConvention::OccWorld);
  UiDriver ui(data);
  ui.state.horizon = 2;
  ui.frame();
  ASSERT_EQ(ui.memo.scores.size(), 1u);
  const ScoreView& v = ui.memo.scores[0];
  ASSERT_EQ(v.done, v.total);
  const int scenes = int(data->dataset().scenes.size());
  for (int s = 0; s < scenes; ++s) {
    // The same numbers, straight from the accumulator over the rolling walk's pairs.
    OccupancyMetrics m(1);
    for (int n = 0; n < int(data->dataset().scenes[size_t(s)].frames.size()); ++n)
      if (auto g = data->forecast(0, s, n, 2)) m.add(0, *g, *data->truth(s, n));
    ASSERT_TRUE(v.scenes[size_t(s)].has_value()) << s;
    EXPECT_NEAR(v.scenes[size_t(s)]->miou, m.scores(0).miou, 1e-12) << s;
    EXPECT_EQ(v.scenes[size_t(s)]->frames, m.scores(0).frames);
  }
  int worst = 0, best = 0;
  for (int s = 1; s < scenes; ++s) {
    if (v.scenes[size_t(s)]->miou < v.scenes[size_t(worst)]->miou) worst = s;
    if (v.scenes[size_t(s)]->miou > v.scenes[size_t(best)]->miou) best = s;
  }
  ASSERT_NE(worst, best) << "the world's scenes should score differently";
  const auto first_row = [&]() {
    for (int s = 0; s < scenes; ++s)
      if (ui.rect("scene_" + std::to_string(s))[1] == ui.rect("scene_row_0")[1]) return s;
    return -1;
  };
  // The mIoU header sorts worst first; clicked again, best first.
  ui.click("sort_miou");
  ui.run();
  EXPECT_EQ(ui.state.scene_sort, SceneSort::MIoU);
  EXPECT_FALSE(ui.state.sort_descending);
  EXPECT_EQ(first_row(), worst);
  ui.click("sort_miou");
  ui.run();
  EXPECT_TRUE(ui.state.sort_descending);
  EXPECT_EQ(first_row(), best);
  // Another column starts ascending: the scene names, then the other way round.
  ui.click("sort_scene");
  ui.run();
  EXPECT_EQ(ui.state.scene_sort, SceneSort::Name);
  EXPECT_EQ(first_row(), 0);
  ui.click("sort_scene");
  ui.run();
  EXPECT_EQ(first_row(), scenes - 1);
  // The curves: one value per step, mIoU and IoU; this scene's at the horizon equals its row.
  for (const char* c : {"curve_scene", "curve_all", "curve_scene_iou", "curve_all_iou"})
    EXPECT_TRUE(ui.out.widgets.count(c)) << c;
  const ScoreView& w = ui.memo.scores[0];
  ASSERT_EQ(w.scene_curve.size(), size_t(data->forecasts()[0].manifest.horizon));
  ASSERT_EQ(w.scene_iou_curve.size(), w.scene_curve.size());
  EXPECT_NEAR(w.scene_iou_curve[1], w.scenes[size_t(ui.state.scene)]->iou, 1e-12);
  EXPECT_NEAR(w.scene_curve[1], w.scenes[size_t(ui.state.scene)]->miou, 1e-12);
}

}  // namespace
}  // namespace occ::studio
