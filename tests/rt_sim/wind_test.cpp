// Tests of the wind on the plant (rt_sim/include/xvert/sim/wind.hpp): the
// MIL-F-8785C low-altitude scales, the Dryden filters' variance and
// correlation length over a long seeded run, the 1-cosine gust's shape, the
// air-relative velocity in the model, still air bit-identical, seeds
// reproducible, and the strict wind file (config/wind/*.yaml).
#include "xvert/sim/wind.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "xvert/sim/campaign.hpp"
#include "xvert/sim/closed_loop.hpp"
#include "xvert/sim/dispersion_io.hpp"
#include "xvert/sim/experiment.hpp"
#include "xvert/sim/frames.hpp"
#include "xvert/sim/trim.hpp"
#include "xvert/sim/wind_io.hpp"

namespace xvert::sim {
namespace {

namespace fs = std::filesystem;

const std::string kRoot = XVERT_SOURCE_DIR;

// ---------------------------------------------------------------------------
// MIL-F-8785C 3.7.2.3, low altitude.

TEST(LowAltitudeScales, At1000FeetAllScalesAreTheHeightAndAllIntensitiesEqual) {
  // 0.177 + 0.000823 * 1000 = 1: the specification's medium-altitude values.
  const DrydenScales s = LowAltitudeScales(1000.0 * kFootM, 10.0);
  EXPECT_NEAR(s.l_u_m, 304.8, 1e-9);
  EXPECT_NEAR(s.l_v_m, 304.8, 1e-9);
  EXPECT_NEAR(s.l_w_m, 304.8, 1e-9);
  EXPECT_NEAR(s.sigma_w_mps, 1.0, 1e-12);
  EXPECT_NEAR(s.sigma_u_mps, 1.0, 1e-12);
  EXPECT_NEAR(s.sigma_v_mps, 1.0, 1e-12);
}

TEST(LowAltitudeScales, At100Feet) {
  // L_u = 100 / 0.2593^1.2 ft = 505.2 ft = 153.98 m; sigma_u / sigma_w =
  // 1 / 0.2593^0.4 = 1.7158.
  const DrydenScales s = LowAltitudeScales(100.0 * kFootM, kW20LightMps);
  EXPECT_NEAR(s.l_u_m, 153.98, 0.01);
  EXPECT_NEAR(s.l_w_m, 30.48, 1e-9);
  EXPECT_NEAR(s.sigma_w_mps, 0.1 * 15.0 * 1852.0 / 3600.0, 1e-12);
  EXPECT_NEAR(s.sigma_u_mps / s.sigma_w_mps, 1.7158, 1e-4);
}

TEST(LowAltitudeScales, BelowTenFeetHeldAtTenFeet) {
  const DrydenScales ten = LowAltitudeScales(10.0 * kFootM, 7.0);
  for (double h : {-1.0, 0.0, 0.5, 2.0}) {
    const DrydenScales s = LowAltitudeScales(h, 7.0);
    EXPECT_EQ(s.l_u_m, ten.l_u_m) << h;
    EXPECT_EQ(s.l_w_m, ten.l_w_m) << h;
    EXPECT_EQ(s.sigma_u_mps, ten.sigma_u_mps) << h;
  }
  EXPECT_NEAR(ten.l_w_m, 3.048, 1e-12);
  EXPECT_LT(LowAltitudeScales(20.0 * kFootM, 7.0).sigma_u_mps, ten.sigma_u_mps);
}

// ---------------------------------------------------------------------------
// The Dryden filters over a long seeded run.

struct Series {
  std::vector<double> u, v, w;
};

Series Simulate(std::uint64_t seed, std::size_t n, double dt, double speed, const DrydenScales& s) {
  DrydenTurbulence d(seed);
  Series out;
  out.u.reserve(n);
  out.v.reserve(n);
  out.w.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d g = d.Step(dt, speed, s);
    out.u.push_back(g.x());
    out.v.push_back(g.y());
    out.w.push_back(g.z());
  }
  return out;
}

double Mean(const std::vector<double>& x) {
  double m = 0.0;
  for (double v : x) m += v;
  return m / static_cast<double>(x.size());
}

// The sample autocorrelation at lag k (mean removed, normalised by lag 0).
double Autocorrelation(const std::vector<double>& x, std::size_t k) {
  const double m = Mean(x);
  double c0 = 0.0, ck = 0.0;
  for (std::size_t i = 0; i < x.size(); ++i) c0 += (x[i] - m) * (x[i] - m);
  for (std::size_t i = 0; i + k < x.size(); ++i) ck += (x[i] - m) * (x[i + k] - m);
  return ck / c0;
}

double Variance(const std::vector<double>& x) {
  const double m = Mean(x);
  double c = 0.0;
  for (double v : x) c += (v - m) * (v - m);
  return c / static_cast<double>(x.size());
}

// V times the integral of the autocorrelation from 0 to lag max_k
// (trapezoid): the integral length scale, L for the longitudinal spectrum,
// L/2 for the transverse one (R_v(tau) = sigma^2 (1 - V tau / 2L) e^(-V tau / L)).
// The lags are taken every `stride` samples (a trapezoid of step stride dt,
// whose error is below 1e-3 of the integral for stride dt <= T / 10).
double IntegralScale(const std::vector<double>& x, std::size_t max_k, std::size_t stride, double dt, double speed) {
  double sum = 0.5;  // rho(0) / 2
  for (std::size_t k = stride; k < max_k; k += stride) sum += Autocorrelation(x, k);
  sum += 0.5 * Autocorrelation(x, max_k);
  return speed * sum * static_cast<double>(stride) * dt;
}

// 2,000,000 samples at 5 ms, 10,000 s: 20,000 correlation times of u (T =
// L/V = 0.5 s). The relative standard error of a variance estimate of a
// first-order Gauss-Markov process is sqrt(2 T / T_run) = 1.0 % (0.8 % for
// the transverse spectra); over seeds 1 to 8 the variances spread by 0.6 %,
// the autocorrelation at T by 0.005 and the integral scales by 3 %. The
// tolerances are about five standard errors: 3 % on the variance, 0.025 on
// rho, and four on the integral scale, 12 % (its estimate sums 8 T of
// correlated lags; the e^-8 of it beyond is left out).
TEST(DrydenTurbulence, VarianceAndCorrelationLengthMatchTheSpecification) {
  const double dt = 0.005, speed = 5.0;
  DrydenScales s;
  s.l_u_m = 2.5;  // T_u = 0.5 s
  s.l_v_m = 2.5;
  s.l_w_m = 1.0;  // T_w = 0.2 s
  s.sigma_u_mps = 1.5;
  s.sigma_v_mps = 1.2;
  s.sigma_w_mps = 0.7;
  const Series x = Simulate(42, 2'000'000, dt, speed, s);

  EXPECT_NEAR(std::sqrt(Variance(x.u)), s.sigma_u_mps, 0.015 * s.sigma_u_mps);
  EXPECT_NEAR(std::sqrt(Variance(x.v)), s.sigma_v_mps, 0.015 * s.sigma_v_mps);
  EXPECT_NEAR(std::sqrt(Variance(x.w)), s.sigma_w_mps, 0.015 * s.sigma_w_mps);
  EXPECT_NEAR(Variance(x.u), s.sigma_u_mps * s.sigma_u_mps, 0.03 * s.sigma_u_mps * s.sigma_u_mps);

  // The autocorrelation at lags of T/2, T, 2T against the spectra's.
  for (double f : {0.5, 1.0, 2.0}) {
    const double tu = s.l_u_m / speed, tv = s.l_v_m / speed, tw = s.l_w_m / speed;
    const auto lag = [&](double t) { return static_cast<std::size_t>(std::lround(f * t / dt)); };
    const double tau_u = static_cast<double>(lag(tu)) * dt, tau_v = static_cast<double>(lag(tv)) * dt,
                 tau_w = static_cast<double>(lag(tw)) * dt;
    EXPECT_NEAR(Autocorrelation(x.u, lag(tu)), std::exp(-tau_u / tu), 0.025) << f;
    EXPECT_NEAR(Autocorrelation(x.v, lag(tv)), (1.0 - 0.5 * tau_v / tv) * std::exp(-tau_v / tv), 0.025) << f;
    EXPECT_NEAR(Autocorrelation(x.w, lag(tw)), (1.0 - 0.5 * tau_w / tw) * std::exp(-tau_w / tw), 0.025) << f;
  }
  const std::size_t ku = static_cast<std::size_t>(std::lround(8.0 * s.l_u_m / speed / dt));
  const std::size_t kw = static_cast<std::size_t>(std::lround(8.0 * s.l_w_m / speed / dt));
  EXPECT_NEAR(IntegralScale(x.u, ku, 10, dt, speed), s.l_u_m, 0.12 * s.l_u_m);
  EXPECT_NEAR(IntegralScale(x.v, ku, 10, dt, speed), 0.5 * s.l_v_m, 0.12 * 0.5 * s.l_v_m);
  EXPECT_NEAR(IntegralScale(x.w, kw, 4, dt, speed), 0.5 * s.l_w_m, 0.12 * 0.5 * s.l_w_m);
}

TEST(DrydenTurbulence, ExactAtAStepOfHalfTheCorrelationTime) {
  // The discretisation is exact, not a small-step approximation: at dt =
  // T/2 (an Euler step would give a lag-1 correlation of 1/2 and a wrong
  // variance) the sampled process still has sigma^2 and rho(dt) =
  // e^-1/2 (longitudinal), (1 - 1/4) e^-1/2 (transverse). 400,000 samples
  // of T = 0.2 s: standard errors 0.3 % and 0.002; tolerances 2 % and 0.01.
  DrydenScales s;
  s.l_u_m = s.l_v_m = s.l_w_m = 0.2;
  s.sigma_u_mps = s.sigma_v_mps = s.sigma_w_mps = 1.0;
  const Series x = Simulate(9, 400'000, 0.1, 1.0, s);
  EXPECT_NEAR(Variance(x.u), 1.0, 0.02);
  EXPECT_NEAR(Variance(x.v), 1.0, 0.02);
  EXPECT_NEAR(Autocorrelation(x.u, 1), std::exp(-0.5), 0.01);
  EXPECT_NEAR(Autocorrelation(x.v, 1), 0.75 * std::exp(-0.5), 0.01);
  EXPECT_NEAR(Autocorrelation(x.w, 2), 0.5 * std::exp(-1.0), 0.01);
}

TEST(DrydenTurbulence, AChangeOfSpeedKeepsTheVariance) {
  // The normalised states: the variance does not depend on V, only the
  // correlation does. Alternate V every second between 1 and 10 m/s.
  DrydenScales s;
  s.l_u_m = s.l_v_m = 3.0;
  s.l_w_m = 1.0;
  s.sigma_u_mps = s.sigma_v_mps = 1.0;
  s.sigma_w_mps = 1.0;
  DrydenTurbulence d(7);
  std::vector<double> u, v;
  for (int i = 0; i < 2'000'000; ++i) {
    const double speed = (i / 200) % 2 == 0 ? 1.0 : 10.0;
    const Eigen::Vector3d g = d.Step(0.005, speed, s);
    u.push_back(g.x());
    v.push_back(g.y());
  }
  // 10,000 s with T between 0.3 and 3 s: relative standard error of the
  // variance below 2.5 %; tolerance 10 %.
  EXPECT_NEAR(Variance(u), 1.0, 0.10);
  EXPECT_NEAR(Variance(v), 1.0, 0.10);
}

TEST(DrydenTurbulence, SameSeedSameSequenceAnotherSeedAnother) {
  const DrydenScales s = LowAltitudeScales(1.0, kW20LightMps);
  const Series a = Simulate(3, 1000, 0.005, 2.0, s), b = Simulate(3, 1000, 0.005, 2.0, s), c = Simulate(4, 1000, 0.005, 2.0, s);
  EXPECT_EQ(a.u, b.u);
  EXPECT_EQ(a.v, b.v);
  EXPECT_EQ(a.w, b.w);
  EXPECT_NE(a.u, c.u);
}

// ---------------------------------------------------------------------------
// The 1-cosine gust, MIL-F-8785C 3.7.3.

TEST(Gust, OneMinusCosineShapeExactly) {
  const double vm = 2.5, dm = 4.0;
  EXPECT_EQ(OneMinusCosine(-1e-9, dm, vm), 0.0);
  EXPECT_EQ(OneMinusCosine(0.0, dm, vm), 0.0);
  EXPECT_DOUBLE_EQ(OneMinusCosine(dm / 2.0, dm, vm), vm / 2.0);
  EXPECT_DOUBLE_EQ(OneMinusCosine(dm, dm, vm), vm);
  EXPECT_EQ(OneMinusCosine(dm + 1e-9, dm, vm), vm);
  EXPECT_EQ(OneMinusCosine(1e6, dm, vm), vm);
  EXPECT_DOUBLE_EQ(OneMinusCosine(dm / 4.0, dm, vm), vm / 2.0 * (1.0 - std::sqrt(0.5)));
}

TEST(Gust, WindModelPassesTheGustAtTheSpeedThroughTheAir) {
  // A vehicle at rest in calm air: the gust passes at min_airspeed_mps, so
  // x = V (t - t0); from t0 on, the 1-cosine of x, per axis of the amplitude.
  WindParams p;
  p.turbulence.min_airspeed_mps = 2.0;
  p.gust_count = 1;
  p.gusts[0].amplitude_ned_mps = {1.0, -3.0, 0.5};
  p.gusts[0].length_m = 5.0;
  p.gusts[0].start_s = 1.0;
  WindModel m(p, 1);
  ASSERT_TRUE(m.enabled());
  const double dt = 0.005;
  for (int k = 0; k < 1000; ++k) {
    const double t = k * dt;
    const WindSample& w = m.Step(t, dt, Eigen::Vector3d(0, 0, -1), Eigen::Vector3d::Zero());
    const double x = 2.0 * (t - 1.0);
    const double shape = t < 1.0 ? 0.0 : x > 5.0 ? 1.0 : 0.5 * (1.0 - std::cos(3.14159265358979323846 * x / 5.0));
    for (int i = 0; i < 3; ++i) {
      EXPECT_NEAR(w.total[i], shape * p.gusts[0].amplitude_ned_mps[i], 1e-12) << "t " << t << " axis " << i;
    }
    EXPECT_EQ(w.turbulence, Eigen::Vector3d::Zero());
  }
  // After the gust's length it stays at V_m.
  EXPECT_EQ(m.last().gust, p.gusts[0].amplitude_ned_mps);
}

TEST(Gust, InAMeanWindItPassesAtTheWindSpeed) {
  WindParams p;
  p.steady_ned_mps = {0.0, 4.0, 0.0};
  p.gust_count = 1;
  p.gusts[0].amplitude_ned_mps = {0.0, 1.0, 0.0};
  p.gusts[0].length_m = 4.0;
  p.gusts[0].start_s = 0.0;
  WindModel m(p, 1);
  // Half way after 0.5 s: x = 4 m/s * 0.5 s = 2 m = d_m / 2.
  for (int k = 0; k <= 100; ++k) m.Step(k * 0.005, 0.005, Eigen::Vector3d(0, 0, -1), Eigen::Vector3d::Zero());
  EXPECT_NEAR(m.last().gust.y(), 0.5, 1e-9);
  EXPECT_NEAR(m.last().total.y(), 4.5, 1e-9);
}

TEST(WindModel, SteadyWindAndTurbulenceActFromTheStartTime) {
  WindParams p;
  p.steady_ned_mps = {0.0, 1.0, 0.0};
  p.turbulence.enabled = true;
  p.turbulence.w20_mps = 5.0;
  p.start_s = 1.0;
  WindModel late(p, 3);
  p.start_s = 0.0;
  WindModel early(p, 3);
  for (int k = 0; k < 400; ++k) {
    const double t = k * 0.005;
    const WindSample a = late.Step(t, 0.005, Eigen::Vector3d(0, 0, -1), Eigen::Vector3d::Zero());
    const WindSample& b = early.Step(t, 0.005, Eigen::Vector3d(0, 0, -1), Eigen::Vector3d::Zero());
    if (t < 1.0) {
      EXPECT_EQ(a.total, Eigen::Vector3d::Zero()) << t;
    } else {
      // The same realisation from then on: the filters ran from 0.
      EXPECT_EQ(a.total, b.total) << t;
    }
  }
}

// ---------------------------------------------------------------------------
// The plant sees the air-relative velocity.

class AirRelative : public ::testing::Test {
 protected:
  AirRelative()
      : e_(LoadExperiment(DefaultExperimentConfig(kRoot))), model_(e_.vehicle), x_(HoverState(e_.trim.omega0_radps)) {}
  PreparedInput Hover(const Eigen::Vector3d& wind) const {
    const double tau = e_.trim.tau_t0;
    PreparedInput u = model_.Prepare({0.0, 0.0, tau, tau});
    u.wind_ned = wind;
    return u;
  }
  LoadedExperiment e_;
  VehicleModel model_;
  StateVector x_;
};

TEST_F(AirRelative, AHeadWindAtHoverIsTheAirspeed) {
  // At hover the belly (body z) faces north; a wind blowing south, towards
  // -x NED, meets the belly head on: v_a = -R^T w = +3 along body z.
  ForceBreakdown fb;
  model_.Derivative(x_, Hover({-3.0, 0.0, 0.0}), &fb);
  EXPECT_NEAR(fb.v_air_b.norm(), 3.0, 1e-12);
  EXPECT_NEAR(fb.v_air_b.z(), 3.0, 1e-12);
  // Its drag pushes the vehicle downwind (south), and the airspeed along the
  // rotor axis is zero, so thrust is the still-air thrust.
  const Eigen::Matrix3d r = BodyToNed(x_.segment<4>(StateIndex::kQ));
  EXPECT_LT((r * fb.f_aero_b).x(), -0.1);
  ForceBreakdown still;
  model_.Derivative(x_, Hover(Eigen::Vector3d::Zero()), &still);
  EXPECT_NEAR(fb.thrust_n[0], still.thrust_n[0], 1e-9);
  EXPECT_EQ(still.v_air_b, Eigen::Vector3d::Zero());
}

TEST_F(AirRelative, AVerticalWindChangesThrustInducedVelocityAndSlipstream) {
  // An updraft at hover (towards -z NED, along body +x... the vehicle's
  // nose) is a descent through the air: v_a along -x body; the propellers'
  // advance ratio and (14) see it.
  ForceBreakdown up, still;
  model_.Derivative(x_, Hover({0.0, 0.0, -2.0}), &up);
  model_.Derivative(x_, Hover(Eigen::Vector3d::Zero()), &still);
  EXPECT_NEAR(up.v_air_b.x(), -2.0, 1e-12);
  EXPECT_NE(up.thrust_n[0], still.thrust_n[0]);
  EXPECT_NE(up.v_ind_mps[0], still.v_ind_mps[0]);
  EXPECT_NE(up.r_slip_m[0], still.r_slip_m[0]);
}

TEST_F(AirRelative, MovingWithTheWindIsStillAir) {
  // Galilean invariance, away from the ground and without rotation: a
  // vehicle moving at exactly the wind's velocity feels the forces of still
  // air at rest.
  const Eigen::Vector3d wind(1.5, -2.0, 0.7);
  const Eigen::Matrix3d r = BodyToNed(x_.segment<4>(StateIndex::kQ));
  StateVector moving = x_;
  moving.segment<3>(StateIndex::kV) = r.transpose() * wind;
  ForceBreakdown a, b;
  const StateVector da = model_.Derivative(moving, Hover(wind), &a);
  const StateVector db = model_.Derivative(x_, Hover(Eigen::Vector3d::Zero()), &b);
  EXPECT_LT(a.v_air_b.norm(), 1e-12);
  EXPECT_NEAR((da.segment<3>(StateIndex::kV) - db.segment<3>(StateIndex::kV)).norm(), 0.0, 1e-9);
  EXPECT_NEAR((da.segment<3>(StateIndex::kW) - db.segment<3>(StateIndex::kW)).norm(), 0.0, 1e-9);
  EXPECT_NEAR(a.thrust_n[0], b.thrust_n[0], 1e-9);
}

// ---------------------------------------------------------------------------
// Closed-loop flights.

SilSetup Experimental(ctrl::ControllerKind kind, std::uint64_t seed, const WindParams& wind) {
  ExperimentConfig c = DefaultExperimentConfig(kRoot);
  c.gains_path = kRoot + "/config/gains/exp.yaml";
  c.maneuver_path = kRoot + "/config/maneuver_experimental.yaml";
  SilSetup s = MakeSilSetup(LoadExperiment(c), kind, seed);
  s.wind = wind;
  return s;
}

void ExpectSameFlight(const SilResult& a, const SilResult& b) {
  ASSERT_EQ(a.log.size(), b.log.size());
  for (std::size_t i = 0; i < a.log.size(); ++i) {
    ASSERT_EQ(a.log[i].x, b.log[i].x) << "step " << i;
    ASSERT_EQ(a.log[i].z.acc_mps2, b.log[i].z.acc_mps2) << "step " << i;
  }
  EXPECT_EQ(a.metrics.rms_q_mean, b.metrics.rms_q_mean);
  EXPECT_EQ(a.metrics.mu_mean, b.metrics.mu_mean);
}

TEST(WindFlight, CalmFileIsStillAirBitForBit) {
  // The shipped calm file against no wind at all (the default, the paper's
  // Table 1 path); and a file whose turbulence is configured but disabled
  // draws nothing.
  const WindParams calm = LoadWind(kRoot + "/config/wind/calm.yaml");
  EXPECT_FALSE(calm.enabled());
  const SilResult a = RunSil(Experimental(ctrl::ControllerKind::kIndi, 1, WindParams{}));
  const SilResult b = RunSil(Experimental(ctrl::ControllerKind::kIndi, 1, calm));
  ExpectSameFlight(a, b);
  // A steady wind of exactly zero with a gust that starts after the end is
  // the same flight too: the wind enters only through v_a.
  WindParams late;
  late.gust_count = 1;
  late.gusts[0].amplitude_ned_mps = {1.0, 0.0, 0.0};
  late.gusts[0].start_s = 1000.0;
  ASSERT_TRUE(late.enabled());
  ExpectSameFlight(a, RunSil(Experimental(ctrl::ControllerKind::kIndi, 1, late)));
}

TEST(WindFlight, TurbulenceSeedsReproduceBitForBit) {
  WindParams w = LoadWind(kRoot + "/config/wind/indoor.yaml");
  ASSERT_TRUE(w.turbulence.enabled);
  const SilResult a = RunSil(Experimental(ctrl::ControllerKind::kNdi, 1, w));
  const SilResult b = RunSil(Experimental(ctrl::ControllerKind::kNdi, 1, w));
  ExpectSameFlight(a, b);
  // Another file seed, or another flight seed: another flight.
  w.turbulence.seed = 2;
  const SilResult c = RunSil(Experimental(ctrl::ControllerKind::kNdi, 1, w));
  EXPECT_NE(a.metrics.rms_q_mean, c.metrics.rms_q_mean);
  EXPECT_NE(a.log.back().x, c.log.back().x);
  // Still air at the same seed differs from the turbulent flight.
  const SilResult d = RunSil(Experimental(ctrl::ControllerKind::kNdi, 1, WindParams{}));
  EXPECT_NE(a.log.back().x, d.log.back().x);
}

TEST(WindFlight, ASteadyCrossWindCarriesTheVehicleDownwind) {
  // Only attitude and altitude are controlled (49)-(50), not the position:
  // a wind blowing east, along the span at hover, carries the hovering
  // vehicle east with the air, the further the stronger it is (about the
  // wind speed times the 20 s in the air); calm air leaves it near where it
  // took off. (At 1 m/s along the span the sideslip's rolling moment (25)
  // already takes the vehicle to the ground.)
  auto east_at_landing = [](double wind_e) {
    WindParams w;
    w.steady_ned_mps = {0.0, wind_e, 0.0};
    const SilResult r = RunSil(Experimental(ctrl::ControllerKind::kIndi, 1, w));
    EXPECT_TRUE(r.finite);
    EXPECT_FALSE(r.touched_ground_in_flight) << wind_e;
    for (const StepRecord& s : r.log)
      if (s.t_s >= r.flight_end_s) return s.x[StateIndex::kP + 1];
    return r.log.back().x[StateIndex::kP + 1];
  };
  const double calm = east_at_landing(0.0), light = east_at_landing(0.2), stronger = east_at_landing(0.4);
  EXPECT_LT(std::fabs(calm), 0.5);
  EXPECT_GT(light, calm + 1.0);
  EXPECT_GT(stronger, light + 1.0);
}

// ---------------------------------------------------------------------------
// The wind file.

class WindFile : public ::testing::Test {
 protected:
  WindFile() {
    std::random_device rd;
    dir_ = fs::temp_directory_path() /
           ("xvert_wind_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()) + "_" +
            std::to_string(rd()));
    fs::create_directories(dir_);
  }
  ~WindFile() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  std::string Write(const std::string& text) const {
    const std::string p = (dir_ / "wind.yaml").string();
    std::ofstream(p) << text;
    return p;
  }
  // The error for `text`: one line, starting with the file, naming key and line.
  void ExpectError(const std::string& text, const std::string& key, int line, const std::string& words) const {
    const std::string path = Write(text);
    try {
      (void)LoadWind(path);
      ADD_FAILURE() << "accepted:\n" << text;
    } catch (const ConfigError& e) {
      const std::string msg = e.what();
      EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
      EXPECT_EQ(msg.rfind(path, 0), 0U) << msg;
      EXPECT_EQ(e.key(), key) << msg;
      EXPECT_EQ(e.line(), line) << msg;
      EXPECT_NE(msg.find(words), std::string::npos) << msg;
    }
  }
  fs::path dir_;
};

std::string File(const std::string& w20 = "light", const std::string& gusts = "[]",
                 const std::string& min_v = "1.0") {
  return "steady_ned_mps: [1.0, 2.0, 0.0]\n"
         "start_s: 0.5\n"
         "turbulence:\n"
         "  enabled: true\n"
         "  wind_speed_6m: " + w20 + "\n"
         "  min_airspeed_mps: " + min_v + "\n"
         "  seed: 5\n"
         "gusts: " + gusts + "\n";
}

TEST_F(WindFile, ReadsEveryKey) {
  const WindParams w = LoadWind(Write(File("light", "\n  - amplitude_ned_mps: [0.0, 1.5, -0.5]\n    length_m: 3.0\n"
                                                    "    start_s: 16.0")));
  EXPECT_EQ(w.steady_ned_mps, Eigen::Vector3d(1.0, 2.0, 0.0));
  EXPECT_EQ(w.start_s, 0.5);
  EXPECT_TRUE(w.turbulence.enabled);
  EXPECT_DOUBLE_EQ(w.turbulence.w20_mps, 15.0 * 1852.0 / 3600.0);
  EXPECT_EQ(w.turbulence.seed, 5U);
  ASSERT_EQ(w.gust_count, 1);
  EXPECT_EQ(w.gusts[0].amplitude_ned_mps, Eigen::Vector3d(0.0, 1.5, -0.5));
  EXPECT_EQ(w.gusts[0].length_m, 3.0);
  EXPECT_EQ(w.gusts[0].start_s, 16.0);
  EXPECT_DOUBLE_EQ(LoadWind(Write(File("moderate"))).turbulence.w20_mps, 30.0 * 1852.0 / 3600.0);
  EXPECT_DOUBLE_EQ(LoadWind(Write(File("severe"))).turbulence.w20_mps, 45.0 * 1852.0 / 3600.0);
  EXPECT_EQ(LoadWind(Write(File("2.5"))).turbulence.w20_mps, 2.5);
}

TEST_F(WindFile, ShippedFilesLoad) {
  for (const char* name : {"calm", "indoor", "breeze", "light", "moderate", "gust"}) {
    EXPECT_NO_THROW((void)LoadWind(kRoot + "/config/wind/" + name + ".yaml")) << name;
  }
  EXPECT_DOUBLE_EQ(LoadWind(kRoot + "/config/wind/light.yaml").turbulence.w20_mps, kW20LightMps);
  EXPECT_DOUBLE_EQ(LoadWind(kRoot + "/config/wind/moderate.yaml").turbulence.w20_mps, kW20ModerateMps);
}

TEST_F(WindFile, RejectsAnUnknownIntensity) {
  ExpectError(File("strong"), "turbulence.wind_speed_6m", 5, "must be light, moderate, severe");
  ExpectError(File("\"light\""), "turbulence.wind_speed_6m", 5, "must be light, moderate, severe");
  ExpectError(File("-1.0"), "turbulence.wind_speed_6m", 5, "must be in [0, 50]");
}

TEST_F(WindFile, RejectsAMissingOrUnknownKey) {
  ExpectError("steady_ned_mps: [0, 0, 0]\ngusts: []\n", "start_s", 1, "missing key");
  ExpectError(File() + "gust: []\n", "gust", 9, "unknown key");
  std::string t = File();
  t.replace(t.find("seed"), 4, "sed");
  ExpectError(t, "turbulence.sed", 7, "unknown key");
}

TEST_F(WindFile, RejectsBadValues) {
  ExpectError(File("light", "[]", "0.0"), "turbulence.min_airspeed_mps", 6, "must be > 0");
  ExpectError(File("light", "[]", "0.001"), "turbulence.min_airspeed_mps", 6, ">= 0.01");
  ExpectError(File("light", "3"), "gusts", 8, "expected a list of gusts");
  ExpectError(File("light", "\n  - amplitude_ned_mps: [0.0, 1.5]\n    length_m: 3.0\n    start_s: 1.0"),
              "gusts[0].amplitude_ned_mps", 9, "a list of 3 numbers");
  ExpectError(File("light", "\n  - amplitude_ned_mps: [0.0, 1.5, 0.0]\n    length_m: 0.0\n    start_s: 1.0"),
              "gusts[0].length_m", 10, "must be > 0");
  ExpectError(File("light", "\n  - amplitude_ned_mps: [0.0, 1.5, 0.0]\n    length_m: 2.0\n    start_s: -1.0"),
              "gusts[0].start_s", 11, "must be >= 0");
  std::string many = "\n";
  for (int i = 0; i < 9; ++i) many += "  - {amplitude_ned_mps: [0, 1, 0], length_m: 1.0, start_s: 1.0}\n";
  ExpectError(File("light", many), "gusts", 8, "at most 8 gusts");
  ExpectError("steady_ned_mps: [60.0, 0.0, 0.0]\n" + File().substr(File().find('\n') + 1), "steady_ned_mps", 1,
              "at most 50 m/s");
  std::string start = File();
  start.replace(start.find("start_s: 0.5"), 12, "start_s: -0.5");
  ExpectError(start, "start_s", 2, "must be >= 0");
  std::string seed = File();
  seed.replace(seed.find("seed: 5"), 7, "seed: -2");
  ExpectError(seed, "turbulence.seed", 7, "must be >= 0");
}

// ---------------------------------------------------------------------------
// The wind as dispersed parameters of a Monte Carlo campaign.

TEST_F(WindFile, SpeedAndDirectionDispersedAboutTheNominalWind) {
  const LoadedExperiment e = LoadExperiment(DefaultExperimentConfig(kRoot));
  WindParams nominal;
  nominal.steady_ned_mps = {0.0, 1.0, -0.1};  // 1 m/s towards east (90 deg), a little updraft
  nominal.turbulence.w20_mps = 2.0;
  const std::string path = (dir_ / "disp.yaml").string();
  std::ofstream(path) << "sampling: latin_hypercube\nparameters:\n"
                         "  wind.steady_speed_mps: {uniform: 0.5}\n"
                         "  wind.steady_direction_deg: {uniform: 180.0}\n"
                         "  wind.turbulence_w20_mps: {scale_uniform: [0.5, 2.0]}\n";
  const DispersionSet set = LoadDispersions(path, e.vehicle, e.sensors, nominal);
  ASSERT_EQ(set.items.size(), 3U);
  const std::vector<PlantSample> plants = DrawPlants(set, e.vehicle, e.sensors, 1, 20, nominal);
  double lo = 1e9, hi = -1e9;
  for (const PlantSample& p : plants) {
    WindParams w = nominal;
    VehicleParams v = e.vehicle;
    SensorParams s = e.sensors;
    ApplyPlantSample(set, p, &v, &s, &w);
    const double speed = std::hypot(w.steady_ned_mps.x(), w.steady_ned_mps.y());
    const double dir = std::atan2(w.steady_ned_mps.y(), w.steady_ned_mps.x()) * 180.0 / 3.14159265358979323846;
    EXPECT_NEAR(speed, p.values[0], 1e-12);
    EXPECT_GE(p.values[0], 0.5);
    EXPECT_LE(p.values[0], 1.5);
    // The direction about the nominal 90 deg, +-180.
    EXPECT_NEAR(std::remainder(dir - p.values[1], 360.0), 0.0, 1e-9);
    EXPECT_GE(p.values[1], -90.0);
    EXPECT_LE(p.values[1], 270.0);
    EXPECT_EQ(w.steady_ned_mps.z(), -0.1);  // the vertical part as the file gives it
    EXPECT_EQ(w.turbulence.w20_mps, p.values[2]);
    EXPECT_EQ(v.mass_kg, e.vehicle.mass_kg);  // nothing else moved
    lo = std::min(lo, p.values[1]);
    hi = std::max(hi, p.values[1]);
  }
  EXPECT_GT(hi - lo, 300.0);  // a Latin hypercube of 20 spans the range
}

TEST_F(WindFile, ADispersedWindSpeedMayNotBeNegative) {
  const LoadedExperiment e = LoadExperiment(DefaultExperimentConfig(kRoot));
  WindParams nominal;
  nominal.steady_ned_mps = {1.0, 0.0, 0.0};
  const std::string path = (dir_ / "disp.yaml").string();
  std::ofstream(path) << "sampling: latin_hypercube\nparameters:\n  wind.steady_speed_mps: {uniform: 2.0}\n";
  try {
    (void)LoadDispersions(path, e.vehicle, e.sensors, nominal);
    ADD_FAILURE() << "accepted a speed reaching -1 m/s";
  } catch (const ConfigError& ex) {
    EXPECT_EQ(ex.line(), 3) << ex.what();
    EXPECT_NE(std::string(ex.what()).find("wind.steady_speed_mps must be in [0, 50]"), std::string::npos) << ex.what();
  }
}

TEST(WindCampaign, EachSampleFliesItsOwnWind) {
  // MakeCampaignSetup applies a sample's wind to the flight's wind.
  ExperimentConfig c = DefaultExperimentConfig(kRoot);
  LoadedExperiment e = LoadExperiment(c);
  e.wind.steady_ned_mps = {0.5, 0.0, 0.0};
  DispersionSet set;
  set.items.push_back({FindDispersedParameter("wind.steady_direction_deg"), DistributionKind::kUniform, 90.0, 0.0});
  ASSERT_GE(set.items[0].parameter, 0);
  PlantSample p;
  p.values = {90.0};
  const SilSetup s = MakeCampaignSetup(e, ctrl::ControllerKind::kIndi, &set, &p, FcScaleParam::kNone, 1.0, 1);
  EXPECT_NEAR(s.wind.steady_ned_mps.x(), 0.0, 1e-12);
  EXPECT_NEAR(s.wind.steady_ned_mps.y(), 0.5, 1e-12);
}

}  // namespace
}  // namespace xvert::sim
