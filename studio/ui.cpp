#include "studio/ui.h"

#include <imgui.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <optional>
#include <string>
#include <vector>

#include "render/camera.h"
#include "render/scene_geometry.h"
#include "scenes/classes.h"
#include "studio/studio_data.h"

namespace occ::studio {
namespace {

constexpr ImGuiWindowFlags kFixedWindow = ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoResize |
                                          ImGuiWindowFlags_NoCollapse |
                                          ImGuiWindowFlags_NoSavedSettings;

ImVec4 class_colour(int c) {
  const Rgb rgb = class_color(c, Palette::OccWorld);
  return ImVec4(rgb.r / 255.0f, rgb.g / 255.0f, rgb.b / 255.0f, 1.0f);
}

std::string class_label(int c) {
  if (c < 0) return "-";
  return std::string(class_name(c));
}

void remember(UiOutput& out, const char* name) {
  const ImVec2 lo = ImGui::GetItemRectMin(), hi = ImGui::GetItemRectMax();
  out.widgets[name] = {lo.x, lo.y, hi.x - lo.x, hi.y - lo.y};
}

void apply_preset(ViewState& state, StudioData& data, UiMemo& memo, const std::string& name) {
  state.camera.apply_preset(name, GridSpec::occ3d(), ego_height(state, data, memo), 1280, 720);
}

// The per-scene scores and horizon curves, refreshed when a scene more is scored.
void update_scores(const ViewState& state, StudioData& data, UiMemo& memo) {
  if (data.forecasts().empty() || data.single_file()) {
    memo.scores.clear();
    return;
  }
  SceneScores& scores = data.scores();
  const auto key =
      std::make_tuple(int(state.convention), state.horizon, state.scene, scores.generation());
  if (memo.scores_key == key && memo.scores.size() == data.forecasts().size()) return;
  memo.scores_key = key;
  memo.scores.clear();
  for (size_t f = 0; f < data.forecasts().size(); ++f)
    memo.scores.push_back(scores.view(int(f), state.convention, state.horizon, state.scene));
}

// The scenes in the order the table shows them (state.scene_sort), ties in dataset order;
// scenes without a score yet go last whatever the direction.
std::vector<int> scene_order(const ViewState& state, const StudioData& data, const UiMemo& memo) {
  std::vector<int> order(data.dataset().scenes.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = int(i);
  const SceneSort key = state.scene_sort;
  const bool by_score = key == SceneSort::MIoU || key == SceneSort::IoU;
  if (key == SceneSort::Order || (by_score && memo.scores.empty())) {
    if (state.sort_descending) std::reverse(order.begin(), order.end());
    return order;
  }
  const auto& scenes = data.dataset().scenes;
  const std::vector<std::optional<StepScores>> none;
  const auto& sc = memo.scores.empty() ? none : memo.scores[0].scenes;
  auto score = [&](int i) -> std::optional<double> {
    if (size_t(i) >= sc.size() || !sc[size_t(i)]) return std::nullopt;
    return key == SceneSort::MIoU ? sc[size_t(i)]->miou : sc[size_t(i)]->iou;
  };
  // -1, 0, 1 as a is before, with or after b in ascending order.
  auto compare = [&](int a, int b) -> int {
    switch (key) {
      case SceneSort::Name:
        return scenes[size_t(a)].name.compare(scenes[size_t(b)].name);
      case SceneSort::Split:
        return data.split_of(a).compare(data.split_of(b));
      case SceneSort::Frames:
        return int(scenes[size_t(a)].frames.size()) - int(scenes[size_t(b)].frames.size());
      default: {
        const double x = *score(a), y = *score(b);
        return x < y ? -1 : x > y ? 1 : 0;
      }
    }
  };
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    if (by_score) {
      const bool ha = score(a).has_value(), hb = score(b).has_value();
      if (ha != hb) return ha;
      if (!ha) return false;
    }
    const int c = compare(a, b);
    return state.sort_descending ? c > 0 : c < 0;
  });
  return order;
}

// Step: the dataset browser: a table of the scenes (name, split, length and the first forecast's
// mIoU and IoU at the horizon over the scene), sorted by the column header last clicked (again:
// the other way round); click a row to open that scene.
void draw_browser(ViewState& state, StudioData& data, UiMemo& memo, UiOutput& out, float s) {
  const Dataset& ds = data.dataset();
  ImGui::TextDisabled("%s", data.single_file() ? "single frame" : "dataset");
  ImGui::TextWrapped("%s", data.source().c_str());
  const bool scored = !memo.scores.empty();
  if (scored) {
    const ScoreView& v = memo.scores[0];
    if (v.done < v.total)
      ImGui::TextDisabled("scores: %s at +%.1f s, scoring %d/%d", data.forecasts()[0].label.c_str(),
                          state.horizon * 0.5, v.done, v.total);
    else
      ImGui::TextDisabled("scores: %s at +%.1f s over each scene",
                          data.forecasts()[0].label.c_str(), state.horizon * 0.5);
  }
  const ImGuiTableFlags flags = ImGuiTableFlags_ScrollY | ImGuiTableFlags_RowBg |
                                ImGuiTableFlags_BordersInnerV | ImGuiTableFlags_SizingStretchProp;
  if (!ImGui::BeginTable("##scenes", scored ? 5 : 3, flags, ImVec2(-1, 130 * s))) return;
  ImGui::TableSetupScrollFreeze(0, 1);
  ImGui::TableSetupColumn("scene", ImGuiTableColumnFlags_WidthStretch, 3.0f);
  ImGui::TableSetupColumn("split", ImGuiTableColumnFlags_WidthStretch, 1.2f);
  ImGui::TableSetupColumn("frames", ImGuiTableColumnFlags_WidthStretch, 1.2f);
  if (scored) {
    ImGui::TableSetupColumn("mIoU", ImGuiTableColumnFlags_WidthStretch, 1.2f);
    ImGui::TableSetupColumn("IoU", ImGuiTableColumnFlags_WidthStretch, 1.2f);
  }
  // The header: each column a button that sorts by it.
  struct Column {
    const char* title;
    SceneSort key;
    const char* widget;
  };
  static const Column columns[] = {{"scene", SceneSort::Name, "sort_scene"},
                                   {"split", SceneSort::Split, "sort_split"},
                                   {"frames", SceneSort::Frames, "sort_frames"},
                                   {"mIoU", SceneSort::MIoU, "sort_miou"},
                                   {"IoU", SceneSort::IoU, "sort_iou"}};
  ImGui::TableNextRow(ImGuiTableRowFlags_Headers);
  for (int c = 0; c < (scored ? 5 : 3); ++c) {
    ImGui::TableSetColumnIndex(c);
    const Column& col = columns[c];
    const bool current = state.scene_sort == col.key;
    const std::string label = std::string(col.title) +
                              (current ? (state.sort_descending ? " v" : " ^") : "") + "##" +
                              col.widget;
    if (ImGui::Selectable(label.c_str(), current)) {
      if (current) {
        state.sort_descending = !state.sort_descending;
      } else {
        state.scene_sort = col.key;
        state.sort_descending = false;  // mIoU, IoU: worst first
      }
    }
    remember(out, col.widget);
  }
  int row = 0;
  for (int i : scene_order(state, data, memo)) {
    const Scene& sc = ds.scenes[size_t(i)];
    ImGui::TableNextRow();
    ImGui::TableSetColumnIndex(0);
    const std::string label = sc.name + "##scene" + std::to_string(i);
    if (ImGui::Selectable(label.c_str(), i == state.scene, ImGuiSelectableFlags_SpanAllColumns) &&
        i != state.scene)
      select_scene(state, data, i);
    remember(out, ("scene_" + std::to_string(i)).c_str());
    remember(out, ("scene_row_" + std::to_string(row++)).c_str());
    ImGui::TableSetColumnIndex(1);
    ImGui::TextUnformatted(data.split_of(i).c_str());
    ImGui::TableSetColumnIndex(2);
    ImGui::Text("%d", int(sc.frames.size()));
    if (!scored) continue;
    const auto& v = memo.scores[0].scenes;
    const bool has = size_t(i) < v.size() && v[size_t(i)];
    ImGui::TableSetColumnIndex(3);
    if (has)
      ImGui::Text("%.1f", 100.0 * v[size_t(i)]->miou);
    else
      ImGui::TextDisabled("-");
    ImGui::TableSetColumnIndex(4);
    if (has)
      ImGui::Text("%.1f", 100.0 * v[size_t(i)]->iou);
    else
      ImGui::TextDisabled("-");
  }
  ImGui::EndTable();
}

// Step: the legend, each class with its colour and a visibility toggle.
void draw_classes(ViewState& state, UiOutput& out) {
  if (ImGui::SmallButton("all")) state.visible.fill(true);
  ImGui::SameLine();
  if (ImGui::SmallButton("none")) state.visible.fill(false);
  // Two columns keep the legend short enough for the metrics below it.
  if (!ImGui::BeginTable("##legend", 2)) return;
  for (int c = 0; c < kNumSemanticClasses; ++c) {
    ImGui::TableNextColumn();
    ImGui::PushID(c);
    ImGui::ColorButton("##swatch", class_colour(c), ImGuiColorEditFlags_NoTooltip,
                       ImVec2(ImGui::GetFrameHeight(), ImGui::GetFrameHeight()));
    ImGui::SameLine();
    bool on = state.visible[size_t(c)];
    if (ImGui::Checkbox(std::string(class_name(c)).c_str(), &on)) state.visible[size_t(c)] = on;
    remember(out, ("class_" + std::string(class_name(c))).c_str());
    ImGui::PopID();
  }
  ImGui::EndTable();
}

// The horizon curves: mIoU and IoU against the step ahead, over this scene and over every scene
// scored (the values in %, "-" where nothing was scored).
void draw_curves(StudioData& data, const UiMemo& memo, UiOutput& out) {
  if (memo.scores.empty()) return;
  ImGui::TextDisabled("by horizon, +0.5 .. +%.1f s (%%)",
                      0.5 * double(memo.scores[0].all_curve.size()));
  for (size_t f = 0; f < memo.scores.size(); ++f) {
    const ScoreView& v = memo.scores[f];
    struct Curve {
      const std::vector<double>* values;
      const char* what;
      const char* widget;
    };
    const Curve curves[] = {{&v.scene_curve, "mIoU, scene", "curve_scene"},
                            {&v.all_curve, "mIoU, all", "curve_all"},
                            {&v.scene_iou_curve, "IoU, scene", "curve_scene_iou"},
                            {&v.all_iou_curve, "IoU, all", "curve_all_iou"}};
    for (size_t k = 0; k < 4; ++k) {
      std::vector<float> values;
      std::string text;
      for (double x : *curves[k].values) {
        values.push_back(std::isnan(x) ? 0.0f : float(100.0 * x));
        char b[16] = "-";
        if (!std::isnan(x)) std::snprintf(b, sizeof b, "%.0f", 100.0 * x);
        text += (text.empty() ? "" : " ") + std::string(b);
      }
      const std::string label = data.forecasts()[f].label + " " + curves[k].what;
      ImGui::PushID(int(f * 4 + k));
      ImGui::PlotLines(
          "##curve", values.data(), int(values.size()), 0, text.c_str(), 0.0f, 100.0f,
          ImVec2(ImGui::GetContentRegionAvail().x * 0.55f, ImGui::GetFrameHeight() * 2));
      ImGui::PopID();
      if (f == 0) remember(out, curves[k].widget);
      ImGui::SameLine();
      ImGui::TextUnformatted(label.c_str());
    }
  }
}

// Step: per-class IoU of each forecast at the current frame and horizon, from the same
// accumulator `occ eval` uses.
void draw_metrics(ViewState& state, StudioData& data, UiMemo& memo, UiOutput& out) {
  if (data.forecasts().empty()) {
    ImGui::TextDisabled("no forecasts (open with -f FORECAST_DIR)");
    return;
  }
  auto truth = data.truth(state.scene, state.frame);
  int conv = state.convention == MetricConvention::Occ3D ? 1 : 0;
  if (ImGui::RadioButton("OccWorld", conv == 0)) conv = 0;
  ImGui::SameLine();
  if (truth->has_camera_mask()) {
    if (ImGui::RadioButton("Occ3D (camera mask)", conv == 1)) conv = 1;
  } else {
    conv = 0;
    ImGui::TextDisabled("(no camera mask)");
  }
  state.convention = conv == 1 ? MetricConvention::Occ3D : MetricConvention::OccWorld;

  const auto key = std::make_tuple(state.scene, state.frame, state.horizon, conv);
  if (memo.metrics_key != key) {
    memo.metrics_key = key;
    memo.metrics.assign(data.forecasts().size(), std::nullopt);
    for (size_t f = 0; f < data.forecasts().size(); ++f) {
      auto pred = data.forecast(int(f), state.scene, state.frame, state.horizon);
      if (!pred) continue;
      OccupancyMetrics m(1, state.convention);
      m.add(0, *pred, *truth, data.dataset().scenes[size_t(state.scene)].name);
      memo.metrics[f] = m.scores(0);
    }
  }
  // The horizon curves first (the scene at a glance), then this frame's per-class IoU.
  draw_curves(data, memo, out);
  ImGui::Text("frame %d, +%.1f s ahead", state.frame, state.horizon * 0.5);
  const int columns = 1 + int(data.forecasts().size());
  if (!ImGui::BeginTable("##iou", columns, ImGuiTableFlags_RowBg | ImGuiTableFlags_SizingFixedFit))
    return;
  ImGui::TableSetupColumn("class");
  for (const ForecastSource& f : data.forecasts()) ImGui::TableSetupColumn(f.label.c_str());
  ImGui::TableHeadersRow();
  auto row = [&](const char* name, auto value_of) {
    ImGui::TableNextRow();
    ImGui::TableNextColumn();
    ImGui::TextUnformatted(name);
    for (size_t f = 0; f < memo.metrics.size(); ++f) {
      ImGui::TableNextColumn();
      if (!memo.metrics[f]) {
        ImGui::TextDisabled("-");
        continue;
      }
      const double v = value_of(*memo.metrics[f]);
      if (std::isnan(v)) {
        ImGui::TextDisabled("n/a");
      } else {
        ImGui::Text("%.1f", 100.0 * v);
      }
    }
  };
  row("mIoU", [](const StepScores& sc) { return sc.miou; });
  row("IoU", [](const StepScores& sc) { return sc.iou; });
  for (int c = 0; c < kNumSemanticClasses; ++c)
    row(std::string(class_name(c)).c_str(),
        [c](const StepScores& sc) { return sc.class_iou[size_t(c)]; });
  ImGui::EndTable();
}

// Step: play/pause, the frame scrubber, the horizon, speed, camera presets and exports.
void draw_timeline(ViewState& state, StudioData& data, UiMemo& memo, UiOutput& out, float s) {
  const int n = frame_count(state, data);
  if (ImGui::Button(state.playing ? "Pause" : "Play", ImVec2(70 * s, 0))) {
    state.playing = !state.playing;
    state.playback_clock = 0;
  }
  remember(out, "play");
  ImGui::SameLine();
  int frame = state.frame;
  ImGui::SetNextItemWidth(std::max(120 * s, ImGui::GetContentRegionAvail().x - 260 * s));
  if (ImGui::SliderInt("##frame", &frame, 0, std::max(n - 1, 0), "frame %d")) {
    set_frame(state, data, frame);
    state.playing = false;
  }
  remember(out, "timeline");
  ImGui::SameLine();
  const Scene& sc = data.dataset().scenes[size_t(state.scene)];
  ImGui::Text("%d / %d  t = %.1f s", state.frame, n - 1,
              state.frame < int(sc.frames.size()) ? sc.frames[size_t(state.frame)].timestamp : 0.0);

  if (data.horizon() > 0) {
    int h = state.horizon;
    ImGui::SetNextItemWidth(200 * s);
    if (ImGui::SliderInt("##horizon", &h, 1, data.horizon(), "horizon +%d")) {
      state.horizon = std::clamp(h, 1, data.horizon());
    }
    remember(out, "horizon");
    ImGui::SameLine();
    ImGui::Text("(+%.1f s)", state.horizon * 0.5);
    ImGui::SameLine();
    ImGui::Checkbox("diff", &state.show_diff);
    ImGui::SameLine();
    bool errors_only = state.diff_mode == DiffMode::ErrorsOnly;
    if (ImGui::Checkbox("errors only", &errors_only))
      state.diff_mode = errors_only ? DiffMode::ErrorsOnly : DiffMode::All;
    ImGui::SameLine();
  }
  ImGui::SetNextItemWidth(70 * s);
  const char* speeds[] = {"x1", "x2", "x4"};
  int speed_index = state.speed >= 4 ? 2 : state.speed >= 2 ? 1 : 0;
  if (ImGui::Combo("speed", &speed_index, speeds, 3)) state.speed = float(1 << speed_index);
  ImGui::SameLine();
  ImGui::Checkbox("shadows", &state.shadows);
  ImGui::SameLine();
  ImGui::Checkbox("path", &state.trajectory);

  ImGui::TextUnformatted("camera");
  for (const std::string& name : camera_preset_names()) {
    ImGui::SameLine();
    const bool current = !state.camera.moved() && state.camera.preset() == name;
    if (current)
      ImGui::PushStyleColor(ImGuiCol_Button, ImGui::GetStyleColorVec4(ImGuiCol_ButtonActive));
    if (ImGui::Button(name.c_str())) apply_preset(state, data, memo, name);
    if (current) ImGui::PopStyleColor();
    remember(out, ("preset_" + name).c_str());
  }

  // Exports: each runs in the background (studio/exports.h) and downloads when done.
  ImGui::TextUnformatted("export");
  static const std::pair<ExportKind, const char*> kinds[] = {
      {ExportKind::Png, "export_png"},
      {ExportKind::FigurePdf, "export_figure_pdf"},
      {ExportKind::FigureSvg, "export_figure_svg"},
      {ExportKind::Video, "export_mp4"},
      {ExportKind::Gltf, "export_gltf"}};
  for (const auto& [kind, name] : kinds) {
    ImGui::SameLine();
    const std::string why = export_unavailable(kind, state, data);
    if (!why.empty()) ImGui::BeginDisabled();
    if (ImGui::Button(export_label(kind))) out.requests.exports.push_back(kind);
    if (!why.empty()) {
      ImGui::EndDisabled();
      if (ImGui::IsItemHovered(ImGuiHoveredFlags_AllowWhenDisabled))
        ImGui::SetTooltip("%s", why.c_str());
    }
    remember(out, name);
  }
  ImGui::SameLine();
  if (ImGui::Button("Screenshot")) out.requests.export_screen = true;
  remember(out, "export_screen");
  for (const UiMemo::ExportLine& e : memo.exports) {
    ImGui::SameLine();
    ImGui::ProgressBar(float(e.progress), ImVec2(110 * s, 0), e.name.c_str());
    remember(out, "export_progress");
  }
  if (!memo.export_message.empty()) {
    ImGui::SameLine();
    ImGui::TextDisabled("%s", memo.export_message.c_str());
  }
}

// Keyboard shortcuts when no text field has focus: space plays, arrows step frame / horizon.
void handle_shortcuts(ViewState& state, StudioData& data) {
  const ImGuiIO& io = ImGui::GetIO();
  if (io.WantTextInput) return;
  if (ImGui::IsKeyPressed(ImGui::GetKeyIndex(ImGuiKey_Space), false)) {
    state.playing = !state.playing;
    state.playback_clock = 0;
  }
  if (ImGui::IsKeyPressed(ImGui::GetKeyIndex(ImGuiKey_RightArrow)))
    set_frame(state, data, state.frame + 1);
  if (ImGui::IsKeyPressed(ImGui::GetKeyIndex(ImGuiKey_LeftArrow)))
    set_frame(state, data, state.frame - 1);
  if (data.horizon() > 0) {
    if (ImGui::IsKeyPressed(ImGui::GetKeyIndex(ImGuiKey_UpArrow)))
      state.horizon = std::min(state.horizon + 1, data.horizon());
    if (ImGui::IsKeyPressed(ImGui::GetKeyIndex(ImGuiKey_DownArrow)))
      state.horizon = std::max(state.horizon - 1, 1);
  }
}

std::optional<HoverReadout> probe(int panel, const Eigen::Vector3f& p, ViewState& state,
                                  StudioData& data) {
  const GridSpec spec = GridSpec::occ3d();
  const auto voxel = spec.locate(p);
  if (!voxel) return std::nullopt;
  HoverReadout h;
  h.panel = panel;
  h.voxel = *voxel;
  h.position = spec.voxel_center(voxel->x(), voxel->y(), voxel->z());
  auto truth = data.truth(state.scene, state.frame);
  if (truth->spec == spec) h.truth_class = truth->at(voxel->x(), voxel->y(), voxel->z());
  for (size_t f = 0; f < data.forecasts().size(); ++f) {
    auto g = data.forecast(int(f), state.scene, state.frame, state.horizon);
    h.forecast_classes.push_back(g && g->spec == spec ? g->at(voxel->x(), voxel->y(), voxel->z())
                                                      : -1);
  }
  return h;
}

// Step: the viewports, side by side, one camera for all; drag orbits (left) or pans (right,
// middle), the wheel zooms, hovering reads out the voxel under the mouse.
void draw_viewports(ViewState& state, StudioData& data, ViewportSource& source, UiMemo& memo,
                    UiOutput& out, ImVec2 pos, ImVec2 size, float s) {
  ImGui::SetNextWindowPos(pos);
  ImGui::SetNextWindowSize(size);
  ImGui::PushStyleVar(ImGuiStyleVar_WindowPadding, ImVec2(4 * s, 4 * s));
  ImGui::Begin("Viewports", nullptr,
               kFixedWindow | ImGuiWindowFlags_NoTitleBar | ImGuiWindowFlags_NoScrollbar |
                   ImGuiWindowFlags_NoScrollWithMouse | ImGuiWindowFlags_NoBringToFrontOnFocus);
  ImGui::PopStyleVar();
  const std::vector<PanelSpec> panels = panels_for(state, data);
  const float gap = 4 * s;
  const ImVec2 avail = ImGui::GetContentRegionAvail();
  const float title_h = ImGui::GetTextLineHeightWithSpacing();
  const float w = std::max(8.0f, (avail.x - gap * float(panels.size() - 1)) / float(panels.size()));
  const float h = std::max(8.0f, avail.y - title_h);
  const ImVec2 origin = ImGui::GetCursorScreenPos();
  ImGuiIO& io = ImGui::GetIO();
  for (size_t i = 0; i < panels.size(); ++i) {
    const PanelSpec& panel = panels[i];
    const ImVec2 top(origin.x + float(i) * (w + gap), origin.y);
    ImGui::SetCursorScreenPos(top);
    ImGui::TextUnformatted(panel.title.c_str());
    const ImVec2 image_pos(top.x, top.y + title_h);
    const int iw = int(w), ih = int(h);
    ImGui::SetCursorScreenPos(image_pos);
    ImGui::PushID(int(i));
    ImGui::InvisibleButton("##view", ImVec2(float(iw), float(ih)),
                           ImGuiButtonFlags_MouseButtonLeft | ImGuiButtonFlags_MouseButtonRight |
                               ImGuiButtonFlags_MouseButtonMiddle);
    remember(out, ("viewport_" + std::to_string(i)).c_str());
    const bool hovered = ImGui::IsItemHovered(), active = ImGui::IsItemActive();
    ImGui::PopID();
    void* tex = source.texture(int(i), iw, ih);
    ImGui::GetWindowDrawList()->AddImage(tex, image_pos,
                                         ImVec2(image_pos.x + float(iw), image_pos.y + float(ih)));
    out.viewports.push_back(ViewportRect{panel, image_pos.x, image_pos.y, float(iw), float(ih)});

    const bool no_forecast =
        panel.kind != PanelKind::Truth &&
        !data.forecast(panel.forecaster, state.scene, state.frame, state.horizon);
    if (no_forecast) {
      const char* msg = "no forecast for this frame at this horizon";
      const ImVec2 ts = ImGui::CalcTextSize(msg);
      ImGui::GetWindowDrawList()->AddText(
          ImVec2(image_pos.x + (float(iw) - ts.x) * 0.5f, image_pos.y + float(ih) * 0.5f),
          IM_COL32(255, 255, 255, 230), msg);
    }

    if (active && (io.MouseDelta.x != 0 || io.MouseDelta.y != 0)) {
      if (ImGui::IsMouseDown(ImGuiMouseButton_Left)) {
        state.camera.orbit(io.MouseDelta.x, io.MouseDelta.y);
      } else {
        state.camera.pan(io.MouseDelta.x, io.MouseDelta.y, ih);
      }
    }
    if (hovered && io.MouseWheel != 0) state.camera.zoom(io.MouseWheel);
    if (hovered && !active) {
      if (auto p = source.surface_point(int(i), io.MousePos.x - image_pos.x,
                                        io.MousePos.y - image_pos.y))
        out.hover = probe(int(i), *p, state, data);
      if (out.hover) {
        const HoverReadout& hr = *out.hover;
        ImGui::BeginTooltip();
        ImGui::Text("voxel (%d, %d, %d)  x %.1f  y %.1f  z %.1f m", hr.voxel.x(), hr.voxel.y(),
                    hr.voxel.z(), hr.position.x(), hr.position.y(), hr.position.z());
        ImGui::Text("truth: %s", class_label(hr.truth_class).c_str());
        for (size_t f = 0; f < hr.forecast_classes.size(); ++f)
          ImGui::Text("%s: %s", data.forecasts()[f].label.c_str(),
                      class_label(hr.forecast_classes[f]).c_str());
        ImGui::EndTooltip();
      }
    }
  }
  (void)memo;
  ImGui::End();
}

// The Ask window: a question about the frame on screen for the world model (`occ ask` in a child
// process, studio/ask.h); the answers below it, newest first, each with its question and frame.
void draw_ask(const ViewState& state, StudioData& data, UiMemo& memo, UiOutput& out, ImVec2 pos,
              float s) {
  UiMemo::AskMemo& a = memo.ask;
  ImGui::SetNextWindowPos(pos, ImGuiCond_FirstUseEver);
  ImGui::SetNextWindowSize(ImVec2(380 * s, 220 * s), ImGuiCond_FirstUseEver);
  if (!ImGui::Begin("Ask", nullptr, ImGuiWindowFlags_NoSavedSettings)) {
    remember(out, "ask_window");
    ImGui::End();
    return;
  }
  remember(out, "ask_window");
  const Scene& sc = data.dataset().scenes[size_t(state.scene)];
  const std::string where = sc.name + ", frame " + std::to_string(state.frame);
  if (!a.world_model) {
    ImGui::TextWrapped(
        "No world model: start the studio with --world-model RUN_OR_WEIGHTS (a "
        "stage-3 run of occ train world-model) to ask it about this frame.");
  } else if (data.single_file()) {
    ImGui::TextWrapped(
        "A single labels.npz has no scene tokens: open a dataset to ask the world "
        "model about its frames.");
  } else {
    ImGui::TextDisabled("about %s", where.c_str());
    constexpr size_t kMaxQuestion = 256;
    char buf[kMaxQuestion + 1] = {};
    a.input.copy(buf, kMaxQuestion);
    ImGui::SetNextItemWidth(std::max(60 * s, ImGui::GetContentRegionAvail().x - 70 * s));
    bool send = false;
    if (ImGui::InputText("##question", buf, sizeof buf, ImGuiInputTextFlags_EnterReturnsTrue))
      send = true;
    a.input = buf;
    remember(out, "ask_input");
    ImGui::SameLine();
    if (a.busy) ImGui::BeginDisabled();
    if (ImGui::Button("Ask")) send = true;
    if (a.busy) ImGui::EndDisabled();
    remember(out, "ask_button");
    std::string question = a.input;
    const size_t b = question.find_first_not_of(" \t"), e = question.find_last_not_of(" \t");
    question = b == std::string::npos ? "" : question.substr(b, e - b + 1);
    if (send && !a.busy) {
      if (question.empty()) {
        a.message = "type a question first";
      } else {
        UiRequests::Ask r;
        r.sample = data.dataset().root + ":" + sc.name + ":" + std::to_string(state.frame);
        r.question = question;
        r.arguments = ask_arguments(*a.world_model, r.sample, question);
        out.requests.ask = std::move(r);
        a.history.push_back({where, question, "", ""});
        a.busy = true;
        a.message.clear();
      }
    }
    if (a.busy) {
      // A spinner of dots that moves with time (the session redraws while a question runs).
      const int dots = 1 + int(ImGui::GetTime() * 3) % 3;
      ImGui::TextDisabled("the world model is thinking%s", std::string(size_t(dots), '.').c_str());
      remember(out, "ask_busy");
    }
    if (!a.message.empty()) ImGui::TextDisabled("%s", a.message.c_str());
  }
  for (size_t i = a.history.size(); i-- > 0;) {
    const UiMemo::AskMemo::Entry& h = a.history[i];
    ImGui::Separator();
    ImGui::TextDisabled("%s", h.where.c_str());
    ImGui::TextWrapped("Q: %s", h.question.c_str());
    if (!h.error.empty()) {
      ImGui::PushStyleColor(ImGuiCol_Text, ImVec4(1.0f, 0.45f, 0.4f, 1.0f));
      ImGui::TextWrapped("%s", h.error.c_str());
      ImGui::PopStyleColor();
      if (i + 1 == a.history.size()) remember(out, "ask_error");
    } else if (!h.answer.empty()) {
      ImGui::TextWrapped("A: %s", h.answer.c_str());
      if (i + 1 == a.history.size()) remember(out, "ask_answer");
    }
  }
  ImGui::End();
}

}  // namespace

float ego_height(const ViewState& state, StudioData& data, UiMemo& memo) {
  const auto key = std::make_tuple(state.scene, state.frame);
  if (memo.ego_key != key) {
    memo.ego_key = key;
    memo.ego_height = estimate_ego_ground(*data.truth(state.scene, state.frame));
  }
  return memo.ego_height;
}

UiOutput draw_ui(ViewState& state, StudioData& data, ViewportSource& viewports, UiMemo& memo,
                 float s) {
  UiOutput out;
  const ImVec2 display = ImGui::GetIO().DisplaySize;
  const float side = std::min(360 * s, display.x * 0.35f);
  const float timeline_h = std::min(data.horizon() > 0 ? 128 * s : 104 * s, display.y * 0.4f);

  handle_shortcuts(state, data);
  update_scores(state, data, memo);

  ImGui::SetNextWindowPos(ImVec2(0, 0));
  ImGui::SetNextWindowSize(ImVec2(side, display.y));
  ImGui::Begin("OccLLaMA studio", nullptr, kFixedWindow);
  if (ImGui::CollapsingHeader("Scenes", ImGuiTreeNodeFlags_DefaultOpen))
    draw_browser(state, data, memo, out, s);
  if (ImGui::CollapsingHeader("Classes", ImGuiTreeNodeFlags_DefaultOpen)) draw_classes(state, out);
  if (ImGui::CollapsingHeader("Metrics", ImGuiTreeNodeFlags_DefaultOpen))
    draw_metrics(state, data, memo, out);
  ImGui::End();

  ImGui::SetNextWindowPos(ImVec2(side, display.y - timeline_h));
  ImGui::SetNextWindowSize(ImVec2(display.x - side, timeline_h));
  ImGui::Begin("Timeline", nullptr, kFixedWindow | ImGuiWindowFlags_NoTitleBar);
  draw_timeline(state, data, memo, out, s);
  ImGui::End();

  draw_viewports(state, data, viewports, memo, out, ImVec2(side, 0),
                 ImVec2(display.x - side, display.y - timeline_h), s);
  // Drawn after the viewports so it floats over them (top right).
  draw_ask(state, data, memo, out, ImVec2(display.x - 390 * s, 8 * s), s);
  return out;
}

}  // namespace occ::studio
