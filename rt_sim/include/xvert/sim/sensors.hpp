// Sensor models, paper (30)-(32), with seeded Gaussian noise (Table A5).
//
// Sign conventions (ARCHITECTURE.md, "Sensors"), and how they map onto the
// printed equations:
// - Accelerometer: the LSM6DS3 reports specific force, (f - f_gravity)/m in
//   body axes: +g along body x at rest on the tail. (30) prints
//   a + w x v + R g, whose gravity term has the opposite sign.
// - Gyroscope (31): w + b + noise.
// - Sonar (32): the HC-SR04 reports a positive slant range along -x body,
//   -P_D / (u_son . e_z) with u_son = R_B^NED (-e_x); (32) prints P_D / ...,
//   which is negative above the ground. With no echo it reports its timeout
//   value: beyond the maximum range, beyond the maximum incidence, pointing
//   upwards, or (paper 5.5, when enabled) with the nose pitched beyond the
//   obstruction angle, where the tail hides the ground.
#pragma once

#include <cmath>
#include <cstdint>
#include <random>

#include "xvert/ctrl/types.hpp"
#include "xvert/sim/model.hpp"

namespace xvert::sim {

struct SensorReading {
  Eigen::Vector3d acc_mps2 = Eigen::Vector3d::Zero();
  Eigen::Vector3d gyr_radps = Eigen::Vector3d::Zero();
  double sonar_m = 0.0;
  bool sonar_timeout = false;

  ctrl::Sensors ToFloat() const {
    return {{static_cast<float>(acc_mps2.x()), static_cast<float>(acc_mps2.y()), static_cast<float>(acc_mps2.z())},
            {static_cast<float>(gyr_radps.x()), static_cast<float>(gyr_radps.y()), static_cast<float>(gyr_radps.z())},
            static_cast<float>(sonar_m)};
  }
};

class SensorModel {
 public:
  SensorModel(const SensorParams& p, std::uint64_t seed, bool noise_enabled = true)
      : p_(p),
        cos_max_incidence_(std::cos(p.sonar_max_incidence_deg * (3.14159265358979323846 / 180.0))),
        rng_(seed),
        noise_(noise_enabled) {}

  // specific_force_b: from ForceBreakdown at the sampled state.
  SensorReading Sample(const StateVector& x, const Eigen::Vector3d& specific_force_b);

  // The noiseless slant range and whether the sonar would get an echo.
  double TrueRange(const StateVector& x, bool* echo) const;

  const SensorParams& params() const { return p_; }

 private:
  double Gauss(double sigma) { return noise_ && sigma > 0.0 ? sigma * normal_(rng_) : 0.0; }

  SensorParams p_;
  double cos_max_incidence_;  // of sonar_max_incidence_deg, once
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  bool noise_;
};

}  // namespace xvert::sim
