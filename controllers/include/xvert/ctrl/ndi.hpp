// Nonlinear dynamic inversion (NDI), paper 3.4.2, (55)-(56):
//
//   wdot_d = K_w (K_q q_err,1:3 - w)                                   (55)
//   u_att  = G^-1 (wdot_d - F(w)),  F(w) = J^-1 (-w x J w)             (56), (46)
//
// G is the configured diagonal (48). Sign: the paper prints "+ w" in (55);
// the rate must be fed back negatively for the cascade to be stable.
#pragma once

#include "xvert/ctrl/attitude_error.hpp"
#include "xvert/ctrl/control_model.hpp"
#include "xvert/ctrl/types.hpp"

namespace xvert::ctrl {

// (55), shared by NDI and INDI.
inline Vec3f DesiredAngularAcceleration(Vec3f k_w, Vec3f k_q, const Estimate& est, const Reference& ref) {
  const Vec3f q_err = AttitudeErrorVector(est.q, ref.q);
  return Hadamard(k_w, Hadamard(k_q, q_err) - (est.w_radps - ref.w_radps));
}

// [delta_a, delta_e, tau_r] from a demanded angular acceleration, through the
// diagonal of G.
inline Vec3f InvertEffectiveness(const ControlModel& m, Vec3f wdot) {
  return {wdot.x / m.g_diag.x, wdot.y / m.g_diag.y, wdot.z / m.g_diag.z};
}

class Ndi {
 public:
  struct Params {
    Vec3f k_w{10.0f, 50.0f, 10.0f};  // K_w diagonal [1/s]
    Vec3f k_q{5.0f, 20.0f, 5.0f};    // K_q diagonal [1/s]
    const char* Validate() const;
  };

  void Configure(const Params& p) { params_ = p; }
  void Reset() {}

  // Returns [delta_a, delta_e, tau_r].
  Vec3f Update(const ControlModel& m, const Estimate& est, const Reference& ref) const {
    const Vec3f wdot_d = DesiredAngularAcceleration(params_.k_w, params_.k_q, est, ref);
    const Vec3f& w = est.w_radps;
    const Vec3f f = m.inertia_inv * (-Cross(w, m.inertia_kgm2 * w));  // (46)
    return InvertEffectiveness(m, wdot_d - f);
  }

 private:
  Params params_;
};

}  // namespace xvert::ctrl
