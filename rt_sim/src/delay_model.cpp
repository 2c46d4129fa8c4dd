#include "xvert/sim/delay_model.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>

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
  m.sorted_ = m.samples_;
  std::sort(m.sorted_.begin(), m.sorted_.end());
  m.loss_ = loss;
  return m;
}

namespace {

// Whole-string number parse: "12.5" yes, "12.5x" or "" no.
bool ParseNumber(const std::string& s, double* v) {
  if (s.empty()) return false;
  char* end = nullptr;
  *v = std::strtod(s.c_str(), &end);
  return end == s.c_str() + s.size() && std::isfinite(*v);
}

std::vector<std::string> SplitColon(const std::string& s, std::size_t max_parts) {
  std::vector<std::string> parts;
  std::size_t from = 0;
  while (parts.size() + 1 < max_parts) {
    const std::size_t c = s.find(':', from);
    if (c == std::string::npos) break;
    parts.push_back(s.substr(from, c - from));
    from = c + 1;
  }
  parts.push_back(s.substr(from));
  return parts;
}

}  // namespace

bool DelayModel::FromSpec(const std::string& spec, double loss, DelayModel* out, std::string* error) {
  const std::vector<std::string> p = SplitColon(spec, spec.rfind("empirical:", 0) == 0 ? 2 : 4);
  const std::string& kind = p[0];
  std::vector<double> v;
  auto numbers = [&](std::size_t n) {
    if (p.size() != n + 1) return false;
    for (std::size_t i = 1; i <= n; ++i) {
      double x = 0.0;
      if (!ParseNumber(p[i], &x)) return false;
      v.push_back(x * 1e-3);
    }
    return true;
  };
  DelayModel m;
  if (kind == "none" && p.size() == 1) {
    m.loss_ = loss;
  } else if (kind == "constant" && numbers(1)) {
    m = Constant(v[0], loss);
  } else if (kind == "uniform" && numbers(2)) {
    m = Uniform(v[0], v[1], loss);
  } else if (kind == "normal" && numbers(2)) {
    m = Normal(v[0], v[1], loss);
  } else if (kind == "empirical" && p.size() == 2 && !p[1].empty()) {
    std::ifstream in(p[1]);
    if (!in) {
      *error = p[1] + ": cannot open file";
      return false;
    }
    std::string line;
    int line_no = 0;
    while (std::getline(in, line)) {
      ++line_no;
      const std::size_t hash = line.find('#');
      if (hash != std::string::npos) line.erase(hash);
      const std::size_t b = line.find_first_not_of(" \t\r");
      if (b == std::string::npos) continue;
      line = line.substr(b, line.find_last_not_of(" \t\r") + 1 - b);
      double ms = 0.0;
      if (!ParseNumber(line, &ms) || ms < 0.0) {
        *error = p[1] + ":" + std::to_string(line_no) + ": '" + line + "' is not a delay in ms (a number >= 0)";
        return false;
      }
      v.push_back(ms * 1e-3);
    }
    if (v.empty()) {
      *error = p[1] + ": no delays in the file";
      return false;
    }
    m = Empirical(std::move(v), loss);
  } else {
    *error = "delay '" + spec + "': expected none, constant:MS, uniform:LO_MS:HI_MS, normal:MEAN_MS:SD_MS or empirical:FILE";
    return false;
  }
  if (const char* bad = m.Validate()) {
    *error = "delay '" + spec + "': " + bad;
    return false;
  }
  *out = std::move(m);
  return true;
}

double DelayModel::Quantile(double p) const {
  p = std::clamp(p, 0.0, 1.0);
  switch (kind_) {
    case Kind::kNone: return 0.0;
    case Kind::kConstant: return a_;
    case Kind::kUniform: return a_ + (b_ - a_) * p;
    case Kind::kNormal: {
      // The truncated law's CDF is max(0, Phi((d - mean) / sd)) at d >= 0,
      // with an atom at zero: bisect.
      if (b_ <= 0.0) return a_;
      auto cdf = [&](double d) { return 0.5 * std::erfc(-(d - a_) / (b_ * std::sqrt(2.0))); };
      if (p <= cdf(0.0)) return 0.0;
      double lo = 0.0, hi = a_ + 10.0 * b_;
      for (int i = 0; i < 100; ++i) {
        const double mid = 0.5 * (lo + hi);
        (cdf(mid) < p ? lo : hi) = mid;
      }
      return 0.5 * (lo + hi);
    }
    case Kind::kEmpirical: {
      if (sorted_.empty()) return 0.0;
      const auto i = std::min(sorted_.size() - 1, static_cast<std::size_t>(p * double(sorted_.size())));
      return sorted_[i];
    }
  }
  return 0.0;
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
