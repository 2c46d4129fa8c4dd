// Incremental nonlinear dynamic inversion (INDI), paper 3.4.3, (57)-(59)
// and Figure 4:
//
//   1. wdot_hat = SD(w_gyr), SD(s) = w_SD^2 s / (s^2 + 2 zeta w_SD s + w_SD^2)  (58)
//   2. wdot_d from (55)
//   3. du = lambda G^-1 (wdot_d - wdot_hat)                                    (57)
//   4. u_k = sat(CF(u_{k-1} + du)), CF(s) = 1 / (tau_CF s + 1)                 (59)
//
// u_{k-1} is the command that was actually applied after saturation
// (CommitApplied), so the increment never winds up against a limit.
#pragma once

#include "xvert/ctrl/discrete_filter.hpp"
#include "xvert/ctrl/ndi.hpp"

namespace xvert::ctrl {

class Indi {
 public:
  struct Params {
    Vec3f k_w{10.0f, 10.0f, 10.0f};  // K_w diagonal [1/s]
    Vec3f k_q{5.0f, 5.0f, 5.0f};     // K_q diagonal [1/s]
    float omega_sd_radps = 50.0f;    // SD cut-off (58)
    float zeta_sd = 2.0f;            // SD damping (58); the paper uses 2
    float tau_cf_s = 0.01f;          // command filter (59); 0 removes it
    float lambda = 0.2f;             // increment scaling (57)
    const char* Validate(float dt_s) const;
  };

  void Configure(const Params& p, float dt_s);
  // Starts from rest: zero angular acceleration, u_{k-1} = u0.
  void Reset(Vec3f gyr_radps, Vec3f u0);

  // Returns [delta_a, delta_e, tau_r] before the actuator limits.
  Vec3f Update(const ControlModel& m, const Estimate& est, const Reference& ref, Vec3f gyr_radps);
  // The command after saturation, fed back as u_{k-1}.
  void CommitApplied(Vec3f u_applied) { u_prev_ = u_applied; }

  Vec3f angular_acceleration() const { return wdot_hat_; }

 private:
  Params params_;
  DiscreteFilter sd_[3];
  DiscreteFilter cf_[3];
  Vec3f u_prev_;
  Vec3f wdot_hat_;
};

}  // namespace xvert::ctrl
