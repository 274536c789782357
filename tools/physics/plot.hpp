#pragma once
// The comparison figures of tools/physics, drawn by the project's one plotter (snake3::plot,
// firmware/plot): panels stacked vertically, each series with its own x.
#include <span>
#include <string>
#include <vector>

namespace snake3::tools {

// An entry of the plotter's palette (Okabe-Ito).
struct Colour {
  int index = 0;
};
[[nodiscard]] inline Colour colour(int i) {
  return Colour{i};
}

struct Series {
  std::string label;
  std::vector<double> x, y;
  Colour colour{0};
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

}  // namespace snake3::tools
