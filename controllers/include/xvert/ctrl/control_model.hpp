// What the flight controller knows of the vehicle: the hover-point model
// used by the velocity law (49)-(50), the BNC (51)-(53) and the NDI/INDI
// control effectiveness G (48). Filled by the host from the vehicle
// configuration (Appendix A) and the gain preset; the portable code never
// reads files.
#pragma once

#include "xvert/ctrl/math.hpp"

namespace xvert::ctrl {

struct ControlModel {
  float mass_kg = 0.220f;
  float g0_mps2 = 9.8065f;
  Mat3f inertia_kgm2;      // J_uav
  Mat3f inertia_inv;       // J_uav^-1 (filled by Finalise())
  float k_thrust = 0.0f;   // k_T = 4/pi^2 rho R^4 C_T(0)      [N s^2/rad^2]
  float k_torque = 0.0f;   // k_Q = 4/pi^3 rho R^5 C_P(0)      [N m s^2/rad^2]
  float air_density_kgpm3 = 1.225f;
  float prop_radius_m = 0.0625f;
  float prop_arm_y_m = 0.144f;  // d_pr,y
  float battery_v = 7.4f;
  float motor_resistance_ohm = 0.25f;
  float motor_ke_vspr = 3.7e-3f;
  float motor_kt_nmpa = 2.8e-3f;
  float motor_damping_nmspr = 8.4e-6f;
  float omega_max_radps = 1367.665f;  // steady state of (12) for tau = 1
  float elevon_max_rad = 0.681f;
  // Rolling and pitching elevon coefficients in the slipstream of (53).
  float bnc_cx_m2 = 0.0f;
  float bnc_cy_m2 = 0.0f;
  // Diagonal of the control-effectiveness matrix G (48), per unit of
  // [delta_a (rad), delta_e (rad), tau_r (-)], in rad/s^2.
  Vec3f g_diag{-25.492f, -95.726f, -274.151f};
  // Bounds (50) on the desired thrust.
  float slip_min_mps = 7.0f;
  float thrust_max_fraction = 0.95f;

  // Computes the derived members; false if the inertia is singular.
  bool Finalise() { return Inverse(inertia_kgm2, inertia_inv); }

  // nullptr when every value is usable, else the name of the first bad one.
  const char* Validate() const;

  // Propeller model (10) at J = 0 (zero airspeed), inverted.
  float OmegaForThrust(float thrust_n) const {
    return thrust_n > 0.0f ? std::sqrt(thrust_n / k_thrust) : 0.0f;
  }
  float TorqueAt(float omega_radps) const { return k_torque * omega_radps * omega_radps; }
  // Steady state of the motor (12)-(13): K_t (V tau - K_e W)/R_m = Q + B_m W.
  float ThrottleForOmega(float omega_radps) const {
    const float q = TorqueAt(omega_radps) + motor_damping_nmspr * omega_radps;
    return (motor_resistance_ohm * q / motor_kt_nmpa + motor_ke_vspr * omega_radps) / battery_v;
  }
  // (50): [rho pi R^2 V_slip,min^2, 2 * 0.95 * k_T Omega_max^2].
  float MinThrust() const {
    return air_density_kgpm3 * 3.14159265f * prop_radius_m * prop_radius_m * slip_min_mps * slip_min_mps;
  }
  float MaxThrust() const {
    return 2.0f * thrust_max_fraction * k_thrust * omega_max_radps * omega_max_radps;
  }
};

}  // namespace xvert::ctrl
