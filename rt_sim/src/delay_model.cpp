#include "xvert/sim/delay_model.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace xvert::sim {

DelayModel DelayModel::Constant(double delay_s, double loss) {
  DelayModel m;
  m.kind_ = Kind::kConstant;
  m.a_ = delay_s;
  m.loss_ = loss;
  return m;
}

DelayModel DelayModel::Uniform(double lo_s, double hi_s, double loss) {
  DelayModel m;
  m.kind_ = Kind::kUniform;
  m.a_ = lo_s;
  m.b_ = hi_s;
  m.loss_ = loss;
  return m;
}

DelayModel DelayModel::Normal(double mean_s, double sd_s, double loss) {
  DelayModel m;
  m.kind_ = Kind::kNormal;
  m.a_ = mean_s;
  m.b_ = sd_s;
  m.loss_ = loss;
  return m;
}

DelayModel DelayModel::Empirical(std::vector<double> delays_s, double loss) {
  DelayModel m;
  m.kind_ = Kind::kEmpirical;
  m.samples_ = std::move(delays_s);
  m.loss_ = loss;
  return m;
}

const char* DelayModel::Validate() const {
  if (!(loss_ >= 0.0 && loss_ < 1.0)) return "loss must be in [0, 1)";
  switch (kind_) {
    case Kind::kNone: return nullptr;
    case Kind::kConstant: return std::isfinite(a_) && a_ >= 0.0 ? nullptr : "constant delay must be >= 0";
    case Kind::kUniform:
      return std::isfinite(a_) && std::isfinite(b_) && a_ >= 0.0 && b_ >= a_ ? nullptr
                                                                            : "uniform delay needs 0 <= lo <= hi";
    case Kind::kNormal:
      return std::isfinite(a_) && std::isfinite(b_) && a_ >= 0.0 && b_ >= 0.0 ? nullptr
                                                                              : "normal delay needs mean, sd >= 0";
    case Kind::kEmpirical:
      if (samples_.empty()) return "empirical delay needs at least one sample";
      for (double d : samples_)
        if (!(std::isfinite(d) && d >= 0.0)) return "empirical delays must be finite and >= 0";
      return nullptr;
  }
  return "unknown kind";
}

DelayModel::Sample DelayModel::Draw(std::mt19937_64& rng) const {
  // Always three draws: loss, then two for the delay.
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const double u_loss = unit(rng), u1 = unit(rng), u2 = unit(rng);
  Sample s;
  s.lost = u_loss < loss_;
  switch (kind_) {
    case Kind::kNone: s.delay_s = 0.0; break;
    case Kind::kConstant: s.delay_s = a_; break;
    case Kind::kUniform: s.delay_s = a_ + (b_ - a_) * u1; break;
    case Kind::kNormal: {
      // Box-Muller from the two draws, truncated at zero.
      const double z = std::sqrt(-2.0 * std::log(1.0 - u1)) * std::cos(2.0 * 3.14159265358979323846 * u2);
      s.delay_s = std::max(0.0, a_ + b_ * z);
      break;
    }
    case Kind::kEmpirical: {
      const auto i = std::min(samples_.size() - 1, static_cast<std::size_t>(u1 * double(samples_.size())));
      s.delay_s = samples_[i];
      break;
    }
  }
  return s;
}

std::string DelayModel::Describe() const {
  char b[160];
  switch (kind_) {
    case Kind::kNone: std::snprintf(b, sizeof b, "no delay"); break;
    case Kind::kConstant: std::snprintf(b, sizeof b, "constant %.3f ms", a_ * 1e3); break;
    case Kind::kUniform: std::snprintf(b, sizeof b, "uniform %.3f..%.3f ms", a_ * 1e3, b_ * 1e3); break;
    case Kind::kNormal: std::snprintf(b, sizeof b, "normal %.3f ms, sd %.3f ms", a_ * 1e3, b_ * 1e3); break;
    case Kind::kEmpirical: std::snprintf(b, sizeof b, "empirical, %zu samples", samples_.size()); break;
  }
  std::string s = b;
  if (loss_ > 0.0) {
    std::snprintf(b, sizeof b, ", %.2f %% lost", loss_ * 100.0);
    s += b;
  }
  return s;
}

}  // namespace xvert::sim
