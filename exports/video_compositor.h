// Lays out and draws one video frame around rendered panels: a header (scene, frame, the time
// stamp with history/now/future marked, a timeline), titled panels with metric captions, and a
// footer with the class and trajectory legend. Panels are copied in unscaled, so the caller
// renders each one at exactly panel(i)'s size; the overlays are drawn with the Cairo canvas.
#pragma once

#include <string>
#include <vector>

#include "exports/canvas.h"
#include "exports/video_writer.h"
#include "scenes/image.h"

namespace occ {

enum class VideoPhase { None, History, Now, Future };

struct PanelOverlay {
  std::string title;        // top band, e.g. "Ground truth", "warp"
  std::string caption;      // bottom left, e.g. "mIoU 31.2   IoU 52.8"
  std::string note;         // bottom right, e.g. "made at t = 4.0 s"
  std::string placeholder;  // shown centred when the panel has no image ("no forecast yet")
};

struct FrameOverlay {
  std::string heading;                  // header left, bold: the scene name
  std::string subheading;               // header left, below: "frame 12 / 40"
  std::string time_label;               // header centre: "t = +1.0 s"
  VideoPhase phase = VideoPhase::None;  // pill beside the time: HISTORY / NOW / FUTURE
  std::string right_text;               // header right; '\n' splits it into two lines
  // A timeline along the header's bottom edge: timeline_steps cells, the first timeline_history
  // of them history (incl. now), cell timeline_current highlighted. 0 steps = no timeline.
  int timeline_steps = 0, timeline_history = 0, timeline_current = -1;
};

enum class PanelArrangement { Row, Grid };

struct PanelRect {
  int x = 0, y = 0, w = 0, h = 0;
};

class VideoCompositor {
 public:
  // legend: the class (and diff) swatches plus trajectory line items, fixed for the whole video
  // so the legend never jumps; it sizes the footer. Row puts the panels side by side; Grid uses
  // ceil(sqrt(n)) columns. Throws occ::Error when the panels would be smaller than 16 pixels.
  VideoCompositor(int width, int height, int panel_count, PanelArrangement arrangement,
                  std::vector<LegendItem> legend);

  int width() const { return width_; }
  int height() const { return height_; }
  int panel_count() const { return int(panels_.size()); }
  const PanelRect& panel(int i) const { return panels_.at(size_t(i)); }

  // Draws a frame into out (resized to width x height; no allocation when it already is).
  // images[i] is panel i's render at exactly panel(i)'s size, or nullptr for a placeholder.
  void compose(const std::vector<const ImageRGBA*>& images,
               const std::vector<PanelOverlay>& overlays, const FrameOverlay& frame,
               ImageRGBA& out);
  // The same frame left in the compositor's canvas, for VideoWriter::add_frame: no conversion
  // to RGBA. Valid until the next compose.
  FrameBgra compose(const std::vector<const ImageRGBA*>& images,
                    const std::vector<PanelOverlay>& overlays, const FrameOverlay& frame);

 private:
  void draw_header(const FrameOverlay& frame);
  void draw_panel_overlay(const PanelRect& r, const PanelOverlay& o, bool has_image);
  // text shortened with an ellipsis to fit max_w (empty when not even that fits).
  std::string elide(const std::string& text, const TextStyle& style, double max_w) const;

  int width_, height_;
  double s_;  // UI scale: 1 at 1080 lines
  int header_h_ = 0, footer_h_ = 0;
  std::vector<PanelRect> panels_;
  std::vector<LegendItem> legend_;
  LegendStyle legend_style_;
  Canvas canvas_;
};

}  // namespace occ
