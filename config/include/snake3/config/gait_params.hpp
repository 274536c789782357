#pragma once
// Config -> the gait library's parameter types (gait/include/snake3/gait/params.hpp).
//
// Two conventions differ and are converted here, in one place:
//  - robot.com_offset in the YAML is measured from the link's rear joint (schema); the gait
//    library's RobotParams::com_offset_m is d_i of eq. 15, measured from the link's front point
//    P_i. d_i = l_i - com_offset_i (equal for the default, l/2).
//  - gait.body_length is always resolved by the config (the sum of the link lengths when null);
//    the gait library's 0 = "sum" convention is not needed.
#include "snake3/config/config.hpp"
#include "snake3/gait/params.hpp"

namespace snake3::config {

struct GaitInputs {
  gait::RobotParams robot;
  gait::GaitParams gait;
  gait::ContactParams contact;
  gait::Limits limits;
};

[[nodiscard]] gait::RobotParams to_gait(const RobotConfig& r);
[[nodiscard]] gait::GaitParams to_gait(const GaitConfig& g);
[[nodiscard]] gait::ContactParams to_gait(const ContactConfig& c);
[[nodiscard]] gait::Limits to_gait(const LimitsConfig& l);

// All four, checked with the gait library's own validate() as a second line (the config
// validation should already have refused anything it would): an error names the key.
[[nodiscard]] Result<GaitInputs, ConfigError> to_gait(const Config& c);

}  // namespace snake3::config
