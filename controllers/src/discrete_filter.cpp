#include "xvert/ctrl/discrete_filter.hpp"

#include <cmath>

namespace xvert::ctrl {

DiscreteFilter DiscreteFilter::FromContinuous(float b0, float b1, float b2, float a0, float a1,
                                              float a2, float dt_s) {
  DiscreteFilter f;
  if (!(dt_s > 0.0f)) {
    f.valid_ = false;
    return f;
  }
  const float k = 2.0f / dt_s;
  const float k2 = k * k;
  // Multiply numerator and denominator by (1 + z^-1)^2 and collect powers.
  const float n0 = b0 * k2 + b1 * k + b2;
  const float n1 = 2.0f * (b2 - b0 * k2);
  const float n2 = b0 * k2 - b1 * k + b2;
  const float d0 = a0 * k2 + a1 * k + a2;
  const float d1 = 2.0f * (a2 - a0 * k2);
  const float d2 = a0 * k2 - a1 * k + a2;
  if (!(std::fabs(d0) > 0.0f) || !std::isfinite(d0)) {
    f.valid_ = false;
    return f;
  }
  f.n_[0] = n0 / d0;
  f.n_[1] = n1 / d0;
  f.n_[2] = n2 / d0;
  f.d_[1] = d1 / d0;
  f.d_[2] = d2 / d0;
  return f;
}

// A first-order H(s) = (b1 s + b2) / (a1 s + a2), realised with its own
// first-order difference equation (no cancelling pole-zero pair at z = -1).
DiscreteFilter DiscreteFilter::FirstOrder(float b1, float b2, float a1, float a2, float dt_s) {
  DiscreteFilter f;
  if (!(dt_s > 0.0f)) {
    f.valid_ = false;
    return f;
  }
  const float k = 2.0f / dt_s;
  const float d0 = a1 * k + a2;
  if (!(std::fabs(d0) > 0.0f) || !std::isfinite(d0)) {
    f.valid_ = false;
    return f;
  }
  f.n_[0] = (b1 * k + b2) / d0;
  f.n_[1] = (b2 - b1 * k) / d0;
  f.d_[1] = (a2 - a1 * k) / d0;
  return f;
}

DiscreteFilter DiscreteFilter::LowPass(float tau_s, float dt_s) {
  if (!(tau_s > 0.0f)) return DiscreteFilter{};
  return FirstOrder(0.0f, 1.0f, tau_s, 1.0f, dt_s);
}

DiscreteFilter DiscreteFilter::HighPass(float tau_s, float dt_s) {
  if (!(tau_s > 0.0f)) {
    DiscreteFilter f;
    f.valid_ = false;
    return f;
  }
  return FirstOrder(tau_s, 0.0f, tau_s, 1.0f, dt_s);
}

DiscreteFilter DiscreteFilter::Derivative2(float omega_radps, float zeta, float dt_s) {
  const float w2 = omega_radps * omega_radps;
  if (!(omega_radps > 0.0f) || !(zeta > 0.0f)) {
    DiscreteFilter f;
    f.valid_ = false;
    return f;
  }
  return FromContinuous(0.0f, w2, 0.0f, 1.0f, 2.0f * zeta * omega_radps, w2, dt_s);
}

DiscreteFilter DiscreteFilter::CommandFilter(float tau_s, float dt_s) {
  // tau_CF = 0 removes the filter (paper 4.4.2): an exact pass-through rather
  // than the bilinear image of H = 1, which would leave a pole at z = -1.
  if (tau_s == 0.0f) return DiscreteFilter{};
  return LowPass(tau_s, dt_s);
}

void DiscreteFilter::ResetTo(float x) {
  // Steady state: y = H(1) x; then solve the two state equations.
  const float dc_den = 1.0f + d_[1] + d_[2];
  const float y = (std::fabs(dc_den) > 0.0f) ? x * (n_[0] + n_[1] + n_[2]) / dc_den : 0.0f;
  s2_ = n_[2] * x - d_[2] * y;
  s1_ = n_[1] * x - d_[1] * y + s2_;
}

}  // namespace xvert::ctrl
