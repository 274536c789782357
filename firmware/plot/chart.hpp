#pragma once
// Small PNG charts drawn with cairo, for people: `snake3 plan --plot FILE.png`.
//
// A Figure is a title and a column of panels sharing the page width. A LinePanel plots series
// over a common x, with dashed reference lines (limits) and a legend outside the plot area so it
// never hides data; a HeatPanel shows many rows over x as colours (e.g. every joint's angle over
// time: a travelling wave reads as diagonal stripes), with a colour bar. Axes get 1-2-5 ticks,
// grid lines and units in their labels. Colours are the Okabe-Ito palette (distinguishable with
// the common colour-vision deficiencies); after its 7 colours, series repeat them dashed.
#include <string>
#include <variant>
#include <vector>

#include "snake3/core/result.hpp"

namespace snake3::plot {

struct Series {
  enum class Style { kLine, kMarkers };
  std::string label;
  std::vector<double> y;  // one value per x of the panel (or of `x` below)
  // Empty: the panel's x. Otherwise this series' own x, one per y (a scatter of candidates).
  std::vector<double> x{};
  Style style = Style::kLine;  // kMarkers: a filled dot at each point, no line
  double marker_px = 3.0;      // dot radius
  int colour = -1;             // index into the palette (-1: by the series' position)
  bool dashed = false;         // dashed (series past the palette's colours always are)
};

struct RefLine {
  double y = 0;
  std::string label;  // shown at the right end of the line, e.g. "+1.50 N·m limit"
};

struct LinePanel {
  std::string title;
  std::string x_label;  // with the unit: "time t (s)"
  std::string y_label;  // "torque τ (N·m)"
  std::vector<double> x;
  std::vector<Series> series;
  std::vector<RefLine> ref_lines;
};

struct HeatPanel {
  std::string title;
  std::string x_label;
  std::string y_label;      // "joint (ours)"
  std::string value_label;  // colour bar label with its unit: "φ (deg)"
  std::vector<double> x;
  std::vector<std::vector<double>> rows;  // rows[r][k]: row r at x[k]; row 0 drawn at the top
  std::vector<std::string> row_labels;    // one per row ("1", "2", ...)
};

using Panel = std::variant<LinePanel, HeatPanel>;

struct Figure {
  std::string title;
  std::string subtitle;  // a second, smaller line under the title (parameters, numbering)
  std::vector<Panel> panels;
  int width_px = 1400;
  int panel_height_px = 400;
};

// 1-2-5 ticks covering [lo, hi] (about `target` of them); the first and last enclose the range.
[[nodiscard]] std::vector<double> nice_ticks(double lo, double hi, int target = 6);

// Renders `figure` and writes it as PNG. The error names the file and cairo's reason.
[[nodiscard]] Result<void, std::string> write_png(const Figure& figure, const std::string& path);

}  // namespace snake3::plot
