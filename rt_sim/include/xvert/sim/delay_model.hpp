// The communication delay of the command path, as the plant feels it, for
// the batch closed loop: each command (computed from frame k at t_k) arrives
// at t_k + delay, or never (lost). Seeded, pure: the same seed gives the
// same delays. Models: none, constant, uniform, normal (truncated at zero),
// and empirical (resampled from measured delays, e.g. a latency log).
#pragma once

#include <cstdint>
#include <random>
#include <string>
#include <vector>

namespace xvert::sim {

class DelayModel {
 public:
  enum class Kind : std::uint8_t { kNone, kConstant, kUniform, kNormal, kEmpirical };

  static DelayModel None() { return DelayModel(); }
  static DelayModel Constant(double delay_s, double loss = 0.0);
  static DelayModel Uniform(double lo_s, double hi_s, double loss = 0.0);
  static DelayModel Normal(double mean_s, double sd_s, double loss = 0.0);
  // Resamples the given delays uniformly (with replacement).
  static DelayModel Empirical(std::vector<double> delays_s, double loss = 0.0);

  // A synthetic model from the command line, delays in milliseconds:
  //   none | constant:D | uniform:LO:HI | normal:MEAN:SD | empirical:FILE
  // (FILE: one delay in ms per line; blank lines and '#' comments skipped).
  // False, with `error` naming what is wrong, on a bad spec or file.
  static bool FromSpec(const std::string& spec, double loss, DelayModel* out, std::string* error);

  struct Sample {
    bool lost = false;
    double delay_s = 0.0;
  };
  // One command's fate. Draws the same number of random numbers whatever
  // the outcome, so that a lost command does not shift the later ones.
  Sample Draw(std::mt19937_64& rng) const;

  Kind kind() const { return kind_; }
  bool enabled() const { return kind_ != Kind::kNone || loss_ > 0.0; }
  double loss() const { return loss_; }
  // nullptr when usable, else what is wrong.
  const char* Validate() const;
  std::string Describe() const;
  // The p-quantile (0 <= p <= 1) of the delay of the commands that arrive
  // [s]: exact for every kind (normal: of the zero-truncated law, by
  // bisection).
  double Quantile(double p) const;
  const std::vector<double>& samples() const { return samples_; }

 private:
  Kind kind_ = Kind::kNone;
  double a_ = 0.0, b_ = 0.0;  // constant: a; uniform: [a, b]; normal: mean a, sd b
  double loss_ = 0.0;
  std::vector<double> samples_;  // as given: Draw indexes them
  std::vector<double> sorted_;   // the same, sorted once, for Quantile
};

}  // namespace xvert::sim
