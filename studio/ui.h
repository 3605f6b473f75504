// The studio's ImGui windows: dataset browser, timeline, camera presets, class legend with
// visibility toggles, metrics, exports, and the viewports with hover read-outs. Runs between
// ImGui::NewFrame() and ImGui::Render() and touches no GL: viewport images come through
// ViewportSource, so tests drive the whole UI with synthetic input and a fake source.
#pragma once

#include <array>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <tuple>
#include <vector>

#include <Eigen/Core>

#include "analysis/occupancy_metrics.h"
#include "studio/ask.h"
#include "studio/exports.h"
#include "studio/scene_scores.h"
#include "studio/view_state.h"

namespace occ::studio {

class StudioData;

// Where a viewport sits in the frame (device pixels, top-left origin).
struct ViewportRect {
  PanelSpec panel;
  float x = 0, y = 0, width = 0, height = 0;
};

class ViewportSource {
 public:
  virtual ~ViewportSource() = default;
  // An ImTextureID that will hold panel `index`'s image (width x height) when the frame is drawn.
  virtual void* texture(int index, int width, int height) = 0;
  // A world point just inside the surface seen at pixel (px, py) of panel `index`'s last image,
  // or nullopt for background / no image yet.
  virtual std::optional<Eigen::Vector3f> surface_point(int index, float px, float py) = 0;
};

// What the user asked for this frame, beyond the view state.
struct UiRequests {
  std::vector<ExportKind> exports;  // background exports asked for (studio/exports.h)
  bool export_screen = false;       // the whole studio frame as a lossless PNG
  // A question for the world model about the frame on screen (the Ask window's button).
  struct Ask {
    std::string sample;  // DATASET_DIR:SCENE:FRAME
    std::string question;
    std::vector<std::string> arguments;  // `occ ask ...` (studio/ask.h), the executable left out
  };
  std::optional<Ask> ask;
};

// The voxel under the mouse.
struct HoverReadout {
  int panel = -1;
  Eigen::Vector3i voxel{0, 0, 0};
  Eigen::Vector3f position{0, 0, 0};  // voxel centre, metres, ego frame
  int truth_class = -1;               // -1 = unknown (no grid)
  std::vector<int> forecast_classes;  // per forecaster, -1 = no forecast at this frame
};

struct UiOutput {
  std::vector<ViewportRect> viewports;
  UiRequests requests;
  std::optional<HoverReadout> hover;
  // Named widgets' rectangles (device pixels: x, y, width, height), for the page's tests and
  // the state message: "play", "timeline", "horizon", "preset_bev", "export_png", ...
  std::map<std::string, std::array<float, 4>> widgets;
};

// What the UI remembers between frames besides ViewState: metric results (recomputed only when
// the sample changes) and the last export's message.
struct UiMemo {
  std::tuple<int, int, int, int> metrics_key{-1, -1, -1, -1};  // scene, frame, horizon, convention
  std::vector<std::optional<StepScores>> metrics;              // per forecaster
  std::tuple<int, int> ego_key{-1, -1};
  float ego_height = 0;
  std::string export_message;
  // Per-scene scores (studio/scene_scores.h) as last asked for: forecaster 0 at the horizon.
  std::tuple<int, int, int, int> scores_key{-1, -1, -1, -1};  // convention, horizon, scene, gen
  std::vector<ScoreView> scores;                              // per forecaster
  // The exports in flight, as the session last saw them.
  struct ExportLine {
    std::string name;
    double progress = 0;  // 0..1
  };
  std::vector<ExportLine> exports;
  // The Ask window: the world model set up with --world-model (nullopt: the window says how),
  // the question being typed, whether one is being answered, and the answers so far.
  struct AskMemo {
    std::optional<WorldModelSetup> world_model;
    std::string input;  // the text field (kMaxQuestion bytes at most)
    bool busy = false;
    struct Entry {
      std::string where;  // "scene-0000, frame 3"
      std::string question, answer, error;
    };
    std::vector<Entry> history;  // newest last
    std::string message;         // why the last Ask could not be sent
  } ask;
};

// Draws every window for this frame and applies the user's input to `state`. `scale` is the
// device pixel ratio (layout sizes are in CSS pixels times it).
UiOutput draw_ui(ViewState& state, StudioData& data, ViewportSource& viewports, UiMemo& memo,
                 float scale);

// Ground height under the ego for the camera presets, from the current truth frame (memoised).
float ego_height(const ViewState& state, StudioData& data, UiMemo& memo);

}  // namespace occ::studio
