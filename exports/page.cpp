#include "exports/page.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <string>

#include "exports/png.h"
#include "scenes/error.h"

namespace occ {

PageFormat page_format_for_path(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return char(std::tolower(c)); });
  if (ext == ".svg") return PageFormat::Svg;
  if (ext == ".pdf") return PageFormat::Pdf;
  if (ext == ".png") return PageFormat::Png;
  throw Error(path.string(), "unknown figure format '" + ext + "' (use .svg, .pdf or .png)");
}

std::string_view page_format_name(PageFormat format) {
  switch (format) {
    case PageFormat::Svg:
      return "svg";
    case PageFormat::Pdf:
      return "pdf";
    case PageFormat::Png:
      return "png";
  }
  return "?";
}

int page_pixels(double points, double dpi) {
  return int(std::ceil(points * dpi / 72.0 - 1e-6));
}

void write_page(const std::filesystem::path& path, double width_pt, double height_pt,
                Color background, double dpi, const std::function<void(Canvas&)>& draw) {
  PageFormat format = page_format_for_path(path);
  if (!(width_pt > 0 && height_pt > 0 && std::isfinite(width_pt) && std::isfinite(height_pt)))
    throw Error(path.string(), "invalid page size");
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec))
    throw Error(path.string(), "is a folder, expected a file name");
  if (format == PageFormat::Png) {
    if (!(dpi >= 10 && dpi <= 2400)) throw Error(path.string(), "dpi must be in 10..2400");
    int w = page_pixels(width_pt, dpi), h = page_pixels(height_pt, dpi);
    if (int64_t(w) * h > int64_t(400) * 1000 * 1000)
      throw Error(path.string(), "image of " + std::to_string(w) + " x " + std::to_string(h) +
                                     " pixels is too large; lower the dpi");
    Canvas canvas = Canvas::raster(w, h, background, dpi / 72.0);
    draw(canvas);
    PngWriteOptions options;
    options.compression_level = 6;  // figures are written once and shared: favour size
    options.filter = true;
    write_png(path, canvas.to_image(), options);
    return;
  }
  Canvas canvas = format == PageFormat::Pdf ? Canvas::pdf(path, width_pt, height_pt)
                                            : Canvas::svg(path, width_pt, height_pt);
  canvas.fill_rect({0, 0, width_pt, height_pt}, background);
  draw(canvas);
  canvas.finish();
}

}  // namespace occ
