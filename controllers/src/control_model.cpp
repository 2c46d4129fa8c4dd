#include "xvert/ctrl/control_model.hpp"

namespace xvert::ctrl {

const char* ControlModel::Validate() const {
  auto pos = [](float v) { return std::isfinite(v) && v > 0.0f; };
  if (!pos(mass_kg)) return "mass_kg";
  if (!pos(g0_mps2)) return "g0_mps2";
  if (!pos(k_thrust)) return "k_thrust";
  if (!pos(k_torque)) return "k_torque";
  if (!pos(air_density_kgpm3)) return "air_density_kgpm3";
  if (!pos(prop_radius_m)) return "prop_radius_m";
  if (!pos(prop_arm_y_m)) return "prop_arm_y_m";
  if (!pos(battery_v)) return "battery_v";
  if (!pos(motor_resistance_ohm)) return "motor_resistance_ohm";
  if (!pos(motor_kt_nmpa)) return "motor_kt_nmpa";
  if (!(std::isfinite(motor_ke_vspr) && motor_ke_vspr >= 0.0f)) return "motor_ke_vspr";
  if (!(std::isfinite(motor_damping_nmspr) && motor_damping_nmspr >= 0.0f)) return "motor_damping_nmspr";
  if (!pos(omega_max_radps)) return "omega_max_radps";
  if (!pos(elevon_max_rad)) return "elevon_max_rad";
  if (!pos(bnc_cx_m2)) return "bnc_cx_m2";
  if (!pos(bnc_cy_m2)) return "bnc_cy_m2";
  for (int i = 0; i < 3; ++i) {
    if (!(std::isfinite(g_diag[i]) && g_diag[i] != 0.0f)) return "g_diag";
  }
  if (!(std::isfinite(slip_min_mps) && slip_min_mps >= 0.0f)) return "slip_min_mps";
  if (!(thrust_max_fraction > 0.0f && thrust_max_fraction <= 1.0f)) return "thrust_max_fraction";
  if (!(MinThrust() < MaxThrust())) return "slip_min_mps";
  return nullptr;
}

}  // namespace xvert::ctrl
