#include "xvert/ctrl/bnc.hpp"

namespace xvert::ctrl {

const char* Bnc::Params::Validate() const {
  for (int i = 0; i < 3; ++i) {
    if (!(std::isfinite(k_ap[i]) && k_ap[i] >= 0.0f)) return "k_ap";
    if (!(std::isfinite(k_ad[i]) && k_ad[i] >= 0.0f)) return "k_ad";
  }
  return nullptr;
}

Actuators Bnc::Update(const ControlModel& m, const Estimate& est, const Reference& ref,
                      float thrust_total_n) const {
  // (51): desired moments.
  const Vec3f q_err = AttitudeErrorVector(est.q, ref.q);
  const Vec3f md = m.inertia_kgm2 * (Hadamard(params_.k_ap, q_err) - Hadamard(params_.k_ad, est.w_radps - ref.w_radps));

  // (52): thrust split for the yawing moment, kept inside what a rotor can
  // give (a rotor never reverses; at least a small positive thrust keeps the
  // slipstream over its elevon).
  const float t_min = 0.05f * m.MinThrust();
  const float t_max = 0.5f * m.MaxThrust() / m.thrust_max_fraction;
  const float t_left = Clamp(0.5f * (thrust_total_n + md.z / m.prop_arm_y_m), t_min, t_max);
  const float t_right = Clamp(0.5f * (thrust_total_n - md.z / m.prop_arm_y_m), t_min, t_max);

  const float w_left = m.OmegaForThrust(t_left);
  const float w_right = m.OmegaForThrust(t_right);
  const float q_left = m.TorqueAt(w_left);
  const float q_right = m.TorqueAt(w_right);

  // (53): elevons for the rolling and pitching moments.
  const float k = m.prop_radius_m * m.prop_radius_m * 3.14159265f / (2.0f * m.k_thrust);
  const float mx = md.x - q_right + q_left;
  const float my = md.y;
  const float inv_l = k / (w_left * w_left);
  const float inv_r = k / (w_right * w_right);

  Actuators a;
  a.delta_left_rad = inv_l * (mx / m.bnc_cx_m2 - my / m.bnc_cy_m2);
  a.delta_right_rad = inv_r * (-mx / m.bnc_cx_m2 - my / m.bnc_cy_m2);
  a.tau_left = m.ThrottleForOmega(w_left);
  a.tau_right = m.ThrottleForOmega(w_right);
  return a;
}

}  // namespace xvert::ctrl
