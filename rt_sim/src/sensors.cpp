#include "xvert/sim/sensors.hpp"

#include <cmath>

namespace xvert::sim {

double SensorModel::TrueRange(const StateVector& x, bool* echo) const {
  const Quat q = x.segment<4>(StateIndex::kQ);
  const Eigen::Matrix3d r = BodyToNed(q);
  const double cos_incidence = -r(2, 0);  // u_son . e_z, u_son = R (-e_x)
  const double height = -x[StateIndex::kP + 2];
  constexpr double kDegToRad = 3.14159265358979323846 / 180.0;
  bool ok = cos_incidence > cos_max_incidence_ && height > 0.0;
  const double range = ok ? height / cos_incidence : p_.sonar_timeout_value_m;
  if (ok && range > p_.sonar_max_range_m) ok = false;
  if (ok && p_.sonar_obstruction_enabled && NosePitchRad(q) > p_.sonar_obstruction_pitch_deg * kDegToRad) ok = false;
  *echo = ok;
  return ok ? range : p_.sonar_timeout_value_m;
}

SensorReading SensorModel::Sample(const StateVector& x, const Eigen::Vector3d& specific_force_b) {
  SensorReading z;
  // Draw every noise sample whether used or not, so that a fault does not
  // shift the random sequence of the rest of the run.
  const Eigen::Vector3d n_acc(Gauss(p_.acc_sigma_mps2), Gauss(p_.acc_sigma_mps2), Gauss(p_.acc_sigma_mps2));
  const Eigen::Vector3d n_gyr(Gauss(p_.gyr_sigma_radps), Gauss(p_.gyr_sigma_radps), Gauss(p_.gyr_sigma_radps));
  const double n_son = Gauss(p_.sonar_sigma_m);
  // (30), (31), with each axis's scale factor (exactly 1 nominally).
  z.acc_mps2 = p_.acc_scale.cwiseProduct(specific_force_b) + p_.acc_bias_mps2 + n_acc;
  z.gyr_radps = p_.gyr_scale.cwiseProduct(x.segment<3>(StateIndex::kW)) + p_.gyr_bias_radps + n_gyr;
  bool echo = false;
  const double range = TrueRange(x, &echo);
  z.sonar_timeout = !echo;
  z.sonar_m = echo ? range + p_.sonar_bias_m + n_son : p_.sonar_timeout_value_m;          // (32)
  return z;
}

}  // namespace xvert::sim
