// Discrete filters of order 1 and 2 obtained from continuous transfer
// functions by the bilinear (Tustin) transform, paper (61):
//
//   s = (2 / Ts) (1 - z^-1) / (1 + z^-1)
//
// Builders for the four filters of the paper:
//   LowPass        1 / (tau s + 1)                                 (35)
//   HighPass       tau s / (tau s + 1)                             (35)
//   Derivative2    w^2 s / (s^2 + 2 zeta w s + w^2)    "SD"        (58)
//   CommandFilter  1 / (tau_CF s + 1), tau_CF = 0 is a pass-through (59)
//
// Realised in transposed direct form II. Portable: float, no heap.
#pragma once

namespace xvert::ctrl {

class DiscreteFilter {
 public:
  // Continuous H(s) = (b0 s^2 + b1 s + b2) / (a0 s^2 + a1 s + a2); a first
  // order filter has b0 = a0 = 0. Returns a pass-through for invalid input
  // (dt_s <= 0 or a degenerate denominator), and Valid() then reports false.
  static DiscreteFilter FromContinuous(float b0, float b1, float b2, float a0, float a1, float a2,
                                       float dt_s);

  static DiscreteFilter LowPass(float tau_s, float dt_s);
  static DiscreteFilter HighPass(float tau_s, float dt_s);
  static DiscreteFilter Derivative2(float omega_radps, float zeta, float dt_s);
  static DiscreteFilter CommandFilter(float tau_s, float dt_s);

  DiscreteFilter() = default;  // pass-through

  float Update(float x) {
    const float y = n_[0] * x + s1_;
    s1_ = n_[1] * x - d_[1] * y + s2_;
    s2_ = n_[2] * x - d_[2] * y;
    return y;
  }

  // Puts the filter in the steady state it reaches for a constant input x.
  void ResetTo(float x);

  bool Valid() const { return valid_; }
  // Discrete coefficients, normalised so that d[0] = 1:
  // H(z) = (n0 + n1 z^-1 + n2 z^-2) / (1 + d1 z^-1 + d2 z^-2).
  const float* num() const { return n_; }
  const float* den() const { return d_; }

 private:
  static DiscreteFilter FirstOrder(float b1, float b2, float a1, float a2, float dt_s);

  float n_[3] = {1.0f, 0.0f, 0.0f};
  float d_[3] = {1.0f, 0.0f, 0.0f};
  float s1_ = 0.0f;
  float s2_ = 0.0f;
  bool valid_ = true;
};

}  // namespace xvert::ctrl
