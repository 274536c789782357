#pragma once
// Line plots to PNG through cairo, for the comparisons of tools/physics (one figure = panels
// stacked vertically, each with its axes, ticks, labels and a legend).
#include <array>
#include <span>
#include <string>
#include <vector>

namespace snake3::tools {

struct Series {
  std::string label;
  std::vector<double> x, y;
  std::array<double, 3> rgb{0.1, 0.3, 0.8};
  bool dashed = false;
};

struct Panel {
  std::string title, xlabel, ylabel;
  std::vector<Series> series;
};

// Writes the figure; returns "" on success or what went wrong.
[[nodiscard]] std::string write_png(const std::string& path, const std::string& title,
                                    std::span<const Panel> panels, int width_px = 1000,
                                    int panel_height_px = 330);

// A palette of distinguishable colours.
[[nodiscard]] std::array<double, 3> colour(int i);

}  // namespace snake3::tools
