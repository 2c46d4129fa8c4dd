#include "xvert/ctrl/vertical_estimator.hpp"

namespace xvert::ctrl {

const char* VerticalEstimator::Params::Validate() const {
  if (!(alpha >= 0.0f && alpha <= 1.0f)) return "alpha_cf";
  if (!(filter_tau_s > 0.0f && filter_tau_s < 100.0f)) return "velocity_filter_tau_s";
  if (!(g0_mps2 > 0.0f)) return "g0_mps2";
  if (!(dt_s > 0.0f && dt_s < 1.0f)) return "dt_s";
  return nullptr;
}

void VerticalEstimator::Configure(const Params& p) {
  params_ = p;
  lpf_ = DiscreteFilter::LowPass(p.filter_tau_s, p.dt_s);
  hpf_ = DiscreteFilter::HighPass(p.filter_tau_s, p.dt_s);
  Reset(0.0f);
}

void VerticalEstimator::Reset(float sonar_m) {
  sonar_prev_m_ = sonar_m;
  u_acc_mps_ = 0.0f;
  lpf_.ResetTo(0.0f);
  hpf_.ResetTo(0.0f);
}

VerticalEstimator::Output VerticalEstimator::Update(float sonar_m, float acc_x_mps2, Quatf q_est) {
  const float cos_tilt = NoseUpCosine(q_est);
  const float u_son = (sonar_m - sonar_prev_m_) / params_.dt_s;  // (36)
  sonar_prev_m_ = sonar_m;
  u_acc_mps_ += params_.dt_s * (acc_x_mps2 - params_.g0_mps2 * cos_tilt);  // (37)
  const float u = params_.alpha * lpf_.Update(u_son) + (1.0f - params_.alpha) * hpf_.Update(u_acc_mps_);
  return {u, -sonar_m * cos_tilt};
}

}  // namespace xvert::ctrl
