// Velocity and altitude law, paper (49)-(50) (from Ref. [29]):
//
//   F_d = m (2 (q0 q2 - q1 q3)) (g0 - k_PD P_D,err) + m k_u u_err       (49)
//   F_d in [rho pi R^2 V_slip,min^2, 2 * 0.95 * k_T Omega_max^2]        (50)
//
// with P_D,err = P_D,ref - P_D and u_err = u_ref - u. The collective
// throttle follows by inverting the propeller (10) at zero advance ratio
// and the steady state of the motor (12)-(13), each rotor carrying F_d / 2.
#pragma once

#include "xvert/ctrl/control_model.hpp"
#include "xvert/ctrl/types.hpp"

namespace xvert::ctrl {

struct VelocityGains {
  float k_pd = 18.0f;  // k_PD [1/s^2]
  float k_u = 8.0f;    // k_u  [1/s]
  const char* Validate() const {
    if (!(std::isfinite(k_pd) && k_pd >= 0.0f)) return "k_pd";
    if (!(std::isfinite(k_u) && k_u >= 0.0f)) return "k_u";
    return nullptr;
  }
};

// Desired total thrust (49), bounded by (50). [N]
inline float DesiredThrust(const ControlModel& m, const VelocityGains& g, const Estimate& est,
                           const Reference& ref) {
  const float pd_err = ref.pd_m - est.pd_m;
  const float u_err = ref.u_mps - est.u_mps;
  const float f = m.mass_kg * NoseUpCosine(est.q) * (m.g0_mps2 - g.k_pd * pd_err) + m.mass_kg * g.k_u * u_err;
  return Clamp(f, m.MinThrust(), m.MaxThrust());
}

// Collective throttle tau_t for a total thrust shared equally by both rotors.
inline float CollectiveThrottle(const ControlModel& m, float thrust_total_n) {
  return m.ThrottleForOmega(m.OmegaForThrust(0.5f * thrust_total_n));
}

}  // namespace xvert::ctrl
