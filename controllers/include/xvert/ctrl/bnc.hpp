// Benchmark nonlinear controller (BNC), paper 3.4.1, (51)-(53), adapted from
// Ref. [29] for zero airspeed.
//
//   m_d = J (K_ap q_err,1:3 - K_ad w)                                  (51)
//   [T_L, T_R] = 1/2 [[1, 1/d_p,y], [1, -1/d_p,y]] [F_d, m_d,Z]        (52)
//   Omega_i from the propeller (10); Q_i = k_Q Omega_i^2; tau_i from the
//   steady state of (12)
//   [delta_L, delta_R] = R^2 pi / (2 k_T) *
//       [[ 1/(c_x W_L^2), -1/(c_y W_L^2)],
//        [-1/(c_x W_R^2), -1/(c_y W_R^2)]] [m_d,X - Q_R + Q_L, m_d,Y]  (53)
//
// Sign: the paper prints "+ K_ad w" with k_ii > 0; a rate term must damp, so
// it is subtracted here (with the printed sign the closed loop is unstable).
#pragma once

#include "xvert/ctrl/attitude_error.hpp"
#include "xvert/ctrl/control_model.hpp"
#include "xvert/ctrl/types.hpp"

namespace xvert::ctrl {

class Bnc {
 public:
  struct Params {
    Vec3f k_ap{700.0f, 700.0f, 700.0f};  // K_ap diagonal [1/s^2]
    Vec3f k_ad{60.0f, 60.0f, 60.0f};     // K_ad diagonal [1/s]
    const char* Validate() const;
  };

  void Configure(const Params& p) { params_ = p; }
  void Reset() {}

  // thrust_total_n: F_d from the velocity law (49)-(50).
  Actuators Update(const ControlModel& m, const Estimate& est, const Reference& ref, float thrust_total_n) const;

 private:
  Params params_;
};

}  // namespace xvert::ctrl
