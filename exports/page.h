// One drawing, three files: a page laid out in points is written as vector SVG or PDF (text and
// shapes stay vector) or as a PNG rendered at a chosen DPI, picked by the file's extension. The
// plots and the paper figures share it, so their layouts match across formats exactly.
#pragma once

#include <filesystem>
#include <functional>
#include <string_view>

#include "exports/canvas.h"

namespace occ {

enum class PageFormat { Svg, Pdf, Png };

// From the extension (.svg, .pdf, .png, any case); throws occ::Error naming the path otherwise.
PageFormat page_format_for_path(const std::filesystem::path& path);
std::string_view page_format_name(PageFormat format);

// Pixel size of a page of width_pt x height_pt points at dpi (rounded up).
int page_pixels(double points, double dpi);

// Creates the canvas for `path` (page width x height in points; PNG at dpi), fills it with
// `background`, lets `draw` draw on it and writes the file atomically. Throws occ::Error naming
// the path; a failure inside `draw` leaves no file behind.
void write_page(const std::filesystem::path& path, double width_pt, double height_pt,
                Color background, double dpi, const std::function<void(Canvas&)>& draw);

}  // namespace occ
