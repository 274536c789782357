#include "plan/plot_telemetry.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <sstream>

#include "snake3/config/terrain_plan.hpp"
#include "snake3/gait/terrain.hpp"

namespace snake3::app {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr std::size_t kMaxFrames = 10;

std::size_t uidx(int i) {
  return static_cast<std::size_t>(i);
}

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (true) {
    const auto comma = line.find(',', start);
    out.push_back(
        line.substr(start, comma == std::string::npos ? std::string::npos : comma - start));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  if (!out.empty() && !out.back().empty() && out.back().back() == '\r') out.back().pop_back();
  return out;
}

// The lower convex hull of the points (x, y), sorted by x.
std::vector<std::pair<double, double>> lower_hull(std::vector<std::pair<double, double>> p) {
  std::sort(p.begin(), p.end());
  std::vector<std::pair<double, double>> h;
  const auto cross = [](const auto& o, const auto& a, const auto& b) {
    return (a.first - o.first) * (b.second - o.second) -
           (a.second - o.second) * (b.first - o.first);
  };
  for (const auto& q : p) {
    while (h.size() >= 2 && cross(h[h.size() - 2], h[h.size() - 1], q) <= 0) h.pop_back();
    h.push_back(q);
  }
  return h;
}

}  // namespace

Result<TelemetryTrack, std::string> read_telemetry_csv(const std::string& path, int joints) {
  std::ifstream in(path);
  if (!in) return fail(path + ": cannot open for reading");
  std::string line;
  if (!std::getline(in, line) || line.empty()) return fail(path + ": empty (no header)");
  const auto header = split(line);
  const auto col = [&](const std::string& name) -> long {
    const auto it = std::find(header.begin(), header.end(), name);
    return it == header.end() ? -1 : it - header.begin();
  };
  int pos_columns = 0;
  while (col("pos" + std::to_string(pos_columns + 1)) >= 0) ++pos_columns;
  if (col("t") < 0 || pos_columns == 0) {
    return fail(path + ": not a snake3 telemetry CSV (its header has no t and pos1..)");
  }
  if (col("com_x_m") < 0 || col("com_z_m") < 0) {
    return fail(path +
                ": no com_x_m,com_z_m columns: not a physics run's telemetry (sim.backend: "
                "physics writes them)");
  }
  if (pos_columns != joints) {
    return fail(fmt::format("{}: {} joints (pos1..pos{}), the configuration's robot has {}", path,
                            pos_columns, pos_columns, joints));
  }
  std::vector<long> pos(uidx(joints)), load(uidx(joints));
  for (int j = 0; j < joints; ++j) {
    pos[uidx(j)] = col("pos" + std::to_string(j + 1));
    load[uidx(j)] = col("load" + std::to_string(j + 1));
    if (load[uidx(j)] < 0) return fail(path + ": no load" + std::to_string(j + 1) + " column");
  }
  const long ct = col("t"), cx = col("com_x_m"), cz = col("com_z_m");

  TelemetryTrack t;
  t.joints = joints;
  t.pos_rad.assign(uidx(joints), {});
  t.load_nm.assign(uidx(joints), {});
  std::size_t line_no = 1;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.empty()) continue;
    const auto f = split(line);
    if (f.size() != header.size()) {
      return fail(fmt::format("{}:{}: {} fields, the header has {}", path, line_no, f.size(),
                              header.size()));
    }
    const auto value = [&](long c, bool may_be_empty) -> Result<double, std::string> {
      const std::string& s = f[static_cast<std::size_t>(c)];
      if (s.empty() && may_be_empty) return kNaN;  // a servo not read that tick
      char* end = nullptr;
      errno = 0;
      const double v = std::strtod(s.c_str(), &end);
      if (s.empty() || end != s.c_str() + s.size() || errno == ERANGE || !std::isfinite(v)) {
        return fail(fmt::format("{}:{}: {} is '{}', not a number", path, line_no,
                                header[static_cast<std::size_t>(c)], s));
      }
      return v;
    };
    for (const auto& [c, dst, empty_ok] :
         {std::tuple{ct, &t.t_s, false}, std::tuple{cx, &t.com_x_m, false},
          std::tuple{cz, &t.com_z_m, false}}) {
      auto v = value(c, empty_ok);
      if (!v) return fail(v.error());
      dst->push_back(*v);
    }
    for (int j = 0; j < joints; ++j) {
      auto p = value(pos[uidx(j)], true);
      if (!p) return fail(p.error());
      auto l = value(load[uidx(j)], true);
      if (!l) return fail(l.error());
      t.pos_rad[uidx(j)].push_back(*p);
      t.load_nm[uidx(j)].push_back(*l);
    }
  }
  if (t.rows() == 0) return fail(path + ": a header and no rows");
  return t;
}

BodyFrame body_at(const TelemetryTrack& track, const std::vector<double>& link_m, std::size_t row) {
  BodyFrame out;
  const auto n = link_m.size();
  if (row >= track.rows() || n != uidx(track.joints) + 1) return out;
  // The chain in the body's frame: the head tip at 0, the links going back along +x, y up
  // (phi_k = theta_{k+1} - theta_k, gait/model.hpp).
  std::vector<std::pair<double, double>> p{{0.0, 0.0}};
  double th = 0;
  for (std::size_t k = 0; k < n; ++k) {
    if (k > 0) {
      const double phi = track.pos_rad[k - 1][row];
      if (!std::isfinite(phi)) return out;
      th += phi;
    }
    p.emplace_back(p.back().first + link_m[k] * std::cos(th),
                   p.back().second + link_m[k] * std::sin(th));
  }
  double total = 0;
  for (const double l : link_m) total += l;
  const auto com = [&](const std::vector<std::pair<double, double>>& b) {
    double x = 0, y = 0;
    for (std::size_t k = 0; k < n; ++k) {
      x += link_m[k] * (b[k].first + b[k + 1].first) / 2;
      y += link_m[k] * (b[k].second + b[k + 1].second) / 2;
    }
    return std::pair{x / total, y / total};
  };
  // Rest it on the edge of its lower hull under the CoM.
  auto c = com(p);
  const auto hull = lower_hull(p);
  double rot = 0;
  for (std::size_t i = 0; i + 1 < hull.size(); ++i) {
    if (hull[i].first <= c.first && c.first <= hull[i + 1].first &&
        hull[i + 1].first > hull[i].first) {
      rot = -std::atan2(hull[i + 1].second - hull[i].second, hull[i + 1].first - hull[i].first);
    }
  }
  for (auto& [x, y] : p) {
    const double rx = x * std::cos(rot) - y * std::sin(rot);
    const double ry = x * std::sin(rot) + y * std::cos(rot);
    x = rx;
    y = ry;
  }
  c = com(p);
  // Forward is -x: the CoM at com_x_m; its height moved as the measured CoM's since the start.
  const double dz = track.com_z_m[row] - track.com_z_m.front();
  for (const auto& [x, y] : p) {
    out.d_m.push_back(track.com_x_m[row] + c.first - x);
    out.z_m.push_back(y - c.second + dz);
  }
  return out;
}

plot::Figure telemetry_figure(const TelemetryTrack& track, const config::Config& cfg,
                              const std::string& source, double every_s) {
  plot::Figure f;
  f.title =
      fmt::format("snake3 physics run: {} over its terrain, from the telemetry", cfg.robot.name);
  f.subtitle = fmt::format(
      "{} ({} rows, t = {:.2f} .. {:.2f} s): the shape from pos1..pos{}, placed by com_x_m and "
      "com_z_m;\nthe CSV has no pitch: the body rests level on its lower edge under the CoM",
      source, track.rows(), track.t_s.front(), track.t_s.back(), track.joints);
  const gait::Terrain terrain = config::to_gait(cfg.terrain);
  // The frames' window: with a terrain, from the head a link short of the first feature to the
  // tail past the last one (or the run's end); without one, the whole run.
  double t0 = track.t_s.front(), t1 = track.t_s.back();
  if (!terrain.flat()) {
    const double first = terrain.features.front().at_m;
    const double last = terrain.features.back().end_m();
    const double link = cfg.robot.link_length_m.empty() ? 0.0 : cfg.robot.link_length_m.front();
    bool began = false;
    for (std::size_t r = 0; r < track.rows(); ++r) {
      const BodyFrame b = body_at(track, cfg.robot.link_length_m, r);
      if (b.d_m.empty()) continue;
      if (!began && b.d_m.front() >= first - link) {
        began = true;
        t0 = track.t_s[r];
      }
      if (began && b.d_m.back() > last + 0.02) {
        t1 = track.t_s[r];
        break;
      }
    }
  }
  if (!(every_s > 0)) {
    every_s = std::max(0.1, std::ceil((t1 - t0) / static_cast<double>(kMaxFrames - 1) * 10) / 10);
  }
  // The frames, then the offset between them: the tallest frame (its body and the floor under
  // it) and a margin, so that a 30 mm step is seen and no two frames overlap.
  std::vector<BodyFrame> frames;
  std::vector<double> frame_t;
  double next = t0;
  for (std::size_t r = 0; r < track.rows() && frames.size() < 4 * kMaxFrames; ++r) {
    if (track.t_s[r] + 1e-9 < next) continue;
    if (track.t_s[r] > t1 + every_s / 2) break;
    BodyFrame b = body_at(track, cfg.robot.link_length_m, r);
    if (b.d_m.empty()) continue;  // a joint not read this tick: the next row
    next = track.t_s[r] + every_s;
    frames.push_back(std::move(b));
    frame_t.push_back(track.t_s[r]);
  }
  double tallest = 0;
  for (const auto& b : frames) {
    double lo_z = 1e300, hi_z = -1e300;
    for (std::size_t p = 0; p < b.z_m.size(); ++p) {
      const double fl = terrain.level_before(b.d_m[p]);
      lo_z = std::min({lo_z, b.z_m[p], fl});
      hi_z = std::max({hi_z, b.z_m[p], fl});
    }
    tallest = std::max(tallest, hi_z - lo_z);
  }
  const double offset = std::max(0.03, tallest + 0.02);

  plot::LinePanel strip;
  strip.title = fmt::format(
      "Film strip: the body's axis line every {:.1f} s from t = {:.2f} s to {:.2f} s, each frame "
      "{:.3f} m below the last",
      every_s, frame_t.empty() ? t0 : frame_t.front(), frame_t.empty() ? t1 : frame_t.back(),
      offset);
  strip.x_label = "distance ahead of the head's start d (m)";
  strip.y_label = "height z (m), frames offset";
  plot::Series ground{"floor", {}, {}};
  ground.colour = 6;
  plot::Series body{"body (axis line)", {}, {}};
  body.colour = 0;
  plot::Series head{"head tip", {}, {}};
  head.colour = 3;
  head.style = plot::Series::Style::kMarkers;
  int frame = 0;
  for (const BodyFrame& b : frames) {
    const double dz = -offset * frame++;
    const double lo = *std::min_element(b.d_m.begin(), b.d_m.end()) - 0.05;
    const double hi = *std::max_element(b.d_m.begin(), b.d_m.end()) + 0.05;
    for (double d = lo; d <= hi + 1e-9; d += 0.0025) {
      const auto z = terrain.floor_at(d);
      ground.x.push_back(d);
      ground.y.push_back(z ? *z + dz : kNaN);
    }
    ground.x.push_back(hi);
    ground.y.push_back(kNaN);
    for (std::size_t p = 0; p < b.d_m.size(); ++p) {
      body.x.push_back(b.d_m[p]);
      body.y.push_back(b.z_m[p] + dz);
    }
    body.x.push_back(b.d_m.back());
    body.y.push_back(kNaN);
    head.x.push_back(b.d_m.front());
    head.y.push_back(b.z_m.front() + dz);
  }
  strip.series.push_back(std::move(ground));
  strip.series.push_back(std::move(body));
  strip.series.push_back(std::move(head));

  plot::LinePanel loads;
  loads.title = "Measured joint loads (Present Load) against the usable torque";
  loads.x_label = "time t (s)";
  loads.y_label = "load (N·m)";
  loads.x = track.t_s;
  for (int j = 0; j < track.joints; ++j) {
    loads.series.push_back({fmt::format("joint {}", j + 1), track.load_nm[uidx(j)]});
  }
  const double usable = cfg.limits.max_torque_nm * (1.0 - cfg.limits.torque_margin);
  loads.ref_lines.push_back({usable, fmt::format("±{:.2f} N·m usable", usable)});
  loads.ref_lines.push_back({-usable, ""});

  f.panels.emplace_back(std::move(strip));
  f.panels.emplace_back(std::move(loads));
  return f;
}

}  // namespace snake3::app
