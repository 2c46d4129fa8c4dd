// Vertical velocity and altitude estimation, paper (35)-(37):
//
//   u_son,k = (d_son,k - d_son,k-1) / Ts                          (36)
//   u_acc,k = u_acc,k-1 + Ts (a_acc,X - g0 * 2 (q0 q2 - q1 q3))   (37)
//   u_k     = alpha LPF(u_son,k) + (1 - alpha) HPF(u_acc,k)       (35)
//
// Sign mapping: the paper prints "+ g0 * 2(q0q2 - q1q3)" in (37) for an
// accelerometer model (30) whose gravity term has the other sign. Ours
// reports specific force (+g on body x at hover), so the gravity component
// along body x, -g0 * 2(q0q2 - q1q3), is removed with a minus sign: the
// integrand is the true du/dt (neglecting w x v, as the paper does).
//
// Altitude: the sonar measures the slant range along -x body, so
// P_D = -d_son * cos(tilt) with cos(tilt) = 2 (q0 q2 - q1 q3) (32).
//
// Portable: float, no heap, time passed in through Params::dt_s.
#pragma once

#include "xvert/ctrl/discrete_filter.hpp"
#include "xvert/ctrl/math.hpp"

namespace xvert::ctrl {

class VerticalEstimator {
 public:
  struct Params {
    float alpha = 0.99f;      // alpha_CF [-] (paper 4.3)
    float filter_tau_s = 0.1f; // time constant of the first-order LPF and HPF
    float g0_mps2 = 9.8065f;
    float dt_s = 0.005f;
    const char* Validate() const;
  };

  VerticalEstimator() { Configure(Params{}); }
  explicit VerticalEstimator(const Params& p) { Configure(p); }
  void Configure(const Params& p);
  // Starts from rest at the given sonar range.
  void Reset(float sonar_m);

  struct Output {
    float u_mps;
    float pd_m;
  };
  Output Update(float sonar_m, float acc_x_mps2, Quatf q_est);

 private:
  Params params_;
  DiscreteFilter lpf_;
  DiscreteFilter hpf_;
  float sonar_prev_m_ = 0.0f;
  float u_acc_mps_ = 0.0f;
};

}  // namespace xvert::ctrl
