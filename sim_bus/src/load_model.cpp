#include "snake3/sim/load_model.hpp"

namespace snake3::sim {

void SimpleLoadModel::loads(hal::Nanos /*t*/, std::span<const JointState> chain,
                            std::span<double> load_nm) {
  for (std::size_t i = 0; i < chain.size() && i < load_nm.size(); ++i) {
    const JointState& j = chain[i];
    if (!j.torque_on) {
      load_nm[i] = 0.0;
      continue;
    }
    const double slope = j.compliance_slope_units > 0 ? j.compliance_slope_units : 1.0;
    load_nm[i] = kStallTorqueNm * (j.reference_units - j.position_units) / slope +
                 p_.viscous_nm_per_radps * j.velocity_units_per_s * kRadPerUnit;
  }
}

}  // namespace snake3::sim
