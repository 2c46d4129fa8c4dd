// Disturbances of the air the plant flies in: a steady wind, Dryden
// turbulence and discrete 1-cosine gusts (rt_sim/README.md, "Wind").
//
// The paper (2.1.1) assumes still air, v_a = v_g, and writes the general
// case v_a^B = v_g^B - v_w^B; this file gives v_w. The plant's aerodynamics,
// propellers, induced velocity and slipstream then see the air-relative
// velocity (model.cpp, Derivative()).
//
//   steady        a constant NED vector [m/s] (the air's velocity, "blowing
//                 towards": a head wind at hover on a vehicle facing north
//                 is [-W, 0, 0])
//   turbulence    Dryden forming filters, MIL-F-8785C 3.7.2 (low altitude,
//                 h < 1000 ft): scale lengths L_w = h, L_u = L_v =
//                 h / (0.177 + 0.000823 h)^1.2 [ft]; intensities sigma_w =
//                 0.1 W20, sigma_u = sigma_v = sigma_w / (0.177 +
//                 0.000823 h)^0.4, with W20 the wind speed at 20 ft (6.1 m);
//                 h is clamped to [10 ft, 1000 ft], the model's range. The
//                 filters H_u = sigma_u sqrt(2 L_u / (pi V)) / (1 + L_u/V s),
//                 H_v,w = sigma sqrt(L / (pi V)) (1 + sqrt(3) L/V s) /
//                 (1 + L/V s)^2, driven by unit white noise, are
//                 discretised exactly (the sampled process has exactly the
//                 continuous one's covariance at every lag: transition
//                 matrix and the discrete noise covariance Q = P - Phi P
//                 Phi^T of the stationary state covariance P). The linear
//                 velocities only; the angular rates of the turbulence are
//                 not modelled.
//   gusts         the discrete gust of MIL-F-8785C 3.7.3: v = 0 for x < 0,
//                 (V_m / 2)(1 - cos(pi x / d_m)) for 0 <= x <= d_m, V_m for
//                 x > d_m, with x the distance the vehicle has moved
//                 through the air since the gust's start time.
//
// V, the speed at which the frozen turbulence field (Taylor's hypothesis)
// and a gust pass the vehicle, is its speed relative to the steady wind,
// |v_g - v_steady|, floored at min_airspeed_mps: a vehicle hovering in a
// wind sees the field carried past it by the wind.
//
// The wind is held constant over each control period (evaluated at the
// period's start, from the state then): the filters are discretised at that
// period with one noise sample each, and white noise has no value inside
// the period for RK4's stages to evaluate. The error is of order V dt / L
// (0.005 s against L/V of seconds here).
//
// Pure and real-time safe after construction: no allocation, files or
// clocks. Each draw is a function of (parameters, seed) and the flight.
#pragma once

#include <array>
#include <cstdint>
#include <random>

#include <Eigen/Dense>

namespace xvert::sim {

inline constexpr double kFootM = 0.3048;
inline constexpr double kKnotMps = 1852.0 / 3600.0;

// MIL-F-8785C 3.7.2.3 (Figure 10): W20 for light, moderate and severe
// turbulence, 15, 30 and 45 knots.
inline constexpr double kW20LightMps = 15.0 * kKnotMps;
inline constexpr double kW20ModerateMps = 30.0 * kKnotMps;
inline constexpr double kW20SevereMps = 45.0 * kKnotMps;

struct TurbulenceParams {
  bool enabled = false;
  double w20_mps = 0.0;            // wind speed at 20 ft (6.1 m): sets the intensities
  double min_airspeed_mps = 1.0;   // floor of V in the forming filters
  std::uint64_t seed = 1;          // mixed with the flight's noise seed
};

struct GustParams {
  Eigen::Vector3d amplitude_ned_mps = Eigen::Vector3d::Zero();  // V_m, NED
  double length_m = 1.0;                                        // d_m
  double start_s = 0.0;
};

struct WindParams {
  static constexpr int kMaxGusts = 8;
  Eigen::Vector3d steady_ned_mps = Eigen::Vector3d::Zero();
  TurbulenceParams turbulence;
  std::array<GustParams, kMaxGusts> gusts{};
  int gust_count = 0;
  // The steady wind and the turbulence act from this time on (zero before:
  // the vehicle sheltered on its pad until then); the filters run from 0,
  // so that the realisation does not depend on it. Gusts have their own.
  double start_s = 0.0;

  // False: still air, the paper's assumption; the plant is then exactly
  // the model without wind, bit for bit.
  bool enabled() const { return turbulence.enabled || gust_count > 0 || !steady_ned_mps.isZero(0.0); }
};

// MIL-F-8785C low-altitude scale lengths [m] and intensities [m/s] at
// height_m (clamped to [10 ft, 1000 ft]) for the wind speed w20_mps at 20 ft.
struct DrydenScales {
  double l_u_m = 0.0, l_v_m = 0.0, l_w_m = 0.0;
  double sigma_u_mps = 0.0, sigma_v_mps = 0.0, sigma_w_mps = 0.0;
};
DrydenScales LowAltitudeScales(double height_m, double w20_mps);

// The 1-cosine gust's value at distance x_m into it (MIL-F-8785C 3.7.3).
double OneMinusCosine(double x_m, double length_m, double amplitude);

// The three Dryden forming filters, exactly discretised. The states are
// normalised to a stationary covariance independent of L/V, so that a
// change of V or of the height changes the correlation, never the variance.
// Starts in the stationary distribution.
class DrydenTurbulence {
 public:
  explicit DrydenTurbulence(std::uint64_t seed);
  // The turbulence [u_g, v_g, w_g] (m/s) over the next dt_s, then advances
  // the filters by dt_s for speed v_mps and the scales s.
  Eigen::Vector3d Step(double dt_s, double v_mps, const DrydenScales& s);

 private:
  double Gauss() { return normal_(rng_); }
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  double u_ = 0.0;                       // first order, variance 1
  std::array<double, 2> v_{}, w_{};      // two lags in cascade, covariance [[1/2, 1/4], [1/4, 1/4]]
};

// What the wind is made of at one period, NED [m/s].
struct WindSample {
  Eigen::Vector3d steady = Eigen::Vector3d::Zero();
  Eigen::Vector3d turbulence = Eigen::Vector3d::Zero();
  Eigen::Vector3d gust = Eigen::Vector3d::Zero();
  Eigen::Vector3d total = Eigen::Vector3d::Zero();
  double airspeed_for_filters_mps = 0.0;  // V
};

class WindModel {
 public:
  // flight_seed: the flight's noise seed, so that every flight of a
  // campaign (and every --seeds repetition) has its own turbulence.
  WindModel(const WindParams& p, std::uint64_t flight_seed);

  bool enabled() const { return enabled_; }
  // The wind held over [t_s, t_s + dt_s), from the vehicle's NED position
  // and velocity at t_s; advances turbulence and gusts by dt_s.
  const WindSample& Step(double t_s, double dt_s, const Eigen::Vector3d& p_ned, const Eigen::Vector3d& v_ned);
  const WindSample& last() const { return last_; }

 private:
  WindParams p_;
  bool enabled_;
  DrydenTurbulence dryden_;
  Eigen::Matrix3d turb_to_ned_;            // columns: the turbulence axes u, v, w in NED
  std::array<double, WindParams::kMaxGusts> gust_x_m_{};  // distance into each gust
  WindSample last_;
};

// The seed of the turbulence of one flight (splitmix64 of both).
std::uint64_t TurbulenceSeed(std::uint64_t file_seed, std::uint64_t flight_seed);

}  // namespace xvert::sim
