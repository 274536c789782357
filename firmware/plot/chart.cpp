#include "plot/chart.hpp"

#include <cairo.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <numbers>

namespace snake3::plot {

namespace {

struct Rgb {
  double r, g, b;
};

// Okabe-Ito, without its yellow (too pale on white).
constexpr std::array<Rgb, 7> kPalette{{
    {0.000, 0.447, 0.698},  // blue
    {0.835, 0.369, 0.000},  // vermillion
    {0.000, 0.620, 0.451},  // bluish green
    {0.800, 0.475, 0.655},  // reddish purple
    {0.902, 0.624, 0.000},  // orange
    {0.337, 0.706, 0.914},  // sky blue
    {0.000, 0.000, 0.000},  // black
}};

constexpr double kFont = 15.0;       // px: tick labels, legend
constexpr double kLabelFont = 16.0;  // axis labels
constexpr double kPanelTitle = 18.0;
constexpr double kFigureTitle = 24.0;
constexpr double kMarginLeft = 96.0;
constexpr double kMarginRight = 230.0;  // legend / colour bar column
constexpr double kPanelTop = 44.0;      // panel title above the plot area
constexpr double kPanelBottom = 62.0;   // tick labels and the x label below it
constexpr double kHeaderHeight = 76.0;  // figure title and subtitle

enum class HAlign { kLeft, kCenter, kRight };
enum class VAlign { kBaseline, kMiddle, kTop };

struct Box {
  double x0, y0, x1, y1;  // device px, y down
  [[nodiscard]] double w() const { return x1 - x0; }
  [[nodiscard]] double h() const { return y1 - y0; }
};

void set_font(cairo_t* cr, double size, bool bold) {
  cairo_select_font_face(cr, "DejaVu Sans", CAIRO_FONT_SLANT_NORMAL,
                         bold ? CAIRO_FONT_WEIGHT_BOLD : CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, size);
}

void text(cairo_t* cr, double x, double y, const std::string& s, double size, HAlign h, VAlign v,
          bool bold = false, double angle_rad = 0.0) {
  set_font(cr, size, bold);
  cairo_text_extents_t ext;
  cairo_text_extents(cr, s.c_str(), &ext);
  double dx = 0.0;
  if (h == HAlign::kCenter) dx = -ext.x_advance / 2.0;
  if (h == HAlign::kRight) dx = -ext.x_advance;
  double dy = 0.0;
  if (v == VAlign::kMiddle) dy = size * 0.36;  // half the x-height of DejaVu, about
  if (v == VAlign::kTop) dy = size * 0.78;
  cairo_save(cr);
  cairo_translate(cr, x, y);
  cairo_rotate(cr, angle_rad);
  cairo_move_to(cr, dx, dy);
  cairo_show_text(cr, s.c_str());
  cairo_restore(cr);
}

double text_width(cairo_t* cr, const std::string& s, double size) {
  set_font(cr, size, false);
  cairo_text_extents_t ext;
  cairo_text_extents(cr, s.c_str(), &ext);
  return ext.x_advance;
}

std::string tick_label(double v, double step) {
  // Enough decimals to tell neighbouring ticks apart, no more.
  const int decimals = std::max(0, static_cast<int>(-std::floor(std::log10(step) + 1e-9)));
  if (std::abs(v) < step * 1e-6) v = 0.0;  // no "-0.00"
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

struct Scale {
  double lo, hi;  // data range
  double p0, p1;  // device px of lo and hi
  [[nodiscard]] double map(double v) const { return p0 + (v - lo) / (hi - lo) * (p1 - p0); }
};

void set_rgb(cairo_t* cr, const Rgb& c) {
  cairo_set_source_rgb(cr, c.r, c.g, c.b);
}

// Grid, ticks, tick labels, axis labels and the frame of a plot area.
void draw_axes(cairo_t* cr, const Box& area, const Scale& xs, const Scale& ys,
               const std::vector<double>& xticks, const std::vector<double>& yticks,
               const std::string& x_label, const std::string& y_label, bool grid = true) {
  cairo_set_line_width(cr, 1.0);
  cairo_set_source_rgb(cr, 0.88, 0.88, 0.88);
  if (grid) {
    for (double t : xticks) {
      const double px = std::round(xs.map(t)) + 0.5;
      cairo_move_to(cr, px, area.y0);
      cairo_line_to(cr, px, area.y1);
    }
  }
  if (grid) {
    for (double t : yticks) {
      const double py = std::round(ys.map(t)) + 0.5;
      cairo_move_to(cr, area.x0, py);
      cairo_line_to(cr, area.x1, py);
    }
  }
  cairo_stroke(cr);

  cairo_set_source_rgb(cr, 0.15, 0.15, 0.15);
  cairo_set_line_width(cr, 1.2);
  cairo_rectangle(cr, area.x0, area.y0, area.w(), area.h());
  cairo_stroke(cr);

  const double xstep = xticks.size() > 1 ? xticks[1] - xticks[0] : 1.0;
  for (double t : xticks) {
    const double px = xs.map(t);
    cairo_move_to(cr, px, area.y1);
    cairo_line_to(cr, px, area.y1 + 6.0);
    cairo_stroke(cr);
    text(cr, px, area.y1 + 9.0, tick_label(t, xstep), kFont, HAlign::kCenter, VAlign::kTop);
  }
  if (grid) {
    const double ystep = yticks.size() > 1 ? yticks[1] - yticks[0] : 1.0;
    for (double t : yticks) {
      const double py = ys.map(t);
      cairo_move_to(cr, area.x0 - 6.0, py);
      cairo_line_to(cr, area.x0, py);
      cairo_stroke(cr);
      text(cr, area.x0 - 9.0, py, tick_label(t, ystep), kFont, HAlign::kRight, VAlign::kMiddle);
    }
  }
  text(cr, (area.x0 + area.x1) / 2.0, area.y1 + 34.0, x_label, kLabelFont, HAlign::kCenter,
       VAlign::kTop);
  text(cr, area.x0 - 72.0, (area.y0 + area.y1) / 2.0, y_label, kLabelFont, HAlign::kCenter,
       VAlign::kMiddle, false, -std::numbers::pi / 2.0);
}

std::pair<double, double> finite_range(const std::vector<double>& v) {
  double lo = std::numeric_limits<double>::infinity();
  double hi = -lo;
  for (double x : v) {
    if (!std::isfinite(x)) continue;
    lo = std::min(lo, x);
    hi = std::max(hi, x);
  }
  return {lo, hi};
}

Scale x_scale(const std::vector<double>& x, const Box& area, std::vector<double>& ticks) {
  auto [lo, hi] = finite_range(x);
  if (!(lo < hi)) {
    lo = std::isfinite(lo) ? lo - 1.0 : 0.0;
    hi = lo + 2.0;
  }
  ticks = nice_ticks(lo, hi, 10);
  // Time axes start and end where the data do, except that a tick just beyond an end (a run of
  // 0 .. 19.999 s) is taken in, so the axis reads 0 .. 20.
  const double slack = 0.02 * (hi - lo);
  if (ticks.front() < lo && lo - ticks.front() <= slack) lo = ticks.front();
  if (ticks.back() > hi && ticks.back() - hi <= slack) hi = ticks.back();
  std::erase_if(ticks,
                [&](double t) { return t < lo - 1e-9 * (hi - lo) || t > hi + 1e-9 * (hi - lo); });
  return {lo, hi, area.x0, area.x1};
}

void draw_line_panel(cairo_t* cr, const LinePanel& p, const Box& panel) {
  const Box area{panel.x0 + kMarginLeft, panel.y0 + kPanelTop, panel.x1 - kMarginRight,
                 panel.y1 - kPanelBottom};
  text(cr, area.x0, panel.y0 + 14.0, p.title, kPanelTitle, HAlign::kLeft, VAlign::kTop, true);

  std::vector<double> xticks;
  std::vector<double> all_x = p.x;  // the panel's x and every series' own
  for (const auto& s : p.series) all_x.insert(all_x.end(), s.x.begin(), s.x.end());
  const Scale xs = x_scale(all_x, area, xticks);
  auto colour_of = [&](std::size_t si) {
    const int c = p.series[si].colour;
    return kPalette[(c >= 0 ? static_cast<std::size_t>(c) : si) % kPalette.size()];
  };
  auto dashed = [&](std::size_t si) { return p.series[si].dashed || si >= kPalette.size(); };
  double lo = std::numeric_limits<double>::infinity();
  double hi = -lo;
  for (const auto& s : p.series) {
    const auto [a, b] = finite_range(s.y);
    lo = std::min(lo, a);
    hi = std::max(hi, b);
  }
  for (const auto& r : p.ref_lines) {
    lo = std::min(lo, r.y);
    hi = std::max(hi, r.y);
  }
  if (!(lo < hi)) {
    lo = std::isfinite(lo) ? lo - 1.0 : -1.0;
    hi = lo + 2.0;
  }
  const double pad = 0.04 * (hi - lo);
  const auto yticks = nice_ticks(lo - pad, hi + pad, 7);
  const Scale ys{yticks.front(), yticks.back(), area.y1, area.y0};

  cairo_set_source_rgb(cr, 1.0, 1.0, 1.0);
  cairo_rectangle(cr, area.x0, area.y0, area.w(), area.h());
  cairo_fill(cr);
  draw_axes(cr, area, xs, ys, xticks, yticks, p.x_label, p.y_label);
  if (ys.lo < 0.0 && ys.hi > 0.0) {  // the zero line, a little darker than the grid
    cairo_set_source_rgb(cr, 0.6, 0.6, 0.6);
    cairo_set_line_width(cr, 1.0);
    const double py = std::round(ys.map(0.0)) + 0.5;
    cairo_move_to(cr, area.x0, py);
    cairo_line_to(cr, area.x1, py);
    cairo_stroke(cr);
  }

  cairo_save(cr);
  cairo_rectangle(cr, area.x0, area.y0, area.w(), area.h());
  cairo_clip(cr);
  for (const auto& r : p.ref_lines) {
    const double dash[] = {8.0, 5.0};
    cairo_set_dash(cr, dash, 2, 0.0);
    cairo_set_source_rgb(cr, 0.75, 0.1, 0.1);
    cairo_set_line_width(cr, 1.6);
    const double py = ys.map(r.y);
    cairo_move_to(cr, area.x0, py);
    cairo_line_to(cr, area.x1, py);
    cairo_stroke(cr);
    cairo_set_dash(cr, nullptr, 0, 0.0);
  }
  cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);
  for (std::size_t si = 0; si < p.series.size(); ++si) {
    const auto& s = p.series[si];
    set_rgb(cr, colour_of(si));
    cairo_set_line_width(cr, 2.0);
    if (dashed(si)) {
      const double dash[] = {6.0, 4.0};
      cairo_set_dash(cr, dash, 2, 0.0);
    }
    const std::vector<double>& sx = s.x.empty() ? p.x : s.x;
    const std::size_t n = std::min(s.y.size(), sx.size());
    bool pen = false;
    for (std::size_t k = 0; k < n; ++k) {
      if (!std::isfinite(s.y[k]) || !std::isfinite(sx[k])) {
        pen = false;
        continue;
      }
      const double px = xs.map(sx[k]);
      const double py = ys.map(s.y[k]);
      if (s.style == Series::Style::kMarkers) {
        cairo_new_sub_path(cr);
        cairo_arc(cr, px, py, s.marker_px, 0.0, 2.0 * std::numbers::pi);
        cairo_fill(cr);
        continue;
      }
      if (pen) {
        cairo_line_to(cr, px, py);
      } else {
        cairo_move_to(cr, px, py);
        pen = true;
      }
    }
    cairo_stroke(cr);
    cairo_set_dash(cr, nullptr, 0, 0.0);
  }
  cairo_restore(cr);

  // Legend in the right column: series, then the reference lines.
  double ly = area.y0 + 4.0;
  const double lx = area.x1 + 18.0;
  for (std::size_t si = 0; si < p.series.size(); ++si) {
    set_rgb(cr, colour_of(si));
    cairo_set_line_width(cr, 3.0);
    if (dashed(si)) {
      const double dash[] = {6.0, 4.0};
      cairo_set_dash(cr, dash, 2, 0.0);
    }
    if (p.series[si].style == Series::Style::kMarkers) {
      cairo_new_sub_path(cr);
      cairo_arc(cr, lx + 15.0, ly + 9.0, std::max(3.0, p.series[si].marker_px), 0.0,
                2.0 * std::numbers::pi);
      cairo_fill(cr);
    } else {
      cairo_move_to(cr, lx, ly + 9.0);
      cairo_line_to(cr, lx + 30.0, ly + 9.0);
      cairo_stroke(cr);
    }
    cairo_set_dash(cr, nullptr, 0, 0.0);
    cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
    text(cr, lx + 38.0, ly + 9.0, p.series[si].label, kFont, HAlign::kLeft, VAlign::kMiddle);
    ly += 24.0;
  }
  for (const auto& r : p.ref_lines) {
    if (r.label.empty()) continue;  // e.g. the lower line of a symmetric pair
    const double dash[] = {8.0, 5.0};
    cairo_set_dash(cr, dash, 2, 0.0);
    cairo_set_source_rgb(cr, 0.75, 0.1, 0.1);
    cairo_set_line_width(cr, 2.0);
    cairo_move_to(cr, lx, ly + 9.0);
    cairo_line_to(cr, lx + 30.0, ly + 9.0);
    cairo_stroke(cr);
    cairo_set_dash(cr, nullptr, 0, 0.0);
    cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
    text(cr, lx + 38.0, ly + 9.0, r.label, kFont, HAlign::kLeft, VAlign::kMiddle);
    ly += 24.0;
  }
}

// Diverging blue - white - red for v in [-1, 1].
Rgb diverging(double v) {
  v = std::clamp(v, -1.0, 1.0);
  const Rgb blue{0.13, 0.40, 0.67};
  const Rgb red{0.70, 0.09, 0.17};
  const Rgb& end = v < 0.0 ? blue : red;
  const double a = std::abs(v);
  return {1.0 + (end.r - 1.0) * a, 1.0 + (end.g - 1.0) * a, 1.0 + (end.b - 1.0) * a};
}

void draw_heat_panel(cairo_t* cr, const HeatPanel& p, const Box& panel) {
  const Box area{panel.x0 + kMarginLeft, panel.y0 + kPanelTop, panel.x1 - kMarginRight,
                 panel.y1 - kPanelBottom};
  text(cr, area.x0, panel.y0 + 14.0, p.title, kPanelTitle, HAlign::kLeft, VAlign::kTop, true);
  std::vector<double> xticks;
  const Scale xs = x_scale(p.x, area, xticks);

  double vmax = 0.0;
  for (const auto& row : p.rows) {
    for (double v : row) {
      if (std::isfinite(v)) vmax = std::max(vmax, std::abs(v));
    }
  }
  if (vmax <= 0.0) vmax = 1.0;
  const auto cticks = nice_ticks(-vmax, vmax, 5);
  vmax = std::max(std::abs(cticks.front()), std::abs(cticks.back()));

  const std::size_t rows = p.rows.size();
  const double row_h = rows > 0 ? area.h() / static_cast<double>(rows) : area.h();
  // One rectangle per pixel column and row, coloured by the sample nearest the column's centre.
  const auto cols = static_cast<std::size_t>(std::max(1.0, std::floor(area.w())));
  const std::size_t n = p.x.size();
  for (std::size_t r = 0; r < rows; ++r) {
    const auto& row = p.rows[r];
    std::size_t k = 0;
    for (std::size_t c = 0; c < cols && n > 0; ++c) {
      const double xv =
          xs.lo + (static_cast<double>(c) + 0.5) / static_cast<double>(cols) * (xs.hi - xs.lo);
      while (k + 1 < n && p.x[k + 1] <= xv) ++k;
      const double v = k < row.size() ? row[k] : std::numeric_limits<double>::quiet_NaN();
      if (std::isfinite(v)) {
        set_rgb(cr, diverging(v / vmax));
      } else {
        cairo_set_source_rgb(cr, 0.8, 0.8, 0.8);
      }
      cairo_rectangle(cr, area.x0 + static_cast<double>(c),
                      area.y0 + static_cast<double>(r) * row_h, 1.0, row_h + 0.5);
      cairo_fill(cr);
    }
  }
  const Scale ys{0.0, 1.0, area.y1, area.y0};
  draw_axes(cr, area, xs, ys, xticks, {}, p.x_label, p.y_label, false);
  // Row labels, thinned so they never overlap.
  const std::size_t every =
      row_h >= kFont + 2.0 ? 1 : static_cast<std::size_t>(std::ceil((kFont + 2.0) / row_h));
  cairo_set_source_rgb(cr, 0.15, 0.15, 0.15);
  for (std::size_t r = 0; r < rows && r < p.row_labels.size(); r += every) {
    text(cr, area.x0 - 9.0, area.y0 + (static_cast<double>(r) + 0.5) * row_h, p.row_labels[r],
         kFont, HAlign::kRight, VAlign::kMiddle);
  }

  // Colour bar in the right column.
  const Box bar{area.x1 + 24.0, area.y0, area.x1 + 48.0, area.y1};
  const int steps = 200;
  for (int i = 0; i < steps; ++i) {
    const double f0 = static_cast<double>(i) / steps;
    const double v = 1.0 - 2.0 * (f0 + 0.5 / steps);  // top = +vmax
    set_rgb(cr, diverging(v));
    cairo_rectangle(cr, bar.x0, bar.y0 + f0 * bar.h(), bar.w(), bar.h() / steps + 0.5);
    cairo_fill(cr);
  }
  cairo_set_source_rgb(cr, 0.15, 0.15, 0.15);
  cairo_set_line_width(cr, 1.0);
  cairo_rectangle(cr, bar.x0, bar.y0, bar.w(), bar.h());
  cairo_stroke(cr);
  const Scale cs{-vmax, vmax, bar.y1, bar.y0};
  const double cstep = cticks.size() > 1 ? cticks[1] - cticks[0] : 1.0;
  for (double t : cticks) {
    const double py = cs.map(t);
    cairo_move_to(cr, bar.x1, py);
    cairo_line_to(cr, bar.x1 + 5.0, py);
    cairo_stroke(cr);
    text(cr, bar.x1 + 8.0, py, tick_label(t, cstep), kFont, HAlign::kLeft, VAlign::kMiddle);
  }
  text(cr, bar.x1 + 8.0 + text_width(cr, "-000", kFont) + 30.0, (bar.y0 + bar.y1) / 2.0,
       p.value_label, kLabelFont, HAlign::kCenter, VAlign::kMiddle, false, -std::numbers::pi / 2.0);
}

}  // namespace

std::vector<double> nice_ticks(double lo, double hi, int target) {
  if (!std::isfinite(lo) || !std::isfinite(hi)) return {0.0, 1.0};
  if (hi < lo) std::swap(lo, hi);
  if (hi - lo < 1e-300) {
    lo -= 1.0;
    hi += 1.0;
  }
  const double raw = (hi - lo) / std::max(1, target);
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  double step = mag;
  for (double m : {1.0, 2.0, 5.0, 10.0}) {
    step = m * mag;
    if (step >= raw) break;
  }
  const double first = std::floor(lo / step + 1e-9) * step;
  const double last = std::ceil(hi / step - 1e-9) * step;
  std::vector<double> ticks;
  for (double t = first; t <= last + step * 0.5; t += step) {
    ticks.push_back(std::abs(t) < step * 1e-9 ? 0.0 : t);
  }
  return ticks;
}

Result<void, std::string> write_png(const Figure& f, const std::string& path) {
  const double width = f.width_px;
  const auto extra_lines =
      static_cast<double>(std::count(f.subtitle.begin(), f.subtitle.end(), '\n'));
  const double header = kHeaderHeight + extra_lines * kFont * 1.4;
  const double height = header + static_cast<double>(f.panels.size()) * f.panel_height_px + 10.0;
  std::unique_ptr<cairo_surface_t, decltype(&cairo_surface_destroy)> surface(
      cairo_image_surface_create(CAIRO_FORMAT_RGB24, f.width_px, static_cast<int>(height)),
      cairo_surface_destroy);
  if (cairo_surface_status(surface.get()) != CAIRO_STATUS_SUCCESS) {
    return fail(path + ": " + cairo_status_to_string(cairo_surface_status(surface.get())));
  }
  std::unique_ptr<cairo_t, decltype(&cairo_destroy)> ctx(cairo_create(surface.get()),
                                                         cairo_destroy);
  cairo_t* cr = ctx.get();
  cairo_set_source_rgb(cr, 1.0, 1.0, 1.0);
  cairo_paint(cr);
  cairo_set_source_rgb(cr, 0.05, 0.05, 0.05);
  text(cr, kMarginLeft, 16.0, f.title, kFigureTitle, HAlign::kLeft, VAlign::kTop, true);
  cairo_set_source_rgb(cr, 0.3, 0.3, 0.3);
  double y = 50.0;
  std::size_t start = 0;
  while (start <= f.subtitle.size() && !f.subtitle.empty()) {  // one text line per '\n'
    const auto nl = f.subtitle.find('\n', start);
    text(cr, kMarginLeft, y, f.subtitle.substr(start, nl == std::string::npos ? nl : nl - start),
         kFont, HAlign::kLeft, VAlign::kTop);
    if (nl == std::string::npos) break;
    start = nl + 1;
    y += kFont * 1.4;
  }
  y = header;
  for (const auto& panel : f.panels) {
    const Box box{0.0, y, width, y + f.panel_height_px};
    cairo_set_source_rgb(cr, 0.05, 0.05, 0.05);
    if (const auto* lp = std::get_if<LinePanel>(&panel)) {
      draw_line_panel(cr, *lp, box);
    } else {
      draw_heat_panel(cr, std::get<HeatPanel>(panel), box);
    }
    y += f.panel_height_px;
  }
  if (cairo_status(cr) != CAIRO_STATUS_SUCCESS) {
    return fail(path + ": " + cairo_status_to_string(cairo_status(cr)));
  }
  cairo_surface_flush(surface.get());
  const cairo_status_t st = cairo_surface_write_to_png(surface.get(), path.c_str());
  if (st != CAIRO_STATUS_SUCCESS) {
    return fail(path + ": cannot write the PNG (" + cairo_status_to_string(st) + ")");
  }
  return {};
}

}  // namespace snake3::plot
