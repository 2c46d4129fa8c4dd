#include "xvert/ctrl/indi.hpp"
#include "xvert/ctrl/ndi.hpp"

namespace xvert::ctrl {

static bool NonNegativeGains(Vec3f k) {
  for (int i = 0; i < 3; ++i) {
    if (!(std::isfinite(k[i]) && k[i] >= 0.0f)) return false;
  }
  return true;
}

const char* Ndi::Params::Validate() const {
  if (!NonNegativeGains(k_w)) return "k_w";
  if (!NonNegativeGains(k_q)) return "k_q";
  return nullptr;
}

const char* Indi::Params::Validate(float dt_s) const {
  if (!NonNegativeGains(k_w)) return "k_w";
  if (!NonNegativeGains(k_q)) return "k_q";
  // The SD filter must sit below Nyquist to mean anything.
  if (!(omega_sd_radps > 0.0f && omega_sd_radps < 3.14159265f / dt_s)) return "omega_sd";
  if (!(zeta_sd > 0.0f && zeta_sd < 100.0f)) return "zeta_sd";
  if (!(tau_cf_s >= 0.0f && tau_cf_s < 10.0f)) return "tau_cf";
  if (!(lambda > 0.0f && lambda <= 1.0f)) return "lambda";
  return nullptr;
}

void Indi::Configure(const Params& p, float dt_s) {
  params_ = p;
  for (int i = 0; i < 3; ++i) {
    sd_[i] = DiscreteFilter::Derivative2(p.omega_sd_radps, p.zeta_sd, dt_s);
    cf_[i] = DiscreteFilter::CommandFilter(p.tau_cf_s, dt_s);
  }
  Reset({}, {});
}

void Indi::Reset(Vec3f gyr_radps, Vec3f u0) {
  for (int i = 0; i < 3; ++i) {
    sd_[i].ResetTo(gyr_radps[i]);
    cf_[i].ResetTo(u0[i]);
  }
  u_prev_ = u0;
  wdot_hat_ = {};
}

Vec3f Indi::Update(const ControlModel& m, const Estimate& est, const Reference& ref, Vec3f gyr_radps) {
  for (int i = 0; i < 3; ++i) wdot_hat_[i] = sd_[i].Update(gyr_radps[i]);             // (58)
  const Vec3f wdot_d = DesiredAngularAcceleration(params_.k_w, params_.k_q, est, ref);  // (55)
  const Vec3f du = params_.lambda * InvertEffectiveness(m, wdot_d - wdot_hat_);        // (57)
  Vec3f u;
  for (int i = 0; i < 3; ++i) u[i] = cf_[i].Update(u_prev_[i] + du[i]);                // (59)
  return u;
}

}  // namespace xvert::ctrl
