#pragma once
// A physics run's telemetry drawn as the crossing's film strip (`snake3 plan --config C
// --telemetry-plot RUN.csv --plot FILE.png`, docs/terrain.md): the whole body every few tenths of
// a second over the configuration's terrain, from what the CSV carries (docs/telemetry.md): the
// joints' present angles give the shape, `com_x_m` and `com_z_m` place it. The CSV has no body
// pitch: the shape is turned so that the edge it rests on (the lower hull of its points under
// its CoM) is level, as the planner rests a body on a flat floor. A host-side picture: built with
// SNAKE3_WITH_PLOT only, never on the board.
#include <string>
#include <vector>

#include "plot/chart.hpp"
#include "snake3/config/config.hpp"
#include "snake3/core/result.hpp"

namespace snake3::app {

// The columns of a telemetry CSV the picture needs, one entry per row; a servo not read that
// tick (an empty field) is NaN.
struct TelemetryTrack {
  int joints = 0;
  std::vector<double> t_s, com_x_m, com_z_m;
  std::vector<std::vector<double>> pos_rad, load_nm;  // [joint][row], joint index = ours - 1
  [[nodiscard]] std::size_t rows() const { return t_s.size(); }
};

// Reads `path` (a `snake3 run --telemetry` CSV) for a body of `joints` joints. Errors name the
// file and, for a bad field, its line and column: no such file, no header, a missing column
// (without com_x_m: not a physics run's telemetry), a pos column count other than `joints`, a
// field that is not a number, no rows.
[[nodiscard]] Result<TelemetryTrack, std::string> read_telemetry_csv(const std::string& path,
                                                                     int joints);

// The body's axis points (head tip first) in the terrain's frame (d forward from the head tip's
// start, z up) at row `row`: the shape from the angles, rested level, its CoM at com_x_m and its
// CoM height moved by com_z_m less the first row's (the body lies straight on the floor at the
// start, its axis line drawn at the floor). Empty when a joint was not read that row.
struct BodyFrame {
  std::vector<double> d_m, z_m;
};
[[nodiscard]] BodyFrame body_at(const TelemetryTrack& track, const std::vector<double>& link_m,
                                std::size_t row);

// The figure: the film strip (a frame every `every_s` seconds, or about 16 frames over the run
// when 0, each drawn below the last over the terrain's floor, broken over a gap) and the measured
// loads of every joint over time against the usable torque.
[[nodiscard]] plot::Figure telemetry_figure(const TelemetryTrack& track, const config::Config& cfg,
                                            const std::string& source, double every_s = 0);

}  // namespace snake3::app
