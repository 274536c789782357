#include "plot.hpp"

#include "plot/chart.hpp"

namespace snake3::tools {

std::string write_png(const std::string& path, const std::string& title,
                      std::span<const Panel> panels, int width_px, int panel_height_px) {
  plot::Figure f;
  f.title = title;
  f.width_px = width_px;
  f.panel_height_px = panel_height_px;
  for (const Panel& p : panels) {
    plot::LinePanel lp;
    lp.title = p.title;
    lp.x_label = p.xlabel;
    lp.y_label = p.ylabel;
    for (const Series& s : p.series) {
      plot::Series ps{s.label, s.y, s.x};
      ps.colour = s.colour.index;
      ps.dashed = s.dashed;
      lp.series.push_back(std::move(ps));
    }
    f.panels.emplace_back(std::move(lp));
  }
  auto r = plot::write_png(f, path);
  return r ? std::string() : r.error();
}

}  // namespace snake3::tools
