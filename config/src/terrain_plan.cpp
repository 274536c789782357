#include "snake3/config/terrain_plan.hpp"

#include <cmath>
#include <cstdio>

namespace snake3::config {
namespace {

std::string fmt(const char* f, double v) {
  if (std::abs(v) < 5e-7) v = 0;  // no "-0.000"
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

constexpr double kDeg = 180.0 / 3.14159265358979323846;

bool is_gap(const TerrainFeatureConfig& f) {
  return f.kind == TerrainFeatureConfig::Kind::kGap;
}

}  // namespace

gait::Terrain to_gait(const std::vector<TerrainFeatureConfig>& terrain) {
  gait::Terrain t;
  for (const auto& f : terrain) {
    t.features.push_back(
        {is_gap(f) ? gait::TerrainFeature::Kind::kGap : gait::TerrainFeature::Kind::kStep, f.at_m,
         f.size_m});
  }
  return t;
}

std::string feature_name(const Config& cfg, int index) {
  const auto& f = cfg.terrain[static_cast<std::size_t>(index)];
  const std::string key = "terrain[" + std::to_string(index) + "]";
  if (is_gap(f)) {
    return key + ".gap (" + fmt("%.3f", f.size_m) + " m wide at " + fmt("%.2f", f.at_m) + " m)";
  }
  return key + ".step (" + fmt("%.3f", std::abs(f.size_m)) + " m " +
         (f.size_m > 0 ? "up" : "down") + " at " + fmt("%.2f", f.at_m) + " m)";
}

TerrainPlan plan_terrain(const GaitInputs& in, const Config& cfg, bool with_extremes) {
  TerrainPlan out;
  if (cfg.terrain.empty()) return out;
  const gait::Terrain terrain = to_gait(cfg.terrain);
  out.check = gait::check_crossing(in.robot, in.contact, in.limits, terrain);
  bool gaps = false, ups = false, downs = false;
  for (const auto& f : cfg.terrain) {
    gaps = gaps || is_gap(f);
    ups = ups || (!is_gap(f) && f.size_m > 0);
    downs = downs || (!is_gap(f) && f.size_m < 0);
  }
  if (out.check.violation) {
    const auto& f = cfg.terrain[static_cast<std::size_t>(out.check.violation->feature)];
    gaps = gaps && (with_extremes || is_gap(f));
    ups = ups && (with_extremes || (!is_gap(f) && f.size_m > 0));
    downs = downs && (with_extremes || (!is_gap(f) && f.size_m < 0));
  } else if (!with_extremes) {
    gaps = ups = downs = false;
  }
  if (gaps) out.widest_gap_m = gait::widest_gap_m(in.robot, in.contact, in.limits);
  if (ups) out.tallest_up_m = gait::tallest_step_m(in.robot, in.contact, in.limits, true);
  if (downs) out.tallest_down_m = gait::tallest_step_m(in.robot, in.contact, in.limits, false);

  for (const auto& fc : out.check.features) {
    std::string line = feature_name(cfg, fc.feature) + ": ";
    const bool refused = out.check.violation && out.check.violation->feature == fc.feature;
    line += refused ? "REFUSED" : "crossed in plan";
    line += ", peak " + fmt("%.3f", fc.peak_torque_nm) + " N·m at joint " +
            std::to_string(fc.peak_joint) + " (" + std::string(gait::to_string(fc.peak_phase)) +
            ", head " + fmt("%.3f", fc.peak_head_d_m) + " m), usable " +
            fmt("%.2f", in.limits.usable_torque_nm()) + " N·m; lowest body point over it " +
            fmt("%.3f", fc.lowest_z_m) + " m; smallest CoM margin " +
            fmt("%.3f", fc.min_stability_margin_m) + " m";
    out.lines.push_back(line);
  }

  if (const auto& v = out.check.violation) {
    const auto& f = cfg.terrain[static_cast<std::size_t>(v->feature)];
    std::string msg =
        feature_name(cfg, v->feature) + ", phase " + std::string(gait::to_string(v->phase)) + ": ";
    const std::string where = "head " + fmt("%.3f", v->head_d_m) + " m ahead of its start";
    using Kind = gait::Violation::Kind;
    switch (v->kind) {
      case Kind::kJointTorque:
        msg += "joint " + std::to_string(v->joint) + " needs " + fmt("%.3f", v->value) +
               " N·m > usable " + fmt("%.3f", v->limit) +
               " N·m (limits.max_torque_nm x (1 - limits.torque_margin)), " + where;
        break;
      case Kind::kJointRange:
        msg += "joint " + std::to_string(v->joint) + " bends " + fmt("%.1f", v->value * kDeg) +
               "° > " + fmt("%.1f", v->limit * kDeg) + "° (half of limits.joint_range_deg), " +
               where;
        break;
      case Kind::kJointSpeed:
      case Kind::kStability:
        if (v->dropped) {
          msg += "a point of the body drops below the rim, " + where;
        } else if (v->value > 0 && v->phase != gait::CrossPhase::kWave) {
          msg += "static stability lost: the body tips (" + fmt("%.3f", v->value) +
                 " m off its supports or its path), " + where;
        } else {
          msg += "static stability lost: the body tips, " + where;
        }
        break;
      case Kind::kUnchecked:
        // The crossing's shapes are not sampled by the gait check; a verdict of this kind is
        // never a pass, so it is named rather than dropped.
        msg += "not verified (the check stopped before it could judge), " + where;
        break;
    }
    if (is_gap(f) && out.widest_gap_m) {
      msg += "; the widest gap this body crosses within the limits is " +
             fmt("%.3f", *out.widest_gap_m) + " m";
    } else if (!is_gap(f) && f.size_m > 0 && out.tallest_up_m) {
      msg += "; the tallest step up this body climbs within the limits is " +
             fmt("%.3f", *out.tallest_up_m) + " m";
    } else if (!is_gap(f) && f.size_m < 0 && out.tallest_down_m) {
      msg += "; the tallest step down this body descends within the limits is " +
             fmt("%.3f", *out.tallest_down_m) + " m";
    }
    out.refusal = msg;
  }
  return out;
}

gait::CrossingRunOptions crossing_run_options(const Config& cfg, double earliest_s) {
  gait::CrossingRunOptions o;
  o.stride_m = cfg.crossing.stride_m.value_or(0.0);
  o.tolerance = cfg.crossing.tolerance;
  o.margin_m = cfg.crossing.margin_m;
  o.ramp_s = cfg.crossing.ramp_s;
  o.lift_deg = cfg.crossing.lift_deg;
  o.lift_links = cfg.crossing.lift_links;
  o.gap_lift_deg = cfg.crossing.gap_lift_deg;
  o.earliest_s = earliest_s;
  return o;
}

CrossingRunPlan plan_crossing_run(const GaitInputs& in, const gait::CrossingRunOptions& options,
                                  const gait::LiveGait& gait, const gait::Terrain& terrain,
                                  const std::vector<std::string>& names) {
  CrossingRunPlan out;
  auto name = [&](int i) {
    return i >= 0 && static_cast<std::size_t>(i) < names.size() ? names[static_cast<std::size_t>(i)]
                                                                : std::string("the terrain");
  };
  out.schedule = gait::schedule_crossing(in.robot, gait, terrain, options);
  const auto& sr = out.schedule;
  using E = gait::ScheduleError;
  if (sr.error != E::kNone) {
    switch (sr.error) {
      case E::kTooNear:
        out.refusal = name(sr.feature) +
                      ": too near for the loop's crossing: joints would have to start blending "
                      "before the gait time " +
                      fmt("%.2f", options.earliest_s) +
                      " s (crossing.tolerance and crossing.margin ahead of the feature, " +
                      "crossing.ramp to blend); it needs to be at least " + fmt("%.3f", sr.value) +
                      " m ahead";
        break;
      case E::kTooMany:
      case E::kOverlap:
        out.refusal = name(sr.feature) +
                      ": too close to the previous feature for the loop's "
                      "crossing: joint " +
                      std::to_string(sr.joint) +
                      " would take its hold before it left the previous one (crossing.margin "
                      "and crossing.tolerance on each side)";
        break;
      default:
        out.refusal = "the crossing's options (crossing:) cannot make a schedule";
        break;
    }
    return out;
  }
  gait::LiveGait g = gait;
  if (g.cross(sr.schedule) != gait::RetargetRefusal::kNone) {
    out.refusal = "the crossing cannot start while a head lift or a gait change blends";
    return out;
  }
  out.check = gait::check_crossing_run(in.robot, in.contact, in.limits, terrain, g, options);
  for (const auto& fc : out.check.features) {
    out.lines.push_back(
        name(fc.feature) + ": the loop's crossing from " + fmt("%.2f", out.check.begin_s) +
        " s (head about " + fmt("%.3f", fc.head_begin_m) + ".." + fmt("%.3f", fc.head_end_m) +
        " m), peak static " + fmt("%.3f", fc.peak_torque_nm) + " N·m at joint " +
        std::to_string(fc.peak_joint) + " (" + std::string(gait::to_string(fc.peak_phase)) + "), " +
        (fc.lowest_z_m < 1e299 ? "lowest body point over it " + fmt("%.3f", fc.lowest_z_m) + " m"
                               : std::string("nothing over it")) +
        " (point supports only), smallest CoM margin " + fmt("%.3f", fc.min_stability_margin_m) +
        " m; " + std::to_string(out.check.samples) + " poses, peak joint speed " +
        fmt("%.0f", out.check.peak_speed_radps * kDeg) + " deg/s");
  }
  if (const auto& v = out.check.violation) {
    std::string msg = name(v->feature) + ", the loop's crossing, phase " +
                      std::string(gait::to_string(v->phase)) + ": ";
    const std::string where = "head about " + fmt("%.3f", v->head_d_m) + " m ahead of its start";
    using Kind = gait::Violation::Kind;
    switch (v->kind) {
      case Kind::kJointTorque:
        msg += "joint " + std::to_string(v->joint) + " needs " + fmt("%.3f", v->value) +
               " N·m > usable " + fmt("%.3f", v->limit) +
               " N·m (limits.max_torque_nm x (1 - limits.torque_margin)), " + where;
        out.refusal_is_torque = true;
        break;
      case Kind::kJointRange:
        msg += "joint " + std::to_string(v->joint) + " bends " + fmt("%.1f", v->value * kDeg) +
               "° > " + fmt("%.1f", v->limit * kDeg) + "° (half of limits.joint_range_deg)";
        break;
      case Kind::kJointSpeed:
        msg += "joint " + std::to_string(v->joint) + " moves at " + fmt("%.0f", v->value * kDeg) +
               " deg/s > " + fmt("%.0f", v->limit * kDeg) +
               " deg/s (limits.max_joint_speed_dps): lengthen crossing.ramp";
        break;
      case Kind::kStability:
        msg += v->dropped ? "a point of the body sags " + fmt("%.3f", v->value) +
                                " m below the rim (more than " + fmt("%.3f", options.max_sag_m) +
                                "), " + where
                          : "static stability lost: the body tips (" + fmt("%.3f", v->value) +
                                " m off its supports), " + where;
        break;
      case Kind::kUnchecked:
        msg += "not verified (the span has more samples than the check covers)";
        break;
    }
    out.refusal = msg;
  }
  return out;
}

}  // namespace snake3::config
