#include "plot.hpp"

#include <cairo.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

namespace snake3::tools {
namespace {

// A "nice" tick step (1, 2 or 5 times a power of ten) giving about `target` ticks over span.
double nice_step(double span, int target) {
  const double raw = span / target;
  const double p = std::pow(10.0, std::floor(std::log10(raw)));
  const double f = raw / p;
  return (f < 1.5 ? 1.0 : f < 3.5 ? 2.0 : f < 7.5 ? 5.0 : 10.0) * p;
}

std::string tick_label(double v, double step) {
  char buf[32];
  const int decimals = step >= 1.0 ? 0 : static_cast<int>(std::ceil(-std::log10(step) - 1e-9));
  std::snprintf(buf, sizeof buf, "%.*f", decimals, std::fabs(v) < step * 1e-6 ? 0.0 : v);
  return buf;
}

void text(cairo_t* cr, double x, double y, const std::string& s, double size, double align_x,
          double align_y, bool vertical = false) {
  cairo_set_font_size(cr, size);
  cairo_text_extents_t e;
  cairo_text_extents(cr, s.c_str(), &e);
  cairo_save(cr);
  cairo_translate(cr, x, y);
  if (vertical) cairo_rotate(cr, -M_PI / 2.0);
  cairo_move_to(cr, -e.width * align_x - e.x_bearing, e.height * align_y);
  cairo_show_text(cr, s.c_str());
  cairo_restore(cr);
}

void draw_panel(cairo_t* cr, const Panel& p, double x0, double y0, double w, double h) {
  const double left = x0 + 80, right = x0 + w - 20, top = y0 + 34, bottom = y0 + h - 48;
  double xmin = std::numeric_limits<double>::infinity(), xmax = -xmin, ymin = xmin, ymax = -xmin;
  for (const Series& s : p.series) {
    for (std::size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) continue;
      xmin = std::min(xmin, s.x[i]);
      xmax = std::max(xmax, s.x[i]);
      ymin = std::min(ymin, s.y[i]);
      ymax = std::max(ymax, s.y[i]);
    }
  }
  if (!std::isfinite(xmin)) xmin = 0, xmax = 1, ymin = 0, ymax = 1;
  if (xmax - xmin < 1e-12) xmax = xmin + 1;
  if (ymax - ymin < 1e-12) ymin -= 0.5, ymax += 0.5;
  const double ypad = 0.05 * (ymax - ymin);
  ymin -= ypad;
  ymax += ypad;
  const auto px = [&](double v) { return left + (v - xmin) / (xmax - xmin) * (right - left); };
  const auto py = [&](double v) { return bottom - (v - ymin) / (ymax - ymin) * (bottom - top); };

  cairo_set_source_rgb(cr, 0, 0, 0);
  text(cr, (left + right) / 2, y0 + 8, p.title, 15, 0.5, 1.0);
  text(cr, (left + right) / 2, bottom + 40, p.xlabel, 13, 0.5, 0.0);
  text(cr, x0 + 16, (top + bottom) / 2, p.ylabel, 13, 0.5, 1.0, true);

  // Grid and ticks.
  cairo_set_line_width(cr, 1.0);
  const double xs = nice_step(xmax - xmin, 8), ys = nice_step(ymax - ymin, 6);
  for (double v = std::ceil(xmin / xs) * xs; v <= xmax + 1e-9 * xs; v += xs) {
    cairo_set_source_rgb(cr, 0.88, 0.88, 0.88);
    cairo_move_to(cr, px(v), top);
    cairo_line_to(cr, px(v), bottom);
    cairo_stroke(cr);
    cairo_set_source_rgb(cr, 0, 0, 0);
    text(cr, px(v), bottom + 6, tick_label(v, xs), 11, 0.5, 1.0);
  }
  for (double v = std::ceil(ymin / ys) * ys; v <= ymax + 1e-9 * ys; v += ys) {
    cairo_set_source_rgb(cr, 0.88, 0.88, 0.88);
    cairo_move_to(cr, left, py(v));
    cairo_line_to(cr, right, py(v));
    cairo_stroke(cr);
    cairo_set_source_rgb(cr, 0, 0, 0);
    text(cr, left - 6, py(v), tick_label(v, ys), 11, 1.0, 0.5);
  }
  cairo_set_source_rgb(cr, 0, 0, 0);
  cairo_rectangle(cr, left, top, right - left, bottom - top);
  cairo_stroke(cr);

  // Data, clipped to the frame.
  cairo_save(cr);
  cairo_rectangle(cr, left, top, right - left, bottom - top);
  cairo_clip(cr);
  cairo_set_line_width(cr, 1.6);
  for (const Series& s : p.series) {
    cairo_set_source_rgb(cr, s.rgb[0], s.rgb[1], s.rgb[2]);
    const double dash[] = {6.0, 4.0};
    cairo_set_dash(cr, dash, s.dashed ? 2 : 0, 0);
    bool pen = false;
    for (std::size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
      if (!std::isfinite(s.y[i])) {
        pen = false;
        continue;
      }
      if (pen) {
        cairo_line_to(cr, px(s.x[i]), py(s.y[i]));
      } else {
        cairo_move_to(cr, px(s.x[i]), py(s.y[i]));
      }
      pen = true;
    }
    if (s.x.size() == 1) cairo_arc(cr, px(s.x[0]), py(s.y[0]), 3, 0, 2 * M_PI);
    cairo_stroke(cr);
  }
  cairo_restore(cr);
  cairo_set_dash(cr, nullptr, 0, 0);

  // Legend, top right inside the frame.
  double ly = top + 8;
  for (const Series& s : p.series) {
    if (s.label.empty()) continue;
    cairo_set_source_rgba(cr, 1, 1, 1, 0.85);
    cairo_rectangle(cr, right - 250, ly - 2, 244, 17);
    cairo_fill(cr);
    cairo_set_source_rgb(cr, s.rgb[0], s.rgb[1], s.rgb[2]);
    cairo_set_line_width(cr, 2.5);
    const double dash[] = {6.0, 4.0};
    cairo_set_dash(cr, dash, s.dashed ? 2 : 0, 0);
    cairo_move_to(cr, right - 244, ly + 7);
    cairo_line_to(cr, right - 214, ly + 7);
    cairo_stroke(cr);
    cairo_set_dash(cr, nullptr, 0, 0);
    cairo_set_source_rgb(cr, 0, 0, 0);
    text(cr, right - 208, ly + 7, s.label, 11, 0.0, 0.5);
    ly += 18;
  }
}

}  // namespace

std::array<double, 3> colour(int i) {
  static constexpr std::array<std::array<double, 3>, 8> kPalette{{{0.12, 0.47, 0.71},
                                                                  {0.84, 0.15, 0.16},
                                                                  {0.17, 0.63, 0.17},
                                                                  {1.00, 0.50, 0.05},
                                                                  {0.58, 0.40, 0.74},
                                                                  {0.55, 0.34, 0.29},
                                                                  {0.89, 0.47, 0.76},
                                                                  {0.3, 0.3, 0.3}}};
  return kPalette[static_cast<std::size_t>(i) % kPalette.size()];
}

std::string write_png(const std::string& path, const std::string& title,
                      std::span<const Panel> panels, int width_px, int panel_height_px) {
  const int header = 36;
  const int height = header + panel_height_px * static_cast<int>(panels.size());
  cairo_surface_t* surface = cairo_image_surface_create(CAIRO_FORMAT_RGB24, width_px, height);
  cairo_t* cr = cairo_create(surface);
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_paint(cr);
  cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_source_rgb(cr, 0, 0, 0);
  text(cr, width_px / 2.0, 10, title, 17, 0.5, 1.0);
  for (std::size_t i = 0; i < panels.size(); ++i) {
    draw_panel(cr, panels[i], 0, header + static_cast<double>(i) * panel_height_px, width_px,
               panel_height_px);
  }
  cairo_destroy(cr);
  const cairo_status_t st = cairo_surface_write_to_png(surface, path.c_str());
  cairo_surface_destroy(surface);
  if (st != CAIRO_STATUS_SUCCESS)
    return std::string("cannot write ") + path + ": " + cairo_status_to_string(st);
  return {};
}

}  // namespace snake3::tools
